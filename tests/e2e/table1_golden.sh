# Table I regenerated from configs/table1.yaml must equal the golden copy (1e-9 relative),
# and the figure script must draw every figure.
source "$(dirname "$0")/lib/common.bash" "$@"
"$UAMPC" run "$SRC/configs/table1.yaml" --out "$TMP/t1" --quiet >"$TMP/stdout.txt"
grep -q "BHU costs less than N-BHU" "$TMP/stdout.txt" || fail "run did not print the comparison"
for f in table.csv comparison.csv comparison.md manifest.yaml; do
  [ -s "$TMP/t1/$f" ] || fail "missing $f"
done
/usr/bin/python3 "$SRC/scripts/compare_tables.py" "$SRC/data/expected/table1.csv" "$TMP/t1/table.csv" ||
  fail "Table I drifted from data/expected/table1.csv (scripts/regenerate_golden.sh rewrites it on purpose)"
/usr/bin/python3 "$SRC/scripts/figures.py" "$TMP/t1" >"$TMP/figures.txt" || fail "figure script failed"
for png in fig3_A.png fig3_B.png fig3_C.png table1.png; do
  f=$TMP/t1/$png
  [ -s "$f" ] || { fail "figure $png missing"; continue; }
  [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "$png is not a PNG"
done
# Table I under the physical limits with the constrained MPC: its own golden copy.
"$UAMPC" run "$SRC/configs/table1_limits.yaml" --out "$TMP/limits" --quiet >/dev/null || fail "table1_limits run failed"
/usr/bin/python3 "$SRC/scripts/compare_tables.py" "$SRC/data/expected/table1_limits.csv" "$TMP/limits/table.csv" ||
  fail "Table I under limits drifted from data/expected/table1_limits.csv"
# The check itself can fail: a changed weight must be caught.
"$UAMPC" run "$SRC/configs/table1.yaml" --set controller.R=1.001 --set output.per_step=false --out "$TMP/drift" --quiet >/dev/null
if /usr/bin/python3 "$SRC/scripts/compare_tables.py" "$SRC/data/expected/table1.csv" "$TMP/drift/table.csv" 2>/dev/null; then
  fail "a run with R = 1.001 I passed the golden comparison"
fi
finish
