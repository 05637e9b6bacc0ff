# The same table three ways: one run of the grid, scripts/sweep.sh one point at a time,
# and three shards through GNU parallel merged by `uampc merge`. Also: interrupted runs.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)
grid='sweep={trajectory: [A, C], controller.Q: [10000, 5000], human.scale: [1, 4]}'

"$UAMPC" run "$cfg" --set "$grid" --out "$TMP/single" --quiet >/dev/null
# sweep.sh: Q and q (and trajectories) one run each, with --set.
sed "s|^trajectory: A|trajectory: A\nsweep: {trajectory: [A, C], controller.Q: [10000, 5000], human.scale: [1, 4]}|" \
  "$cfg" >"$TMP/cfg/grid.yaml"
UAMPC=$UAMPC bash "$SRC/scripts/sweep.sh" --config "$TMP/cfg/grid.yaml" --out "$TMP/sweep" \
  --trajectories "A C" --Q "10000 5000" --q "1 4" >/dev/null
cmp "$TMP/single/table.csv" "$TMP/sweep/table.csv" || fail "sweep.sh table differs from the single run"

# Monte Carlo with several blocks per point, in 3 shards through GNU parallel.
mc=(--set "$grid" --set trials=130 --set simulation.steps=40)
head -n 42 "$SRC/data/trajectories/A.csv" >"$TMP/A40.csv"
head -n 42 "$SRC/data/trajectories/C.csv" >"$TMP/C40.csv"
mc+=(--set "trajectories={A: $TMP/A40.csv, C: $TMP/C40.csv}" --set "output.reference=$SRC/data/paper/table1.csv")
"$UAMPC" run "$cfg" "${mc[@]}" --set output.trials=true --out "$TMP/mc" --quiet >/dev/null
# Each shard a separate process; the arguments travel through a small wrapper script.
{
  echo '#!/usr/bin/env bash'
  printf 'exec %q run %q' "$UAMPC" "$cfg"
  printf ' %q' "${mc[@]}" --set output.trials=true --threads 1 --out "$TMP/sharded" --quiet
  echo ' --shard "$1/3"'
} >"$TMP/shard.sh"
parallel --halt now,fail=1 -j 3 bash "$TMP/shard.sh" ::: 1 2 3 >/dev/null
[ "$(ls "$TMP/sharded/shards" | wc -l)" -eq 3 ] || fail "expected 3 shard results"
[ ! -e "$TMP/sharded/table.csv" ] || fail "a shard must not write the table"
"$UAMPC" merge "$TMP/sharded" >/dev/null
cmp "$TMP/mc/table.csv" "$TMP/sharded/table.csv" || fail "merged table differs from the single run"
cmp "$TMP/mc/trials.csv" "$TMP/sharded/trials.csv" || fail "merged trials.csv differs from the single run"
# The one-draw figures come from the trial rows: the run reads back its trials.csv, the
# merge takes the shards' rows, and both give the same figures.
grep -q '^one_draw,claim_4,' "$TMP/mc/comparison_figures.csv" || fail "no one-draw figures with 130 trials"
cmp "$TMP/mc/comparison_figures.csv" "$TMP/sharded/comparison_figures.csv" ||
  fail "merged one-draw figures differ from the single run"

# Shards with per-step files: the merge keeps OUT/steps/ (they are the shards' only copy),
# one file per point, trial and controller plus the human's, the same bytes as an
# unsharded run writes. Without per-step files a merge keeps no earlier steps/.
few=(--set "$grid" --set trials=3 --set simulation.steps=40 --set "trajectories={A: $TMP/A40.csv, C: $TMP/C40.csv}")
"$UAMPC" run "$cfg" "${few[@]}" --set output.per_step=true --out "$TMP/steps1" --quiet >/dev/null
for i in 1 2 3; do
  "$UAMPC" run "$cfg" "${few[@]}" --set output.per_step=true --shard $i/3 --out "$TMP/stepsN" --quiet >/dev/null
done
"$UAMPC" merge "$TMP/stepsN" >/dev/null
[ "$(ls "$TMP/stepsN/steps" | wc -l)" -eq $((8 * 3 * 3)) ] || fail "merge lost per-step files: $(ls "$TMP/stepsN/steps" | wc -l) left"
diff -r "$TMP/steps1/steps" "$TMP/stepsN/steps" >/dev/null || fail "merged per-step files differ from an unsharded run's"
cmp "$TMP/steps1/table.csv" "$TMP/stepsN/table.csv" || fail "per-step shards: merged table differs"
for i in 1 2 3; do
  "$UAMPC" run "$cfg" "${few[@]}" --shard $i/3 --out "$TMP/stepsN" --quiet >/dev/null
done
"$UAMPC" merge "$TMP/stepsN" >/dev/null
[ ! -e "$TMP/stepsN/steps" ] || fail "a merge without per-step files kept an earlier run's steps/"
# Shards that would write other files do not merge either: output.per_step is part of the
# identity, and the message names the setting that differs.
mkdir -p "$TMP/mixed_steps/shards"
cp "$TMP/stepsN/shards/"shard-*.txt "$TMP/mixed_steps/shards/"
"$UAMPC" run "$cfg" "${few[@]}" --set output.per_step=true --shard 2/3 --out "$TMP/steps2" --quiet >/dev/null
cp "$TMP/steps2/shards/shard-0002-of-0003.txt" "$TMP/mixed_steps/shards/"
expect_error 2 "belongs to a different experiment" "$UAMPC" merge "$TMP/mixed_steps"
expect_error 2 "(they differ in output.per_step)" "$UAMPC" merge "$TMP/mixed_steps"

# Missing and foreign shards are refused.
mkdir -p "$TMP/partial/shards"
cp "$TMP/sharded/shards/shard-0001-of-0003.txt" "$TMP/sharded/shards/shard-0003-of-0003.txt" "$TMP/partial/shards/"
expect_error 2 "missing shard(s) 2 of 3" "$UAMPC" merge "$TMP/partial"
"$UAMPC" run "$cfg" "${mc[@]}" --set seed=99 --shard 2/3 --out "$TMP/other" --quiet >/dev/null
cp "$TMP/other/shards/shard-0002-of-0003.txt" "$TMP/partial/shards/"
expect_error 2 "different experiment" "$UAMPC" merge "$TMP/partial"
# A shard of an earlier format (here 3, without the identity key by key) is refused, naming
# the file.
mkdir -p "$TMP/old/shards"
for i in 1 2 3; do
  cp "$TMP/sharded/shards/shard-000$i-of-0003.txt" "$TMP/old/shards/"
done
head -1 "$TMP/old/shards/shard-0002-of-0003.txt" | grep -qx 'uampc-shard [4-9][0-9]*' ||
  fail "the shard's first line is not 'uampc-shard N' with N > 3"
sed -i '1s/^uampc-shard [0-9]*$/uampc-shard 3/' "$TMP/old/shards/shard-0002-of-0003.txt"
expect_error 2 "shard-0002-of-0003.txt: shard result format 'uampc-shard 3'" "$UAMPC" merge "$TMP/old"
expect_error 2 "rerun that shard" "$UAMPC" merge "$TMP/old"

# SIGINT: the run stops with status 1, and leaves neither a table nor temporary files.
"$UAMPC" run "$cfg" --set "$grid" --trials 5000 --out "$TMP/int" --quiet >/dev/null 2>"$TMP/int.err" &
pid=$!
sleep 1
kill -INT $pid
status=0
wait $pid || status=$?
[ $status -eq 1 ] || fail "interrupted run exited $status, wanted 1"
grep -q "interrupted" "$TMP/int.err" || fail "no 'interrupted' message: $(cat "$TMP/int.err")"
[ ! -e "$TMP/int/table.csv" ] || fail "an interrupted run wrote a table"
[ -z "$(find "$TMP" -name '.*.tmp.*')" ] || fail "temporary files left behind"
finish
