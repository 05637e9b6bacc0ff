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

# An online belief's per-step file carries the mu and standard deviations it planned
# with. With a flat prior (strength 0) and no forgetting, the belief of the last row (the
# plan of step T-1, after the increments h(1)-h(0) .. h(T-1)-h(T-2)) is what
# `uampc estimate` gives on the same offsets h(0..T-1): eq. 3-4, by two code paths.
flat='controllers={nbhu: {kind: ua_dare, belief: none}, flat: {kind: ua_dare, belief: {online: {strength: 0}}}}'
cfg=$(small_config)
"$UAMPC" run "$cfg" --set "$flat" --set baseline=nbhu --set output.per_step=true --out "$TMP/flat" --quiet \
  >/dev/null || fail "run with a flat online belief failed"
f=$TMP/flat/steps/point000_trial00000_flat.csv
head -n 1 "$f" | grep -q ',stage_effort,belief_mu_x,belief_mu_y,belief_mu_z,belief_sd_x,belief_sd_y,belief_sd_z$' ||
  fail "the online belief's per-step file lacks the belief columns: $(head -n 1 "$f")"
head -n 1 "$TMP/flat/steps/point000_trial00000_nbhu.csv" | grep -q ',stage_effort$' ||
  fail "a fixed belief's per-step file changed its columns"
# nominal r(0..T-1) and held r + D h for the same steps, from the trajectory and the human file
awk -F, 'NR == 1 || NR <= 401' "$SRC/data/trajectories/A.csv" >"$TMP/nominal.csv"
awk -F, 'NR == FNR { if (FNR > 1) h[$1] = $2 "," $3 "," $4; next }
  FNR == 1 { print; next }
  FNR <= 401 { split(h[$1], d, ","); printf "%s,%.17g,%.17g,%.17g,%s,%s,%s\n", $1, $2 + d[1], $3 + d[2], $4 + d[3], $5, $6, $7 }' \
  "$TMP/flat/steps/point000_trial00000_human.csv" "$TMP/nominal.csv" >"$TMP/held.csv"
"$UAMPC" estimate --nominal "$TMP/nominal.csv" --human "$TMP/held.csv" --output "$TMP/est.yaml" ||
  fail "uampc estimate failed"
/usr/bin/python3 - "$TMP/est.yaml" "$f" <<'PY' || fail "the online belief differs from uampc estimate"
import csv, json, math, sys
est = dict(l.strip().split(": ", 1) for l in open(sys.argv[1]).read().splitlines() if ": " in l and not l.startswith("#"))
mu, cov = json.loads(est["mu"]), json.loads(est["covariance"])  # flow lists, as JSON
last = list(csv.DictReader(open(sys.argv[2])))[-1]
bad = []
for i, a in enumerate("xyz"):
    if abs(float(last[f"belief_mu_{a}"]) - mu[i]) > 1e-9 * abs(mu[i]) + 1e-15:
        bad.append(f"mu_{a}: {last[f'belief_mu_{a}']} against {mu[i]}")
    sd = math.sqrt(cov[i][i])
    if abs(float(last[f"belief_sd_{a}"]) - sd) > 1e-9 * sd:
        bad.append(f"sd_{a}: {last[f'belief_sd_{a}']} against {sd}")
if bad:
    print("; ".join(bad), file=sys.stderr)
    sys.exit(1)
PY

# The new keys fail like every key: exit 2, the file, the key and what is accepted.
expect_error 2 "controllers.online.belief.online.forgetting must be a number in (0, 1]" \
  "$UAMPC" validate "$SRC/configs/adaptive.yaml" --set 'controllers.online.belief={online: {forgetting: 2}}'
expect_error 2 "human.segments[0].from_step must be an integer in [1, 400]" \
  "$UAMPC" validate "$SRC/configs/adaptive.yaml" --set 'sweep.human.segments=[[{from_step: 0, mu: [0, 0, 0]}]]'
finish
