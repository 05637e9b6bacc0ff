#!/usr/bin/env bash
# Sweeps Q and q (and the trajectories) one `uampc run` per grid point with --set, and
# assembles the rows into one table in grid order: the same bytes as the single run of
# the config (every trial draws its human from the seed and the trial number alone).
#
#   scripts/sweep.sh [--config FILE] [--out DIR] [--trajectories "A B C"] [--Q "10000 5000"]
#                    [--q "1 2 4"] [-- extra uampc run options]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
uampc=${UAMPC:-$root/build/uampc}
config=$root/configs/table1.yaml
out=$root/out/sweep
trajectories="A B C"
Qs="10000 5000"
qs="1 2 4"
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --config) config=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --trajectories) trajectories=$2; shift 2 ;;
    --Q) Qs=$2; shift 2 ;;
    --q) qs=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) echo "sweep.sh: unknown option '$1' (accepted: --config --out --trajectories --Q --q --)" >&2; exit 2 ;;
  esac
done
[ -x "$uampc" ] || { echo "sweep.sh: no uampc binary at $uampc (build first, or set UAMPC)" >&2; exit 2; }

mkdir -p "$out/points"
table=$out/table.csv
tmp=$(mktemp "$out/.table.csv.XXXXXX")
trap 'rm -f "$tmp"' EXIT
header_done=0
for t in $trajectories; do
  for Q in $Qs; do
    for q in $qs; do
      dir=$out/points/$t-Q$Q-q$q
      "$uampc" run "$config" --set "trajectory=$t" --set "controller.Q=$Q" --set "human.scale=$q" \
        --set output.per_step=false --set output.trials=false --out "$dir" --quiet "${extra[@]}" >/dev/null
      if [ $header_done -eq 0 ]; then
        head -n 1 "$dir/table.csv" >"$tmp"
        header_done=1
      fi
      tail -n +2 "$dir/table.csv" >>"$tmp"
    done
  done
done
mv "$tmp" "$table"
trap - EXIT
echo "wrote $table"
