#!/usr/bin/env bash
# Quick start, part two: install what is missing, build, and run the whole test suite
# (unit and property tests, end-to-end CLI tests, the Table I golden check and figures).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh"
build=${UAMPC_BUILD_DIR:-$root/build}
ctest --test-dir "$build" --output-on-failure -j "$(nproc)" --timeout 600
