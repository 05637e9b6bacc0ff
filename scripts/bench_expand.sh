#!/usr/bin/env bash
# Grid expansion: `uampc validate` of a two-axis sweep (human.scale x controller.Q) over a
# one-step trajectory (simulation.steps 1), so that reading the grid is all the work. For
# each grid size: wall seconds and peak RSS (KiB), medians of 3 runs, and microseconds per
# grid point. Expansion is linear when the time per point stays constant as the grid grows.
#   scripts/bench_expand.sh [UAMPC [POINTS...]]    (default: build/uampc, 10000 100000)
# POINTS must be multiples of 100 (the first axis has 100 values, the second POINTS/100).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
uampc=${1:-${UAMPC_BUILD_DIR:-$root/build}/uampc}
shift || true
[ $# -gt 0 ] || set -- 10000 100000
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf 't,x,y,z,roll,pitch,yaw\n0,0.95,0,0.84,0,0,0\n1,0.951,0,0.84,0,0,0\n' >"$work/T1.csv"

list() {  # [1, 2, ..., n]
  seq -s ', ' 1 "$1" | sed 's/^/[/; s/$/]/'
}

printf '%10s %10s %12s %12s\n' points seconds us/point peak_KiB
for n in "$@"; do
  cat >"$work/grid.yaml" <<YAML
simulation: {steps: 1}
trajectories: {A: T1.csv}
sweep:
  human.scale: $(list 100)
  controller.Q: $(list $((n / 100)))
YAML
  : >"$work/times"
  for _ in 1 2 3; do
    /usr/bin/time -f "%e %M" -o "$work/time" "$uampc" validate "$work/grid.yaml" >/dev/null
    cat "$work/time" >>"$work/times"
  done
  sort -n "$work/times" | sed -n 2p | awk -v n="$n" '{ printf "%10d %10.2f %12.2f %12d\n", n, $1, 1e6 * $1 / n, $2 }'
done
