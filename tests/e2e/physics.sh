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

finish
