# configs/adaptive.yaml and scripts/adaptive_summary.py on a few trials: both humans, every
# controller in the summary, the figure written, and the online beliefs' errors named.
source "$(dirname "$0")/lib/common.bash" "$@"
PY=python3  # as a user types it; the script re-runs itself under Debian's python3 if needed
SUM=$SRC/scripts/adaptive_summary.py

"$UAMPC" run "$SRC/configs/adaptive.yaml" --trials 4 --quiet --out "$TMP/run" >/dev/null || fail "uampc run failed"
"$UAMPC" run "$SRC/configs/adaptive.yaml" --trials 2 --quiet --set output.per_step=true --out "$TMP/steps" >/dev/null ||
  fail "uampc run with per-step output failed"
[ "$(grep -c . "$TMP/run/table.csv")" -eq 3 ] || fail "table.csv should hold the two humans"
out=$("$PY" "$SUM" "$TMP/run" "$TMP/steps" --figure "$TMP/adaptive.png" 2>&1) || fail "adaptive_summary.py failed: $out"
for c in nbhu bhu bhu_wrong online online_forget; do
  [ "$(grep -c "^| $c |" <<<"$out")" -eq 2 ] || fail "the summary should list $c for both humans: $out"
done
grep -q "^\*\*stationary\*\*, 4 trials" <<<"$out" || fail "no stationary block: $out"
grep -q "^\*\*changed \[{from_step: 201" <<<"$out" || fail "no block for the changed human: $out"
[ -s "$TMP/adaptive.png" ] || fail "no figure written"
expect_error 2 "no human traces" "$PY" "$SUM" "$TMP/run" "$TMP/run" --figure "$TMP/x.png"
expect_error 2 "file not found" "$PY" "$SUM" "$TMP/nothing"

# The new keys fail like every key: exit 2, the file, the key and what is accepted.
expect_error 2 "controllers.online.belief.online.forgetting must be a number in (0, 1]" \
  "$UAMPC" validate "$SRC/configs/adaptive.yaml" --set 'controllers.online.belief={online: {forgetting: 2}}'
expect_error 2 "human.segments[0].from_step must be an integer in [1, 400]" \
  "$UAMPC" validate "$SRC/configs/adaptive.yaml" --set 'sweep.human.segments=[[{from_step: 0, mu: [0, 0, 0]}]]'
finish
