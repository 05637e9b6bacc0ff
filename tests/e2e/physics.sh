#!/usr/bin/env bash
# The MuJoCo plant from the shell: the shipped model is what scripts/fetch_mjcf.py
# writes from data/fetch.urdf, and a model that differs by one digit is caught.
# Usage: physics.sh <uampc binary> <source dir>
source "$(dirname "$0")/lib/common.bash"
PY=/usr/bin/python3

if ! "$PY" "$SRC/scripts/fetch_mjcf.py" --check --out "$SRC/data/fetch_mujoco.xml"; then
  fail "data/fetch_mujoco.xml is not what scripts/fetch_mjcf.py writes"
fi
"$PY" "$SRC/scripts/fetch_mjcf.py" --out "$TMP/fetch_mujoco.xml"
cmp -s "$TMP/fetch_mujoco.xml" "$SRC/data/fetch_mujoco.xml" || fail "a fresh run of fetch_mjcf.py differs from data/"
sed 's/kv="1317.6"/kv="1317.7"/' "$TMP/fetch_mujoco.xml" >"$TMP/edited.xml"
cmp -s "$TMP/edited.xml" "$TMP/fetch_mujoco.xml" && fail "the edit of the test did not change the model"
expect_error 1 "differs from what scripts/fetch_mjcf.py writes" "$PY" "$SRC/scripts/fetch_mjcf.py" --check --out "$TMP/edited.xml"

# Bad values: exit 2 naming the key or the file (with MuJoCo's own message), nothing written.
cfg=$(small_config)
out=$TMP/never
bad() {  # bad 'expected text' --set ... : runs and checks that nothing was written
  local text=$1
  shift
  expect_error 2 "$text" "$UAMPC" run "$cfg" --out "$out" --quiet --set robot.plant=mujoco "$@"
  [ ! -e "$out" ] || { fail "output written despite the error ($*)"; rm -rf "$out"; }
}
bad "robot.mujoco.timestep = 0.003 s must divide simulation.tau = 0.1 s" --set robot.mujoco.timestep=0.003
bad "file not found: $TMP/absent.xml" --set "robot.mujoco.model=$TMP/absent.xml"
printf '<mujoco><worldbody><body name="a"><geom size="1"/></body></worldbody>\n' >"$TMP/unclosed.xml"
bad "robot.mujoco.model: $TMP/unclosed.xml: MuJoCo: XML parse error" --set "robot.mujoco.model=$TMP/unclosed.xml"
bad "robot.mujoco.model: $TMP/edited.xml" --set "robot.mujoco.model=$TMP/edited.xml" --set robot.locked='{torso_lift_joint: 0.2}'
expect_error 2 "which no grid point uses" "$UAMPC" validate "$cfg" --set robot.mujoco.gravity=false

# A short physics run: the plant's diagnostics in the per-step files, the same bytes on one
# thread and on two.
head -n 42 "$SRC/data/trajectories/A.csv" >"$TMP/A40.csv"
short=(--quiet --trials 2 --set robot.plant=mujoco --set simulation.steps=40 --set "trajectories={A: $TMP/A40.csv}"
  --set output.per_step=true)
"$UAMPC" run "$cfg" --out "$TMP/one" --threads 1 "${short[@]}" >/dev/null || fail "a short mujoco run failed"
"$UAMPC" run "$cfg" --out "$TMP/two" --threads 2 "${short[@]}" >/dev/null || fail "a short mujoco run on 2 threads failed"
step_file=$(find "$TMP/one" -name '*.csv' -path '*step*' | head -1)
[ -n "$step_file" ] && head -1 "$step_file" | grep -q "servo_torque,servo_error,force_ratio" ||
  fail "the per-step file lacks the plant's diagnostics: $step_file"
diff -r -x manifest.yaml "$TMP/one" "$TMP/two" >/dev/null || fail "1 and 2 threads differ"
# Shards + merge: the same table as one process (two grid points, one shard each).
for i in 1 2; do
  "$UAMPC" run "$cfg" --out "$TMP/sharded" --threads 1 "${short[@]}" --set 'sweep={human.scale: [1, 2]}' \
    --set output.trials=true --shard $i/2 >/dev/null || fail "mujoco shard $i/2 failed"
done
"$UAMPC" merge "$TMP/sharded" >/dev/null || fail "merging the mujoco shards failed"
"$UAMPC" run "$cfg" --out "$TMP/whole" --threads 2 "${short[@]}" --set 'sweep={human.scale: [1, 2]}' \
  --set output.trials=true >/dev/null || fail "the unsharded mujoco run failed"
cmp -s "$TMP/whole/table.csv" "$TMP/sharded/table.csv" || fail "merged mujoco shards differ from one run (table.csv)"
cmp -s "$TMP/whole/trials.csv" "$TMP/sharded/trials.csv" || fail "merged mujoco shards differ from one run (trials.csv)"

# The human coupled by a spring: the interaction columns follow the plant's others.
"$UAMPC" run "$cfg" --out "$TMP/spring" --threads 1 "${short[@]}" --set robot.mujoco.coupling=spring >/dev/null ||
  fail "a short run with the spring coupling failed"
head -1 "$TMP/spring/steps/point000_trial00000_bhu.csv" |
  grep -q "force_ratio,interaction_x,interaction_y,interaction_z,interaction_force$" ||
  fail "the spring run's per-step file lacks the interaction columns"

finish
