#!/usr/bin/env bash
# uampc kinematics from the shell: the default robot prints one JSON line, and bad
# input fails with exit status 2 and a one-line message naming the problem.
# Usage: kinematics.sh <uampc binary> <source dir>
set -u
uampc=$1
src=$2
fail=0

out=$("$uampc" kinematics --joints 0,0,0.6,0,-1.5,0,0.9,0 --base 1,2 2>/dev/null)
status=$?
if [[ $status -ne 0 ]]; then echo "default robot: exit $status"; fail=1; fi
if [[ $(printf '%s\n' "$out" | wc -l) -ne 1 || $out != '{"pose": ['*'], "jacobian": [['*']]}' ]]; then
  echo "default robot: unexpected output: $out"; fail=1
fi
# Same output when the shipped file is named explicitly.
explicit=$("$uampc" kinematics --robot "$src/data/fetch.urdf" --joints 0,0,0.6,0,-1.5,0,0.9,0 --base 1,2)
if [[ $explicit != "$out" ]]; then echo "explicit --robot differs from the default"; fail=1; fi

expect_error() {  # expected message fragment, then the arguments
  local want=$1; shift
  local err status
  err=$("$uampc" kinematics "$@" 2>&1 >/dev/null)
  status=$?
  if [[ $status -ne 2 ]]; then echo "$*: exit $status, expected 2"; fail=1; fi
  if [[ $(printf '%s\n' "$err" | wc -l) -ne 1 ]]; then echo "$*: message is not one line: $err"; fail=1; fi
  if [[ $err != *"$want"* ]]; then echo "$*: got '$err', expected it to contain '$want'"; fail=1; fi
}
expect_error "robot URDF file does not exist" --robot "$src/data/absent.urdf" --joints 0,0,0,0,0,0,0,0
expect_error "needs 8 comma-separated values" --joints 0,0
expect_error "is nan; values must be finite" --joints 0,0,0,0,nan,0,0,0
expect_error "tip 'nowhere' is not a link" --tip nowhere --joints 0,0,0,0,0,0,0,0
# A URDF with a cycle below the root, and one nested 100,000 elements deep: refused, not a
# hang or a crash.
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sed '/shoulder_pan_joint/,/<parent/s/torso_lift_link/wrist_roll_link/' "$src/data/fetch.urdf" >"$tmp/cycle.urdf"
expect_error "$tmp/cycle.urdf: malformed URDF: link '" --robot "$tmp/cycle.urdf" --joints 0,0,0,0,0,0,0,0
{ printf '<robot name="r">'; for _ in $(seq 100000); do printf '<a>'; done; printf '</robot>'; } >"$tmp/deep.urdf"
expect_error "$tmp/deep.urdf: malformed URDF: elements are nested more than 1000 deep" \
  --robot "$tmp/deep.urdf" --joints 0,0,0,0,0,0,0,0
exit $fail
