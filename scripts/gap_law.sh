#!/usr/bin/env bash
# The gap law (docs/gap_law.md): runs the sweep of configs/gap_law.yaml with the built
# binary, then compares the measured gap with the prediction and draws
# docs/figures/gap_law.png. Extra arguments go to `uampc run` (e.g. --trials 50).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${UAMPC_BUILD_DIR:-$root/build}
[ -x "$build/uampc" ] || { echo "gap_law.sh: $build/uampc not found; build first (scripts/build.sh)" >&2; exit 2; }
out=$root/out/gap_law
"$build/uampc" run "$root/configs/gap_law.yaml" --threads 2 --out "$out" "$@"
python3 "$root/scripts/gap_law.py" "$out" --uampc "$build/uampc" --figure "$root/docs/figures/gap_law.png"
