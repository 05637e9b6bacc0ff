# An installed uampc finds its data under PREFIX/share/uampc, from any working directory
# and after the prefix is moved; without it, it says where it looked (exit status 2).
source "$(dirname "$0")/lib/common.bash" "$@"
unset UAMPC_DATA_DIR
build=$(dirname "$UAMPC")
prefix=$TMP/prefix

cmake --install "$build" --prefix "$prefix" >"$TMP/install.log" 2>&1 || fail "cmake --install: $(cat "$TMP/install.log")"
[ -x "$prefix/bin/uampc" ] || fail "no bin/uampc"
for f in fetch.urdf fetch_mujoco.xml presets/fetch.yaml trajectories/A.csv trajectories/B.csv trajectories/C.csv paper/table1.csv configs/example.yaml; do
  [ -f "$prefix/share/uampc/$f" ] || fail "no share/uampc/$f"
done
cmp -s "$SRC/data/fetch.urdf" "$prefix/share/uampc/fetch.urdf" || fail "installed fetch.urdf differs"
cmp -s "$SRC/data/fetch_mujoco.xml" "$prefix/share/uampc/fetch_mujoco.xml" || fail "installed fetch_mujoco.xml differs"
cmp -s "$SRC/data/presets/fetch.yaml" "$prefix/share/uampc/presets/fetch.yaml" || fail "installed presets/fetch.yaml differs"

# The example config, copied out of the source tree with its trajectories but without
# robot.urdf: the default robot is the installed one. Run from an unrelated directory,
# with one grid point.
mkdir -p "$TMP/elsewhere/conf"
cp -r "$SRC/data/trajectories" "$TMP/elsewhere/conf/"
sed -e '/^  urdf:/d' -e 's|\.\./data/trajectories/|trajectories/|' \
  "$SRC/configs/example.yaml" >"$TMP/elsewhere/conf/exp.yaml"
grep -q urdf "$TMP/elsewhere/conf/exp.yaml" && fail "the copied config still names robot.urdf"
cd "$TMP/elsewhere"
run_args=(run conf/exp.yaml --set 'sweep={trajectory: [A]}' --out out --quiet)
"$prefix/bin/uampc" "${run_args[@]}" >run.log 2>&1 || fail "installed uampc run failed: $(cat run.log)"
[ "$(wc -l <out/table.csv 2>/dev/null)" -eq 2 ] || fail "table.csv should hold a header and one row: $(cat out/table.csv)"
"$prefix/bin/uampc" validate conf/exp.yaml >validate.txt 2>&1 || fail "validate: $(cat validate.txt)"
grep -q "$prefix/share/uampc/fetch.urdf" validate.txt || fail "resolved robot.urdf is not the installed one: $(grep urdf validate.txt)"

# The installed configs work as they are: their paths point at the installed data.
"$prefix/bin/uampc" validate "$prefix/share/uampc/configs/example.yaml" >/dev/null 2>"$TMP/v.err" ||
  fail "installed configs/example.yaml: $(cat "$TMP/v.err")"
# All of configs/, its subdirectories too, as the README says.
while IFS= read -r rel; do
  [ -f "$prefix/share/uampc/configs/$rel" ] || fail "configs/${rel#./} is not installed"
done < <(cd "$SRC/configs" && find . -name '*.yaml')
[ -f "$prefix/share/uampc/configs/readings/literal.yaml" ] || fail "configs/readings/ is not installed"
"$prefix/bin/uampc" validate "$prefix/share/uampc/configs/readings/literal.yaml" >/dev/null 2>"$TMP/v.err" ||
  fail "installed configs/readings/literal.yaml: $(cat "$TMP/v.err")"
# The MuJoCo plant's default model is the installed one.
"$prefix/bin/uampc" validate "$prefix/share/uampc/configs/table1_mujoco.yaml" >mujoco.txt 2>&1 ||
  fail "installed configs/table1_mujoco.yaml: $(cat mujoco.txt)"
grep -q "model: \"*$prefix/share/uampc/fetch_mujoco.xml" mujoco.txt ||
  fail "resolved robot.mujoco.model is not the installed one: $(grep model: mujoco.txt)"
# An installed config writes into the current directory, never inside the prefix.
"$prefix/bin/uampc" run "$prefix/share/uampc/configs/table1.yaml" --set 'sweep={trajectory: [A]}' \
  --set output.per_step=false --quiet >table1.log 2>&1 || fail "installed table1.yaml: $(cat table1.log)"
[ -f out/table1/table.csv ] || fail "installed table1.yaml did not write out/table1/ in the current directory"
[ -e "$prefix/share/uampc/out" ] && fail "installed table1.yaml wrote inside the prefix: $(ls "$prefix/share/uampc/out")"

# The prefix moved elsewhere: nothing points back at the old place.
mv "$prefix" "$TMP/moved"
"$TMP/moved/bin/uampc" kinematics --joints 0,0,0.6,0,-1.5,0,0.9,0 >"$TMP/k.json" 2>&1 ||
  fail "moved prefix: kinematics: $(cat "$TMP/k.json")"

# The Python module, when the build has it: installed into the interpreter's site directory
# under the prefix, it imports from there and finds the prefix's data (moved with it), and
# gives the installed CLI's kinematics.
site=$(sed -n 's/^UAMPC_PYTHON_INSTALL_DIR:[A-Z]*=//p' "$build/CMakeCache.txt")
python=$(sed -n 's/^Python_EXECUTABLE:[A-Z]*=//p' "$build/CMakeCache.txt")
if [ -n "$site" ] && [ -d "$build/python/uampc" ]; then
  [ -f "$TMP/moved/$site/uampc/__init__.py" ] || fail "the Python package is not installed in PREFIX/$site/uampc"
  PYTHONPATH=$TMP/moved/$site "$python" - "$TMP/moved" "$TMP/k.json" >"$TMP/py.log" 2>&1 <<'PY' ||
import json, sys, uampc
prefix, cli = sys.argv[1], json.load(open(sys.argv[2]), parse_int=float)
assert uampc.__file__.startswith(prefix), uampc.__file__
robot = uampc.Robot()
assert robot.urdf == prefix + "/share/uampc/fetch.urdf", robot.urdf
pose = robot.pose([0, 0, 0.6, 0, -1.5, 0, 0.9, 0])
assert list(pose) == cli["pose"], (list(pose), cli["pose"])
PY
    fail "the installed Python module: $(cat "$TMP/py.log")"
fi

# UAMPC_DATA_DIR overrides the search, and is then the only place searched.
cp -r "$TMP/moved/share/uampc" "$TMP/data"
UAMPC_DATA_DIR=$TMP/data "$TMP/moved/bin/uampc" validate conf/exp.yaml >validate2.txt 2>&1 ||
  fail "UAMPC_DATA_DIR=$TMP/data: $(cat validate2.txt)"
grep -q "$TMP/data/fetch.urdf" validate2.txt || fail "UAMPC_DATA_DIR not used: $(grep urdf validate2.txt)"
expect_error 2 "searched \$UAMPC_DATA_DIR=$TMP/none" \
  env UAMPC_DATA_DIR="$TMP/none" "$TMP/moved/bin/uampc" run conf/exp.yaml --out out2 --quiet
[ -e out2 ] && fail "a failed run wrote its output directory"
# Without any data: both places next to the executable are named.
rm -r "$TMP/moved/share"
expect_error 2 "searched $TMP/moved/bin/share/uampc and $TMP/moved/share/uampc" \
  "$TMP/moved/bin/uampc" kinematics --joints 0,0,0.6,0,-1.5,0,0.9,0
finish
