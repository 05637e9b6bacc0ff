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
base=(--quiet --set robot.plant=mujoco --set simulation.steps=40 --set "trajectories={A: $TMP/A40.csv}"
  --set output.per_step=true)
short=("${base[@]}" --trials 2)
"$UAMPC" run "$cfg" --out "$TMP/one" --threads 1 "${short[@]}" >/dev/null || fail "a short mujoco run failed"
"$UAMPC" run "$cfg" --out "$TMP/two" --threads 2 "${short[@]}" >/dev/null || fail "a short mujoco run on 2 threads failed"
step_file=$(find "$TMP/one" -name '*.csv' -path '*step*' | head -1)
[ -n "$step_file" ] && head -1 "$step_file" | grep -q "servo_torque,servo_error,force_ratio" ||
  fail "the per-step file lacks the plant's diagnostics: $step_file"
diff -r -x manifest.yaml "$TMP/one" "$TMP/two" >/dev/null || fail "1 and 2 threads differ"
# Shards + merge: the same table as one process (two grid points, one shard each: the
# human moving only the reference, and coupled by the spring, so the per-trial measures of
# one point are blank at the other).
sweep='sweep={robot.mujoco.coupling: [none, spring]}'
for i in 1 2; do
  "$UAMPC" run "$cfg" --out "$TMP/sharded" --threads 1 "${short[@]}" --set "$sweep" \
    --set output.trials=true --shard $i/2 >/dev/null || fail "mujoco shard $i/2 failed"
done
"$UAMPC" merge "$TMP/sharded" >/dev/null || fail "merging the mujoco shards failed"
"$UAMPC" run "$cfg" --out "$TMP/whole" --threads 2 "${short[@]}" --set "$sweep" \
  --set output.trials=true >/dev/null || fail "the unsharded mujoco run failed"
cmp -s "$TMP/whole/table.csv" "$TMP/sharded/table.csv" || fail "merged mujoco shards differ from one run (table.csv)"
cmp -s "$TMP/whole/trials.csv" "$TMP/sharded/trials.csv" || fail "merged mujoco shards differ from one run (trials.csv)"
# The per-trial measures: the servos' at both points, the interaction's only where the
# spring couples the human; paired with the baseline in table.csv.
"$PY" - "$TMP/whole" <<'PYEOF' || fail "the per-trial measures are not where they belong"
import csv, sys
d = sys.argv[1]
table = list(csv.DictReader(open(f"{d}/table.csv")))
trials = list(csv.DictReader(open(f"{d}/trials.csv")))
assert [r["robot.mujoco.coupling"] for r in table] == ["none", "spring"], table
def number(x):
    assert x != "", "blank"
    return float(x)
for r in table:
    for c in ("bhu_torque_rms_mean", "nbhu_actuator_work_median", "diff_torque_rms_mean", "bhu_torque_rms_lower_fraction"):
        number(r[c])
none, spring = table
for c in ("bhu_interaction_rms_mean", "diff_interaction_peak_ci95_lo", "bhu_human_work_lower_fraction"):
    assert none[c] == "", (c, none[c])
assert number(spring["bhu_interaction_rms_mean"]) > 0
assert number(spring["bhu_interaction_peak_mean"]) >= number(spring["bhu_interaction_rms_mean"])
for r in trials:
    number(r["bhu_torque_rms"]), number(r["nbhu_actuator_work"])
    assert (r["bhu_interaction_rms"] == "") == (r["point"] == "0"), r
# The table's mean is the trials' mean, and its paired difference is baseline - controller.
rows = [r for r in trials if r["point"] == "1"]
mean = sum(float(r["bhu_interaction_rms"]) for r in rows) / len(rows)
assert abs(mean - float(spring["bhu_interaction_rms_mean"])) <= 1e-12 * mean, (mean, spring["bhu_interaction_rms_mean"])
gap = sum(float(r["nbhu_human_work"]) - float(r["bhu_human_work"]) for r in rows) / len(rows)
assert abs(gap - float(spring["diff_human_work_mean"])) <= 1e-9 * (1 + abs(gap)), (gap, spring["diff_human_work_mean"])
PYEOF

# The human coupled by a spring: the interaction columns follow the plant's others.
"$UAMPC" run "$cfg" --out "$TMP/spring" --threads 1 "${short[@]}" --set robot.mujoco.coupling=spring >/dev/null ||
  fail "a short run with the spring coupling failed"
head -1 "$TMP/spring/steps/point000_trial00000_bhu.csv" |
  grep -q "force_ratio,interaction_x,interaction_y,interaction_z,interaction_force,torque_shoulder_pan_joint,.*,torque_wrist_roll_joint$" ||
  fail "the spring run's per-step file lacks the interaction columns"
# The output-size estimate counts the plant's per-step columns: 40000 trials of that run are
# refused (more than 100 000 files) with an estimated size within 15% of 20000 times the
# two trials' per-step files.
actual=$(cat "$TMP/spring/steps/"*.csv | wc -c)
msg=$("$UAMPC" run "$cfg" --out "$TMP/never" "${base[@]}" --set robot.mujoco.coupling=spring --trials 40000 2>&1 \
  >/dev/null || true)
check_estimate "$msg" "$actual" 20000
[ ! -e "$TMP/never" ] || fail "output written for a refused run"
# scripts/physics_summary.py reads such a run's table (and draws the figure), and refuses,
# with exit 2 naming what is missing, a run whose plant reports no interaction.
"$PY" "$SRC/scripts/physics_summary.py" "$TMP/spring" --figure "$TMP/physics.png" >"$TMP/summary.md" ||
  fail "physics_summary.py failed on a spring run"
grep -q '^| A | 10000 | 1 | ' "$TMP/summary.md" || fail "physics_summary.py printed no row for A, 10000, 1: $(cat "$TMP/summary.md")"
[ -s "$TMP/physics.png" ] || fail "physics_summary.py drew no figure"
expect_error 2 "lacks" "$PY" "$SRC/scripts/physics_summary.py" "$TMP/one"

finish
