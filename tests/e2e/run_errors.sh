# Bad input: exit status 2, a message naming the key (or file and line), nothing written.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)
out=$TMP/never

bad() {  # bad 'expected text' --set ... : runs and checks that nothing was written
  local text=$1
  shift
  expect_error 2 "$text" "$UAMPC" run "$cfg" --out "$out" --quiet "$@"
  [ ! -e "$out" ] || { fail "output written despite the error ($*)"; rm -rf "$out"; }
}

bad "simulation.tau" --set simulation.tau=0
bad "simulation.tau" --set simulation.tau=-0.1
bad "simulation.steps" --set simulation.steps=0
bad "controller.horizon" --set controller.horizon=0
bad "human" --set 'human.covariance=[[1, 0, 0], [0, -1, 0], [0, 0, 1]]' --set 'human.stddev=null'
bad "controller.R" --set 'controller.R=0'
bad "controller.Q" --set 'controller.Q=-1'
bad "401" --set simulation.steps=300
bad "simulation.tau" --set simulation.tau=.nan
bad "controller.Q" --set 'controller.Q=.inf'
bad "no_such_file.csv" --set "trajectories={A: $TMP/no_such_file.csv}"
bad "elbow_flx_joint" --set 'robot.initial.joints={elbow_flx_joint: 0.1}'
bad "controller.horizn" --set controller.horizn=3
bad "did you mean 'controller.horizon'" --set controller.horizn=3
bad "did you mean 'controllers.nbhu.preview'" --set controllers.nbhu.previw=none
bad "unknown controller kind 'ua_dar'; did you mean 'ua_dare'?" --set controllers.extra.kind=ua_dar
bad "baseline is required" --set 'controllers={a: {kind: ua_dare}, b: {kind: ua_dare, belief: none}}'
bad "controllers.nbhu.kind cannot be swept" --set 'sweep.controllers.nbhu.kind=[ua_dare]'
bad "trials" --trials -3
bad "--trials must be an integer >= 1, got 0" --trials 0
bad "shard" --shard 4/3

# A fixed LEQG theta below the last-stage bound (0.16 here) that breaks down later in the
# run: exit 2 at the step where it happens, naming the controller's theta, the step and the
# largest admissible value there, and nothing written. The same theta on the first 100
# steps alone runs, so the error is the step's, not a check before the run.
risky='controllers={nbhu: {kind: ua_dare, belief: none}, risky: {kind: leqg, belief: model, theta: 0.15}}'
bad "controllers.risky.theta: 0.15 is past the breakdown of the risk-sensitive criterion at step 107" \
  --set "$risky" --set baseline=nbhu
msg=$("$UAMPC" run "$cfg" --out "$out" --quiet --set "$risky" --set baseline=nbhu 2>&1 >/dev/null || true)
limit=$(sed -n 's/.*theta must be less than \([0-9.e+-]*\) at this step.*/\1/p' <<<"$msg")
if [ -z "$limit" ]; then
  fail "no largest admissible theta in: $msg"
else
  awk -v l="$limit" 'BEGIN { exit !(l > 0.12 && l < 0.15) }' || fail "largest admissible theta $limit not in (0.12, 0.15)"
fi
rm -rf "$out"
head -n 102 "$SRC/data/trajectories/A.csv" >"$TMP/A100.csv"
expect_error 0 "" "$UAMPC" run "$cfg" --out "$TMP/risky100" --quiet --set "$risky" --set baseline=nbhu \
  --set simulation.steps=100 --set "trajectories={A: $TMP/A100.csv}" --set output.per_step=false

# A comparison with the published table takes one row per trajectory, Q and q: another
# swept axis is refused before the run (and for a shard), naming the axis and the remedy.
bad "this grid also sweeps controller.horizon (2 values: 5, 10)" \
  --set "output.reference=$SRC/data/paper/table1.csv" --set 'sweep.controller.horizon=[5, 10]'
bad "--set controller.horizon=VALUE" --set "output.reference=$SRC/data/paper/table1.csv" \
  --set 'sweep.controller.horizon=[5, 10]' --shard 1/2
expect_error 2 "this grid also sweeps controller.horizon" "$UAMPC" validate "$cfg" \
  --set "output.reference=$SRC/data/paper/table1.csv" --set 'sweep.controller.horizon=[5, 10]'
"$UAMPC" run "$cfg" --out "$TMP/one_h" --quiet --set "output.reference=$SRC/data/paper/table1.csv" \
  --set 'sweep.controller.horizon=[10]' >/dev/null || fail "a one-value axis beside the reference was refused"

# An unknown key in the file itself: file, line and column, and the nearest valid key.
sed 's/^seed: 7/seeed: 7/' "$cfg" >"$TMP/cfg/typo.yaml"
expect_error 2 "typo.yaml:" "$UAMPC" run "$TMP/cfg/typo.yaml" --out "$out"
expect_error 2 "seed" "$UAMPC" run "$TMP/cfg/typo.yaml" --out "$out"
expect_error 2 "typo.yaml:13:1" "$UAMPC" validate "$TMP/cfg/typo.yaml"
[ ! -e "$out" ] || fail "output written for a config with a typo"

# A dotted key in the file is an error, not a silent default; so is a quoted number.
{ cat "$cfg"; echo "human.scale: 7"; } >"$TMP/cfg/dotted.yaml"
expect_error 2 "write human: {scale: 7}" "$UAMPC" run "$TMP/cfg/dotted.yaml" --out "$out"
bad "got '50' (a quoted string; write the number without quotes)" --set 'simulation.steps="50"'
[ ! -e "$out" ] || fail "output written for a dotted key"

# A robot of another URDF takes none of the Fetch's values: what it lacks is named, with
# what is accepted, and nothing is written. The arm: 7 revolute joints, a fixed tool link.
{
  echo '<robot name="arm"><link name="base"/>'
  for i in 1 2 3 4 5 6 7 8; do echo "<link name=\"l$i\"/>"; done
  parent=base
  for i in 1 2 3 4 5 6 7; do
    echo "<joint name=\"j$i\" type=\"revolute\"><parent link=\"$parent\"/><child link=\"l$i\"/>"
    echo "<origin xyz=\"0 0 0.2\"/><axis xyz=\"0 1 0\"/><limit lower=\"-2\" upper=\"2\" velocity=\"1\" effort=\"1\"/></joint>"
    parent=l$i
  done
  echo '<joint name="tool" type="fixed"><parent link="l7"/><child link="l8"/></joint></robot>'
} >"$TMP/arm.urdf"
arm=(--set "robot.urdf=$TMP/arm.urdf")
wheels=(--set robot.track_width=0.4 --set robot.max_wheel_speed=1)
bad "robot.tip must be given, the link that ends the arm chain below robot.root 'base' (links that end a chain below it: l8)" "${arm[@]}"
bad "robot.track_width must be given for the base model differential_drive" "${arm[@]}" --set robot.tip=l8
bad "robot.tip 'l2' is not below the root 'l5' in the URDF tree; robot.tip must be a link below robot.root 'l5'" \
  "${arm[@]}" "${wheels[@]}" --set robot.root=l5 --set robot.tip=l2
bad "robot.preset 'fetsh' is not a robot preset; did you mean 'fetch'? (presets found in" --set robot.preset=fetsh
bad "robot.mujoco.model must be given for robot.plant: mujoco" "${arm[@]}" "${wheels[@]}" --set robot.tip=l8 \
  --set robot.plant=mujoco
expect_error 2 "robot.tip must be given" "$UAMPC" validate "$cfg" "${arm[@]}"
# Given what it lacks, it runs; validate says where each value came from.
"$UAMPC" validate "$cfg" "${arm[@]}" "${wheels[@]}" --set robot.tip=l8 >"$TMP/arm.txt" 2>&1 ||
  fail "the arm with its tip and wheels given did not validate: $(cat "$TMP/arm.txt")"
for line in "  preset: none  # default" "  root: base  # from the URDF" "  tip: l8  # --set" "  locked: {}  # default" \
  "    joints: [0, 0, 0, 0, 0, 0, 0]  # from the URDF"; do
  grep -qxF "$line" "$TMP/arm.txt" || fail "validate of the arm lacks '$line': $(grep -A20 '^robot:' "$TMP/arm.txt")"
done
grep -qxF "  root: base_link  # preset fetch" <("$UAMPC" validate "$cfg") || fail "the Fetch's root is not marked as the preset's"

# A malformed trajectory file names the file and the line.
{ head -n 10 "$SRC/data/trajectories/A.csv"; echo "9,1,2"; } >"$TMP/short.csv"
bad "short.csv:11" --set "trajectories={A: $TMP/short.csv}"

# A controller name that builds a name the outputs already hold (issue 21) is refused
# before the run, for a shard and by validate alike, naming the controller and what it
# collides with: `human` would write its trace over the human's offsets file, `trials`
# and `x_sd` beside `x` would give table.csv two columns of one name.
human='controllers={human: {kind: ua_dare}, nbhu: {kind: ua_dare, belief: none}}'
bad "controllers.human: the name gives the file steps/pointPPP_trialTTTTT_human.csv (the per-step trace of \
controller human), which is also the human's offsets file; choose another name" \
  --set "$human" --set baseline=nbhu --set output.per_step=true --trials 1
bad "controllers.human: the name gives the file" --set "$human" --set baseline=nbhu --shard 1/2
expect_error 2 "controllers.human: the name gives the file" "$UAMPC" validate "$cfg" --set "$human" --set baseline=nbhu
bad "controllers.trials: the name gives the column trials in table.csv (the mean cost of controller trials), \
which is also the number of trials" --set 'controllers={trials: {kind: ua_dare}, nbhu: {kind: ua_dare, belief: none}}' \
  --set baseline=nbhu
bad "controllers.x_sd: the name gives the column x_sd in table.csv (the mean cost of controller x_sd), which is \
also the standard deviation of the cost of controller x" \
  --set 'controllers={x: {kind: ua_dare}, x_sd: {kind: ua_dare, belief: none}}' --set baseline=x
bad "controllers.Human: the name gives the file steps/pointPPP_trialTTTTT_Human.csv" \
  --set 'controllers={Human: {kind: ua_dare}, nbhu: {kind: ua_dare, belief: none}}' --set baseline=nbhu

expect_error 2 "No such file" "$UAMPC" run "$TMP/cfg/none.yaml"
expect_error 2 "" "$UAMPC" run
expect_error 2 "" "$UAMPC" run "$cfg" --no-such-flag
expect_error 0 "" "$UAMPC" validate "$cfg"
finish
