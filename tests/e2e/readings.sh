# The readings of the paper: the fitted noise in the configs is what scripts/fit_noise.py
# prints for the paper's table, and docs/readings.md is what the runs give today (like the
# golden Table I; scripts/readings.sh rewrites it on purpose).
source "$(dirname "$0")/lib/common.bash" "$@"
py=/usr/bin/python3
factor=$("$py" "$SRC/scripts/fit_noise.py" "$SRC/data/paper/table1.csv" | tail -n 1)
[[ "$factor" =~ ^[0-9.]+$ ]] || fail "fit_noise.py did not end with the factor: '$factor'"
for name in fitted_noise regulator_fitted; do
  config=$SRC/configs/readings/$name.yaml
  "$py" - "$config" "$factor" <<'PY' || fail "$name.yaml does not use the fitted factor $factor"
import re, sys
text = open(sys.argv[1]).read()
factor = sys.argv[2]
stated = (0.014, 0.025, 0.010)
# The factor is written in the header (or in its Changes line), and the stddev is stated x factor.
if not re.search(r"(factor: |= )" + re.escape(factor) + r"\b", text):
    sys.exit(f"{sys.argv[1]}: the factor {factor} is not in the header")
m = re.search(r"^  stddev: \[([^\]]*)\]", text, re.M)
values = [float(v) for v in m.group(1).split(",")]
want = [float(f"{s * float(factor):.6g}") for s in stated]
if values != want:
    sys.exit(f"{sys.argv[1]}: stddev {values}, want {want}")
PY
done
# A changed paper table moves the factor: the check above can fail.
sed 's/^A,10000,4,2878.625/A,10000,4,3878.625/' "$SRC/data/paper/table1.csv" >"$TMP/paper.csv"
moved=$("$py" "$SRC/scripts/fit_noise.py" "$TMP/paper.csv" | tail -n 1)
[ "$moved" != "$factor" ] || fail "fit_noise.py ignores the table it reads"

UAMPC_READINGS_OUT=$TMP/readings bash "$SRC/scripts/readings.sh" --check "$UAMPC" >"$TMP/check.txt" 2>&1 ||
  { cat "$TMP/check.txt" >&2; fail "docs/readings.md differs from the readings' runs"; }
finish
