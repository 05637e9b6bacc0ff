# The constants of src/robot/trig.hpp (Cody-Waite split of pi/2, Taylor coefficients, the
# atan fit) against their derivation in 60-digit arithmetic by scripts/trig_coefficients.py;
# and the check itself fails on a header with one coefficient changed.
source "$(dirname "$0")/lib/common.bash" "$@"
PY=python3
[ -x /usr/bin/python3 ] && PY=/usr/bin/python3
GEN=$SRC/scripts/trig_coefficients.py

out=$("$PY" "$GEN" --check "$SRC/src/robot/trig.hpp" 2>&1) || fail "trig.hpp constants differ from their derivation: $out"

sed 's/0x1\.999999999934cp-3/0x1.999999999934dp-3/' "$SRC/src/robot/trig.hpp" >"$TMP/trig.hpp"
cmp -s "$SRC/src/robot/trig.hpp" "$TMP/trig.hpp" && fail "mutation did not apply: the atan coefficient moved"
status=0
out=$("$PY" "$GEN" --check "$TMP/trig.hpp" 2>&1) || status=$?
[ "$status" -eq 1 ] || fail "check passed a header with a changed atan coefficient (status $status): $out"
[[ "$out" == *"kAtan"* ]] || fail "check did not name kAtan: $out"

finish
