#!/usr/bin/env bash
# The benchmark suite. Micro figures from Google Benchmark (medians of repetitions), then
# whole runs timed on this machine: Table I with 1 and 1000 trials, thread scaling from 1
# to 2 cores, peak memory against the trial count, and the time per grid point of
# expanding a sweep of 10^4 and 10^5 points (scripts/bench_expand.sh). Figures go to stdout and, as
# JSON from Google Benchmark, to $OUT (default out/bench).
#   scripts/bench.sh [--quick]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${UAMPC_BUILD_DIR:-$root/build}
out=${OUT:-$root/out/bench}
reps=5
[ "${1:-}" = "--quick" ] && reps=1
mkdir -p "$out"
bash "$root/scripts/build.sh" >/dev/null
uampc=$build/uampc

echo "== micro benchmarks (median of $reps repetitions)"
for b in bench_kinematics bench_ua_dare bench_closed_loop; do
  [ -x "$build/$b" ] || continue
  "$build/$b" --benchmark_repetitions=$reps --benchmark_report_aggregates_only=true \
    --benchmark_out="$out/$b.json" --benchmark_out_format=json 2>/dev/null | grep -E "median|^BM_" || true
done

wall() {  # wall seconds and peak RSS (KiB) of one command
  /usr/bin/time -f "%e %M" -o "$out/time.txt" "$@" >/dev/null
  cat "$out/time.txt"
}

cd "$root"
echo "== Table I, wall seconds and peak RSS KiB"
echo "1 trial,    all cores: $(wall "$uampc" run configs/table1.yaml --out "$out/t1" --quiet)"
echo "1000 trials, 1 thread: $(wall "$uampc" run configs/table1.yaml --trials 1000 --threads 1 --set output.per_step=false --out "$out/t1000" --quiet)"
echo "1000 trials, 2 threads: $(wall "$uampc" run configs/table1.yaml --trials 1000 --threads 2 --set output.per_step=false --out "$out/t1000" --quiet)"

echo "== peak memory against the trial count (one grid point, 100 steps)"
head -n 102 data/trajectories/A.csv >"$out/A100.csv"
for n in 1000 10000 100000; do
  echo "$n trials: $(wall "$uampc" run configs/table1.yaml --trials $n --set 'sweep={}' --set simulation.steps=100 \
    --set "trajectories={A: $out/A100.csv}" --set output.per_step=false --out "$out/mem" --quiet)"
done

echo "== grid expansion: uampc validate of a 2-axis sweep at T = 1 (medians of 3)"
bash "$root/scripts/bench_expand.sh" "$uampc" 10000 100000
