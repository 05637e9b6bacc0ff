#!/usr/bin/env bash
# The MuJoCo plant's guards from the shell (fixes #29.4, #29.8, #29.9, #29.10): a timestep
# too fine for a count of physics steps, or for the work limit, is refused with exit 2
# naming what is accepted; a value whose forces would overflow is refused likewise; a
# MuJoCo error is a run error (exit 1, naming the point and the trial) that neither waits
# on stdin nor writes MUJOCO_LOG.TXT; and a stop request ends a run within a step, even
# one whose control steps take many physics steps, keeping the finished jobs.
# Usage: physics_guards.sh <uampc binary> <source dir>
source "$(dirname "$0")/lib/common.bash"

cfg=$(small_config)
head -n 42 "$SRC/data/trajectories/A.csv" >"$TMP/A40.csv"
m=(--quiet --set robot.plant=mujoco --set simulation.steps=40 --set "trajectories={A: $TMP/A40.csv}")
never=$TMP/never
refused() {  # refused 'expected text' args...: exit 2 with the text, nothing written, within 20 s
  local text=$1
  shift
  expect_error 2 "$text" timeout -k 5 20 "$UAMPC" run "$cfg" --out "$never" "${m[@]}" "$@"
  [ ! -e "$never" ] || { fail "output written despite the error ($*)"; rm -rf "$never"; }
}

# More than 2^31 physics steps per control step once wrapped round to a negative count:
# no physics step ran and every force was 0. Now a bound on the count, named.
refused "robot.mujoco.timestep = 1e-11 s makes 10000000000 physics steps per control step of simulation.tau = 0.1 s; at most 1000000 are accepted (a timestep of at least 1e-07 s)" \
  --set robot.mujoco.timestep=1e-11
refused "makes 2000000000 physics steps per control step" --set robot.mujoco.timestep=5e-11
# The work estimate counts physics steps: 10^5 per control step x 40 steps x 2
# controllers x 2000 trials = 1.6e10, past the limit (the closed-loop steps are not).
refused "160000 closed-loop steps and 16000000000 physics steps (2000 trials)" --set robot.mujoco.timestep=1e-6 --trials 2000
refused "more than 1e+10 physics steps" --set robot.mujoco.timestep=1e-6 --trials 2000

# Values whose forces would overflow are refused naming the key and the range.
refused "robot.mujoco.damping must be a number between 0 and 1e5 (N s/m, the human's damper to the tip), got 1e155" \
  --set robot.mujoco.coupling=spring --set robot.mujoco.damping=1e155
refused "robot.mujoco.stiffness must be a number between 0 and 1e6" --set robot.mujoco.coupling=spring \
  --set robot.mujoco.stiffness=1e300
refused "robot.mujoco.servo_gain must be a number > 0 and at most 1e4" --set robot.mujoco.servo_gain=1e200

# A MuJoCo error: a stack too small for the constraint of a joint at its range (the
# shoulder lift starts at its upper range, where gravity pulls it). MuJoCo's own handler
# would print "Press Enter to exit", wait on stdin, write MUJOCO_LOG.TXT and exit.
sed 's|<compiler angle="radian" inertiafromgeom="false"/>|&<size nstack="300"/>|' "$SRC/data/fetch_mujoco.xml" \
  >"$TMP/small_stack.xml"
grep -q 'nstack="300"' "$TMP/small_stack.xml" || fail "the test's edit did not set nstack"
mkdir -p "$TMP/cwd"
status=0
(cd "$TMP/cwd" && timeout -k 5 60 "$UAMPC" run "$cfg" --out "$TMP/stack" "${m[@]}" --trials 1 \
  --set "robot.mujoco.model=$TMP/small_stack.xml" --set "robot.initial.joints={shoulder_lift_joint: 1.518}" \
  </dev/null >"$TMP/stack.out" 2>"$TMP/stack.err") || status=$?
[ "$status" -eq 1 ] || fail "a MuJoCo error exited with $status (wanted 1): $(cat "$TMP/stack.err" "$TMP/stack.out")"
grep -q "grid point 0, trial 0: controller 'bhu' at step 0: the MuJoCo plant ($TMP/small_stack.xml) at t = .* s: MuJoCo failed in mj_forward: .*stack" \
  "$TMP/stack.err" || fail "the MuJoCo error does not name the point, trial and MuJoCo's message: $(cat "$TMP/stack.err")"
grep -q "Press Enter" "$TMP/stack.out" "$TMP/stack.err" && fail "MuJoCo's own handler ran"
[ ! -e "$TMP/cwd/MUJOCO_LOG.TXT" ] || fail "MuJoCo wrote MUJOCO_LOG.TXT"
[ ! -e "$TMP/stack" ] || fail "output written by a failed run"
leftover=$(find "$TMP" -maxdepth 1 -name '.stack.*' ! -name .stack.lock)  # the lock stays (docs/outputs.md)
[ -z "$leftover" ] || fail "a failed run left $leftover behind"

# A stop request within a job: point 0 (the default timestep) finishes at once; point 1
# (10^5 physics steps per control step, about a minute) is under way when SIGINT comes,
# and the run ends within a few seconds, keeping point 0's job for --resume.
slow=("${m[@]}" --trials 1 --threads 1 --set 'sweep={robot.mujoco.timestep: [0.002, 0.000001]}')
pieces=$TMP/.slow.pieces
stop_run() {  # stop_run SIGNAL LOG [args]: starts the slow run, signals it once point 0 is kept, times the exit
  local sig=$1 log=$2
  shift 2
  "$UAMPC" run "$cfg" --out "$TMP/slow" "${slow[@]}" "$@" </dev/null >/dev/null 2>"$log" &
  local pid=$! waited=0
  while [ ! -e "$pieces/job-000000.txt" ] && [ $waited -lt 300 ]; do sleep 0.1; waited=$((waited + 1)); done
  sleep 0.5
  local start=$SECONDS
  kill "-$sig" "$pid"
  local rc=0
  wait "$pid" || rc=$?
  local took=$((SECONDS - start))
  [ "$rc" -eq 1 ] || fail "the stopped run ($sig) exited with $rc (wanted 1): $(cat "$log")"
  [ "$took" -le 5 ] || fail "the run took $took s to stop after $sig (a step takes milliseconds)"
  grep -q "interrupted after 1 of 2 jobs" "$log" || fail "the stopped run does not say it was interrupted: $(cat "$log")"
  grep -q "the 1 finished jobs are kept: run the same command with --resume" "$log" ||
    fail "the stopped run does not keep its finished job: $(cat "$log")"
}
stop_run INT "$TMP/slow1.err"
[ -e "$pieces/job-000000.txt" ] || fail "the finished job's piece is gone"
stop_run TERM "$TMP/slow2.err" --resume
grep -q "resuming: 1 of 2 jobs were finished before and are kept" "$TMP/slow2.err" ||
  fail "--resume did not continue from the kept job: $(cat "$TMP/slow2.err")"
[ ! -e "$TMP/slow" ] || fail "an interrupted run published its outputs"

finish
