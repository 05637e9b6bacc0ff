# The experiment's identity covers every file a run reads, by content: a file the MuJoCo
# model includes, changed by one byte between two shards or before a --resume, makes them
# another experiment, refused (exit 2) naming the file, the pieces kept. And when a swept
# axis changes length, the refusal names the keys that differ, not every key.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)
head -n 12 "$SRC/data/trajectories/A.csv" >"$TMP/A10.csv"

# fetch_mujoco.xml with its actuators in parts/actuators.xml.
mkdir -p "$TMP/model/parts"
awk '/<actuator>/ { print "  <include file=\"parts/actuators.xml\"/>"; skip = 1 } !skip { print } /<\/actuator>/ { skip = 0 }' \
  "$SRC/data/fetch_mujoco.xml" >"$TMP/model/fetch.xml"
{
  echo '<mujoco>'
  sed -n '/<actuator>/,/<\/actuator>/p' "$SRC/data/fetch_mujoco.xml"
  echo '</mujoco>'
} >"$TMP/model/parts/actuators.xml"
grep -q 'include file="parts/actuators.xml"' "$TMP/model/fetch.xml" || fail "the test's model has no include"
grep -q '<actuator>' "$TMP/model/fetch.xml" && fail "the test's model kept its actuators"
cp "$TMP/model/parts/actuators.xml" "$TMP/actuators.orig"
# One byte of the included file: a servo's velocity gain (kv 1317.6 -> 1317.7).
edit() { sed 's/kv="1317.6"/kv="1317.7"/' "$TMP/actuators.orig" >"$TMP/model/parts/actuators.xml"; }
restore() { cp "$TMP/actuators.orig" "$TMP/model/parts/actuators.xml"; }
edit
cmp -s "$TMP/model/parts/actuators.xml" "$TMP/actuators.orig" && fail "the edit of the test did not change the file"
[ "$(cmp -l "$TMP/model/parts/actuators.xml" "$TMP/actuators.orig" | wc -l)" -eq 1 ] || fail "the edit changed more than one byte"
restore

mj=(--quiet --set robot.plant=mujoco --set "robot.mujoco.model=$TMP/model/fetch.xml" --set simulation.steps=10
  --set "trajectories={A: $TMP/A10.csv}" --set 'sweep={human.scale: [1, 2]}')
# The split model is MuJoCo's model of data/: the same table.
"$UAMPC" run "$cfg" "${mj[@]}" --set trials=4 --out "$TMP/split" >/dev/null || fail "a run of the split model failed"
"$UAMPC" run "$cfg" "${mj[@]}" --set trials=4 --set "robot.mujoco.model=$SRC/data/fetch_mujoco.xml" \
  --out "$TMP/whole" >/dev/null || fail "a run of data/fetch_mujoco.xml failed"
cmp -s "$TMP/split/table.csv" "$TMP/whole/table.csv" || fail "the split model's table differs from data/'s"

# Shards: 1/2 with the file as it was, 2/2 after the edit.
"$UAMPC" run "$cfg" "${mj[@]}" --set trials=4 --shard 1/2 --out "$TMP/sharded" >/dev/null || fail "shard 1/2 failed"
edit
"$UAMPC" run "$cfg" "${mj[@]}" --set trials=4 --shard 2/2 --out "$TMP/sharded" >/dev/null || fail "shard 2/2 failed"
expect_error 2 "belongs to a different experiment" "$UAMPC" merge "$TMP/sharded"
expect_error 2 "(they differ in robot.mujoco.model[parts/actuators.xml])" "$UAMPC" merge "$TMP/sharded"
[ ! -e "$TMP/sharded/table.csv" ] || fail "a refused merge wrote table.csv"
# With the file back as shard 1 read it, shard 2 again: they merge.
restore
"$UAMPC" run "$cfg" "${mj[@]}" --set trials=4 --shard 2/2 --out "$TMP/sharded" >/dev/null || fail "shard 2/2 again failed"
"$UAMPC" merge "$TMP/sharded" >/dev/null || fail "shards of one model did not merge"
cmp -s "$TMP/split/table.csv" "$TMP/sharded/table.csv" || fail "the merged table differs from the single run's"

# --resume: a run stopped once a piece is kept, the file edited, then resumed.
stop_after_a_piece() {  # OUT ARGS...
  local out=$1
  shift
  "$UAMPC" run "$cfg" "$@" --threads 1 --out "$out" >/dev/null 2>"$TMP/stop.err" &
  local pid=$!
  for _ in $(seq 600); do
    [ -n "$(ls "$TMP/.$(basename "$out").pieces"/job-* 2>/dev/null | head -n 1)" ] && break
    sleep 0.05
  done
  kill -TERM $pid 2>/dev/null || true
  wait $pid 2>/dev/null || true
  ls "$TMP/.$(basename "$out").pieces"/job-* >/dev/null 2>&1 || fail "no piece was kept to test with: $(cat "$TMP/stop.err")"
}
long=("${mj[@]}" --set trials=1280)
stop_after_a_piece "$TMP/resumed" "${long[@]}"
before=$(ls "$TMP/.resumed.pieces" | wc -l)
edit
expect_error 2 "is of another experiment (they differ in robot.mujoco.model[parts/actuators.xml])" \
  "$UAMPC" run "$cfg" "${long[@]}" --out "$TMP/resumed" --resume
[ "$(ls "$TMP/.resumed.pieces" | wc -l)" -eq "$before" ] || fail "a refused resume changed the pieces"
[ ! -e "$TMP/resumed" ] || fail "a refused resume wrote $TMP/resumed"
restore

# An axis of another length: only the axis and the sweep differ, at the merge and at --resume.
small=(--quiet --set simulation.steps=10 --set "trajectories={A: $TMP/A10.csv}" --set trials=2)
"$UAMPC" run "$cfg" "${small[@]}" --set 'sweep={human.scale: [1, 2, 4]}' --shard 1/2 --out "$TMP/axis" >/dev/null
"$UAMPC" run "$cfg" "${small[@]}" --set 'sweep={human.scale: [1, 2]}' --shard 2/2 --out "$TMP/axis" >/dev/null
expect_error 2 "(they differ in human.scale, sweep)" "$UAMPC" merge "$TMP/axis"
msg=$("$UAMPC" merge "$TMP/axis" 2>&1 || true)
for key in seed trials robot.urdf controller.R; do
  [[ "$msg" != *"$key"* ]] || fail "the merge refusal names $key, which did not change: $msg"
done
stop_after_a_piece "$TMP/axis_resume" "${small[@]}" --set trials=12800 --set 'sweep={human.scale: [1, 2, 4]}'
expect_error 2 "is of another experiment (they differ in human.scale, sweep)" \
  "$UAMPC" run "$cfg" "${small[@]}" --set trials=12800 --set 'sweep={human.scale: [1, 2]}' --out "$TMP/axis_resume" --resume
finish
