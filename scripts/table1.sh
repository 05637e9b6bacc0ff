#!/usr/bin/env bash
# Quick start, part one: install what is missing, build, and reproduce Table I.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh"
build=${UAMPC_BUILD_DIR:-$root/build}
cd "$root"
"$build/uampc" run configs/table1.yaml "$@"
