#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer: the unit tests,
# the end-to-end scripts (which run the sanitized uampc), the MuJoCo plant and the Python
# module. A developer command, too slow for CI: a full build at -O1 (29 min of CPU, 85 min
# on a shared 2-core machine) and a suite several times slower than usual (about an hour
# there; e2e.readings, nine configurations at 200 trials, alone takes 30 min or more).
#
#   bash scripts/sanitize.sh                 # configure (preset asan), build, run everything
#   bash scripts/sanitize.sh -R test_robot   # extra arguments go to the first ctest run
#
# The build is CMakePresets.json's `asan` preset, in build-asan/ (or $UAMPC_ASAN_BUILD_DIR):
# -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined
# (a UBSan finding aborts its process, so the test fails), assertions on, no benchmarks.
# $UAMPC_JOBS sets the parallelism of the build and of ctest (default: nproc).
#
# Two ctest runs:
#   1. everything but the Python module's tests, with ASAN_OPTIONS=detect_leaks=1 (a leak
#      at the exit of a test program or of uampc fails its test). No suppression is needed
#      today; one for a leak inside a third-party library would go in scripts/lsan.supp
#      (read through LSAN_OPTIONS), with a comment saying whose leak it is.
#   2. python.pytest and e2e.install (the only tests that import the module): the
#      interpreter is not instrumented, so the compiler's ASan runtime is preloaded
#      (LD_PRELOAD=$(gcc -print-file-name=libasan.so), with libubsan beside it) for the
#      sanitized extension to load, and leak detection is off (detect_leaks=0): CPython
#      keeps its objects to the end by design, and every interpreter run would report them.
# The allocation-counting tests count through ASan's allocation hook and keep their
# assertions; the children that load hostile URDFs run without their address-space limit
# (ASan's shadow memory cannot live under it) and say so with a Catch2 WARN.
# The end-to-end tests run several times slower than usual: each gets --timeout 3600
# ($UAMPC_SANITIZE_TIMEOUT, in seconds).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${UAMPC_ASAN_BUILD_DIR:-$root/build-asan}
jobs=${UAMPC_JOBS:-$(nproc)}
timeout=${UAMPC_SANITIZE_TIMEOUT:-3600}

cmake -S "$root" --preset asan -B "$build" >/dev/null
cmake --build "$build" -j "$jobs"

export ASAN_OPTIONS=detect_leaks=1:check_initialization_order=1:strict_init_order=1:halt_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
if [ -f "$root/scripts/lsan.supp" ]; then
  export LSAN_OPTIONS=suppressions=$root/scripts/lsan.supp:print_suppressions=0
fi
with_module='^(python\.pytest|e2e\.install)$'

status=0
ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout "$timeout" -E "$with_module" "$@" || status=1

libasan=$(gcc -print-file-name=libasan.so)
libubsan=$(gcc -print-file-name=libubsan.so)
ASAN_OPTIONS=detect_leaks=0:halt_on_error=1 LD_PRELOAD="$libasan:$libubsan" \
  ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout "$timeout" -R "$with_module" || status=1
exit $status
