#!/usr/bin/env bash
# Runs every reading of the paper in configs/readings/ (200 trials per grid point, the
# same human draws in each; three of them again with independent draws per grid point)
# and writes docs/readings.md and docs/figures/readings.png. About 60 s of CPU (two threads).
#
# usage: scripts/readings.sh [--check] [UAMPC_BINARY]
#   --check  regenerate into a temporary file and compare it with docs/readings.md
#            (exit 1 on any difference); the figure is not drawn. CI runs this.
# Environment: UAMPC_READINGS_OUT (default out/readings) keeps the runs' outputs.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
check=0
if [ "${1:-}" = "--check" ]; then check=1; shift; fi
uampc=${1:-$root/build/uampc}
# Debian's python3 (scripts/setup.sh installs its matplotlib), not one earlier on PATH.
py=/usr/bin/python3
[ -x "$uampc" ] || { echo "readings: no uampc binary at $uampc (build first: bash scripts/build.sh)" >&2; exit 2; }
out=${UAMPC_READINGS_OUT:-$root/out/readings}
# Keep in step with INDEPENDENT_READINGS in scripts/readings.py.
INDEPENDENT_READINGS="literal fitted_noise regulator_fitted"
mkdir -p "$out"

# The trial rows feed the one-draw figures of the comparison.
for config in "$root"/configs/readings/*.yaml; do
  name=$(basename "$config" .yaml)
  "$uampc" run "$config" --threads 2 --quiet --out "$out/$name" --set output.trials=true >/dev/null
done
# The one-draw figures of claim (4) with every grid point's own draws, for the literal
# reading and the two closest.
for name in $INDEPENDENT_READINGS; do
  "$uampc" run "$root/configs/readings/$name.yaml" --threads 2 --quiet --out "$out/independent_$name" \
    --set output.trials=true --set human.draws=independent >/dev/null
done
# Per-step traces for the correlation of the gap with the nominal's speed: Q = 10000,
# q = 1, 10 trials per trajectory.
for name in literal regulator_baseline fitted_noise regulator_fitted; do
  "$uampc" run "$root/configs/readings/$name.yaml" --threads 2 --quiet --out "$out/steps_$name" \
    --trials 10 --set 'sweep.controller.Q=[10000]' --set 'sweep.human.scale=[1]' \
    --set output.per_step=true >/dev/null
done

if [ $check -eq 1 ]; then
  tmp=$(mktemp)
  trap 'rm -f "$tmp"' EXIT
  /usr/bin/python3 "$root/scripts/readings.py" "$out" "$tmp"
  if ! diff -u "$root/docs/readings.md" "$tmp"; then
    echo "readings: docs/readings.md differs from the runs (bash scripts/readings.sh rewrites it on purpose)" >&2
    exit 1
  fi
  echo "readings: docs/readings.md matches"
else
  /usr/bin/python3 "$root/scripts/readings.py" "$out" "$root/docs/readings.md" "$root/docs/figures/readings.png"
  echo "readings: wrote docs/readings.md and docs/figures/readings.png"
fi
