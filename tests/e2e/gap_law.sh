# The gap law (docs/gap_law.md): the numpy predictor against its closed forms, and the
# prediction against a small real run of configs/gap_law.yaml.
source "$(dirname "$0")/lib/common.bash" "$@"
GAP=$SRC/scripts/gap_law.py
# python3 as a user types it; the script re-runs itself under Debian's python3 when the
# first one found lacks numpy or matplotlib.
PY=python3

# 1. Self-test: H = 1 closed form (B B' = b^2 I) to 1e-10, deadbeat limit, the recursion.
out=$("$PY" "$GAP" --self-test 2>&1) || fail "gap_law.py --self-test failed: $out"
grep -q "^all checks passed$" <<<"$out" || fail "self-test did not pass: $out"
[ "$(grep -c '^ok ' <<<"$out")" -ge 10 ] || fail "self-test ran fewer than 10 checks: $out"

# 2. One point of the sweep: trajectory A, mu x 1, Q = 10000, H = 5, q = 1, 40 trials. Over the full sweep
# (docs/gap_law.md) the 95% CI of the points with q = 1 misses the prediction by at most
# 0.17 x the prediction (the measured gap runs about 15% above the linear law); the check
# allows 0.25 x the prediction beyond the CI.
point=(--set trajectory=A --set 'human.mu=[0.0052, 0.0047, 0.0021]' --set controller.Q=10000 --set controller.horizon=5
  --set human.scale=1 --quiet)
small=("${point[@]}" --trials 40)
run=$TMP/run
"$UAMPC" run "$SRC/configs/gap_law.yaml" "${small[@]}" --out "$run" >/dev/null || fail "uampc run failed"
[ "$(grep -c . "$run/table.csv")" -eq 2 ] || fail "table.csv should hold one grid point"
[ -f "$run/trials.csv" ] || fail "configs/gap_law.yaml should write trials.csv"
out=$("$PY" "$GAP" "$run" --uampc "$UAMPC" --figure none --csv "$TMP/gap.csv" --check-tolerance 0.25 2>&1) ||
  fail "prediction and measurement disagree beyond the tolerance: $out"
[ "$(grep -c . "$TMP/gap.csv")" -eq 2 ] || fail "gap.csv should hold one row: $(cat "$TMP/gap.csv")"
# the measured gap is positive and the prediction is a real number, not the mu = 0 shortcut
awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i }
  NR == 2 { exit !($c["measured"] > 0 && $c["predicted"] > 0 && $c["tracked_trials"] >= 30) }' "$TMP/gap.csv" ||
  fail "unexpected row: $(cat "$TMP/gap.csv")"

# The one-trial spread, on the same point with 200 trials: their IQR / 1.349 estimates a
# standard deviation to about 6%; over the sweep (docs/gap_law.md) the q = 1 points lie
# within -17% and +24% of the linear noise term. The check allows 30%.
spread=$TMP/spread
"$UAMPC" run "$SRC/configs/gap_law.yaml" "${point[@]}" --trials 200 --out "$spread" >/dev/null || fail "uampc run (200) failed"
"$PY" "$GAP" "$spread" --uampc "$UAMPC" --figure none --csv "$TMP/spread.csv" --check-spread 0.3 >"$TMP/spread.txt" 2>&1 ||
  fail "the one-trial spread disagrees with the noise term beyond the tolerance: $(cat "$TMP/spread.txt")"
awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i }
  NR == 2 { exit !($c["predicted_sd"] > 50 && $c["predicted_sd"] < 70) }' "$TMP/spread.csv" ||
  fail "the predicted one-trial sd at the paper's point should be about 60: $(cat "$TMP/spread.csv")"

# 3. The check can fail: a "BHU" that ignores mu has no gap at all, far from the prediction.
blind=$TMP/blind
"$UAMPC" run "$SRC/configs/gap_law.yaml" "${small[@]}" --set controllers.bhu.belief=none --out "$blind" >/dev/null ||
  fail "uampc run (blind) failed"
expect_error 1 "FAIL: Q=10000 q=1 H=5" "$PY" "$GAP" "$blind" --uampc "$UAMPC" --figure none --csv "$TMP/blind.csv" \
  --check-tolerance 0.25
# and so can the spread's: without a gap there is no noise term.
expect_error 1 "predicted one-trial sd" "$PY" "$GAP" "$blind" --uampc "$UAMPC" --figure none --csv "$TMP/blind.csv" \
  --check-spread 0.3

# 4. Inputs.
expect_error 2 "no such directory" "$PY" "$GAP" "$TMP/nowhere"
mkdir -p "$TMP/empty"
expect_error 2 "manifest.yaml: no such file" "$PY" "$GAP" "$TMP/empty"
expect_error 2 "no such program" "$PY" "$GAP" "$run" --uampc "$TMP/no-uampc" --figure none --csv "$TMP/x.csv"

finish
