# Choosing the arm's pose (docs/pose.md): a small run of configs/pose.yaml, its per-step
# columns, and scripts/pose_summary.py on it.
source "$(dirname "$0")/lib/common.bash" "$@"
PY=/usr/bin/python3
SUM=$SRC/scripts/pose_summary.py

run=$TMP/run
"$UAMPC" run "$SRC/configs/pose.yaml" --set 'sweep={}' --set output.per_step=true \
  --trials 10 --quiet --out "$run" >/dev/null || fail "uampc run configs/pose.yaml failed"
[ "$(grep -c . "$run/table.csv")" -eq 2 ] || fail "table.csv should hold one grid point"

# Pose-choosing controllers carry their choice per step; the others keep their columns.
head -n 1 "$run/steps/point000_trial00000_bhu_pred.csv" | grep -q ',stage_effort,pose_candidate,pose_score$' ||
  fail "bhu_pred's per-step file lacks the pose columns"
head -n 1 "$run/steps/point000_trial00000_nbhu.csv" | grep -q ',stage_effort$' ||
  fail "nbhu's per-step file should end at stage_effort"
awk -F, 'NR > 1 && ($(NF-1) < 0 || $(NF-1) > 16) { bad = 1 } END { exit bad }' \
  "$run/steps/point000_trial00000_bhu_manip.csv" || fail "a pose_candidate outside 0..16"

out=$("$PY" "$SUM" "$run" --figure "$TMP/pose.png" 2>&1) || fail "pose_summary.py failed: $out"
[ -s "$TMP/pose.png" ] || fail "no figure written"
for c in nbhu bhu bhu_manip bhu_pred nbhu_pred; do
  grep -q "^| $c | " <<<"$out" || fail "summary lacks controller $c: $out"
done
# The win fraction of bhu_pred over bhu_manip is the count of trials where it costs less.
want=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
  { n++; w += ($c["bhu_pred"] < $c["bhu_manip"]) } END { printf "%.3f", w / n }' "$run/trials.csv")
got=$(grep '^| bhu_pred vs bhu_manip |' <<<"$out" | head -n 1 | awk -F'|' '{ print $3 }' | awk '{ print $1 }')
[ "$got" = "$want" ] || fail "win fraction $got, trials.csv gives $want"

expect_error 2 "cannot read manifest.yaml and trials.csv" "$PY" "$SUM" "$TMP/nowhere"
expect_error 2 "pose_summary.py OUT_DIR" "$PY" "$SUM"

finish
