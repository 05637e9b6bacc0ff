# The module the summaries share (scripts/uampc_outputs.py): its statistics against
# independent computations and its readers on small files (tests/scripts/test_uampc_outputs.py).
source "$(dirname "$0")/lib/common.bash" "$@"
out=$(/usr/bin/python3 "$SRC/tests/scripts/test_uampc_outputs.py" "$SRC" 2>&1) || fail "uampc_outputs: $out"
finish
