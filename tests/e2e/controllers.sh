# Controllers as data, end to end: three controllers (bhu, nbhu and a bhu that believes the
# wrong human) give the right columns; adding a controller changes no other controller's
# numbers by a single bit; shards and merge with three controllers equal the unsharded run
# byte for byte; `--set controllers.nbhu.preview=none` on a config without a controllers
# section changes the baseline only; per-step files are named after the controllers.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)
head -n 42 "$SRC/data/trajectories/A.csv" >"$TMP/A40.csv"
head -n 42 "$SRC/data/trajectories/B.csv" >"$TMP/B40.csv"
short=(--set simulation.steps=40 --set "trajectories={A: $TMP/A40.csv, B: $TMP/B40.csv}"
  --set 'sweep={trajectory: [A, B]}' --set trials=130 --set output.trials=true)
three=(--set 'controllers={bhu: {kind: ua_dare, belief: model}, nbhu: {kind: ua_dare, belief: none}, wrong: {kind: ua_dare, belief: {mu: [0, 0, -0.004], stddev: [0.01, 0.01, 0.01]}}}'
  --set baseline=nbhu)

"$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/pair" --quiet >/dev/null || fail "default pair run failed"
"$UAMPC" run "$cfg" "${short[@]}" "${three[@]}" --out "$TMP/three" --quiet >/dev/null || fail "three-controller run failed"

# Columns of the three-controller table and trials.
header=$(head -n 1 "$TMP/three/table.csv")
[[ "$header" == trajectory,Q,q,trials,bhu,nbhu,wrong,ratio_bhu,diff_bhu,ratio_wrong,diff_wrong,bhu_sd,* ]] ||
  fail "three-controller table header: $header"
for col in wrong_ci95_hi diff_wrong_sd bhu_win_fraction wrong_win_fraction wrong_median wrong_q05 diff_bhu_median diff_wrong_median; do
  [[ ",$header," == *",$col,"* ]] || fail "table lacks column $col"
done
[[ "$(head -n 1 "$TMP/three/trials.csv")" == point,trajectory,Q,q,trial,bhu,nbhu,wrong,diff_bhu,diff_wrong,bhu_tracking,* ]] ||
  fail "trials header: $(head -n 1 "$TMP/three/trials.csv")"
[ "$(wc -l <"$TMP/three/trials.csv")" -eq 261 ] || fail "trials.csv should hold 2 x 130 rows"
grep -q "controllers: \[bhu, nbhu, wrong\]" "$TMP/three/manifest.yaml" || fail "manifest lacks the controllers"
grep -q "baseline: nbhu" "$TMP/three/manifest.yaml" || fail "manifest lacks the baseline"

# column NAME FILE: the column's cells, header included.
column() {
  awk -F, -v name="$1" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) c = i } { print $c }' "$2"
}
# Adding a controller changes no other controller's numbers by a single bit.
for col in bhu nbhu bhu_sd bhu_ci95_lo nbhu_se bhu_median nbhu_q95; do
  cmp -s <(column $col "$TMP/pair/table.csv") <(column $col "$TMP/three/table.csv") || fail "table column $col changed"
done
cmp -s <(column diff "$TMP/pair/table.csv" | tail -n +2) <(column diff_bhu "$TMP/three/table.csv" | tail -n +2) ||
  fail "the bhu difference changed"
for col in bhu nbhu; do
  cmp -s <(column $col "$TMP/pair/trials.csv") <(column $col "$TMP/three/trials.csv") || fail "trials column $col changed"
done
# The wrong belief costs differently and its difference is the baseline minus its cost.
cmp -s <(column bhu "$TMP/three/trials.csv" | tail -n +2) <(column wrong "$TMP/three/trials.csv" | tail -n +2) &&
  fail "the wrong-belief controller has the same costs as bhu"
awk -F, 'NR > 1 { d = $7 - $8; if (d - $10 > 1e-9 * ($7 > 0 ? $7 : -$7) || $10 - d > 1e-9 * ($7 > 0 ? $7 : -$7)) exit 1 }' \
  "$TMP/three/trials.csv" || fail "diff_wrong != nbhu - wrong"

# Shards and merge with three controllers equal the unsharded run byte for byte.
for i in 1 2 3; do
  "$UAMPC" run "$cfg" "${short[@]}" "${three[@]}" --shard "$i/3" --threads 1 --out "$TMP/sh" --quiet >/dev/null ||
    fail "shard $i/3 failed"
done
"$UAMPC" merge "$TMP/sh" >/dev/null || fail "merge failed"
cmp -s "$TMP/three/table.csv" "$TMP/sh/table.csv" || fail "merged table differs from the unsharded run"
cmp -s "$TMP/three/trials.csv" "$TMP/sh/trials.csv" || fail "merged trials differ from the unsharded run"
# A shard of the pair does not merge with shards of the three.
"$UAMPC" run "$cfg" "${short[@]}" --shard 2/3 --out "$TMP/mixed" --quiet >/dev/null
cp "$TMP/sh/shards/shard-0001-of-0003.txt" "$TMP/sh/shards/shard-0003-of-0003.txt" "$TMP/mixed/shards/"
expect_error 2 "belongs to a different experiment" "$UAMPC" merge "$TMP/mixed"

# No controllers section: --set modifies the default pair; only the baseline changes.
"$UAMPC" run "$cfg" "${short[@]}" --set controllers.nbhu.preview=none --out "$TMP/reg" --quiet >/dev/null ||
  fail "run with preview none failed"
cmp -s <(column bhu "$TMP/pair/table.csv") <(column bhu "$TMP/reg/table.csv") || fail "bhu changed with nbhu's preview"
cmp -s <(column nbhu "$TMP/pair/table.csv") <(column nbhu "$TMP/reg/table.csv") && fail "preview none did not change nbhu"

# Per-step files carry the controller names.
"$UAMPC" run "$cfg" "${three[@]}" --set simulation.steps=40 --set "trajectories={A: $TMP/A40.csv}" \
  --set output.per_step=true --out "$TMP/steps" --quiet >/dev/null || fail "per-step run failed"
for c in bhu nbhu wrong human; do
  [ -s "$TMP/steps/steps/point000_trial00000_$c.csv" ] || fail "no per-step file for $c"
done
last=$(tail -n 1 "$TMP/steps/steps/point000_trial00000_wrong.csv" | awk -F, '{ print $(NF-2) }')  # cumulative_cost
[ "$last" = "$(column wrong "$TMP/steps/table.csv" | sed -n 2p)" ] || fail "wrong's cumulative cost != its table total"
finish
