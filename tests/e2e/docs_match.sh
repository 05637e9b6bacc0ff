# The docs describe what is there: every controller kind of the registry is listed in
# docs/config.md's `controllers.NAME.kind` row and has its section; every directory the
# README says the build copies beside the executable is there, configs/ with all its
# subdirectories; and the copied configs run from anywhere without writing into the data
# directory.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)

# The kinds, as uampc itself names them when given an unknown one.
msg=$("$UAMPC" validate "$cfg" --set controllers.a.kind=no_such_kind 2>&1) && fail "an unknown kind validated"
kinds=$(sed -n 's/.*unknown controller kind .no_such_kind. (kinds: \(.*\)).*/\1/p' <<<"$msg" | tr -d ',')
[ -n "$kinds" ] || fail "no list of kinds in: $msg"
row=$(grep '^| `controllers.NAME.kind` |' "$SRC/docs/config.md")
[ -n "$row" ] || fail "docs/config.md has no controllers.NAME.kind row"
for k in $kinds; do
  [[ "$row" == *"\`$k\`"* ]] || fail "docs/config.md's controllers.NAME.kind row omits $k: $row"
  grep -qx "### kind \`$k\`" "$SRC/docs/config.md" || fail "docs/config.md has no section '### kind \`$k\`'"
done
# ... and the row names no kind the registry lacks.
for k in $(sed -n 's/.*registry.cpp`): \(.*\) |$/\1/p' <<<"$row" | tr -d '`,'); do
  [[ " $kinds " == *" $k "* ]] || fail "docs/config.md names a kind $k that uampc does not have ($kinds)"
done

# README, "Where the data is found": the build copies these beside the executable.
share=$(dirname "$UAMPC")/share/uampc
grep -q 'the build copies `fetch.urdf`, `trajectories/`, `paper/` and `configs/`' "$SRC/README.md" ||
  fail "README no longer says what the build copies; update this test with it"
[ -f "$share/fetch.urdf" ] || fail "no $share/fetch.urdf"
for d in trajectories paper presets; do
  for f in "$SRC/data/$d"/*; do [ -f "$share/$d/$(basename "$f")" ] || fail "no $share/$d/$(basename "$f")"; done
done
n=0
cd "$TMP"
while IFS= read -r rel; do
  n=$((n + 1))
  copy=$share/configs/$rel
  [ -f "$copy" ] || { fail "configs/$rel is not copied to $copy"; continue; }
  grep -n '^ *directory:' "$copy" && fail "$copy keeps an output.directory"
  name=$(basename "$rel" .yaml)
  "$UAMPC" validate "$copy" >"$TMP/v.txt" 2>&1 || { fail "$copy does not validate: $(cat "$TMP/v.txt")"; continue; }
  grep -qx "  directory: $TMP/out/$name  # default" "$TMP/v.txt" ||
    fail "$copy would write to $(grep '^  directory:' "$TMP/v.txt"), not out/$name in the current directory"
done < <(cd "$SRC/configs" && find . -name '*.yaml' | sed 's|^\./||' | sort)
[ "$n" -gt 9 ] || fail "only $n configs found under $SRC/configs"
[ -f "$share/configs/readings/literal.yaml" ] || fail "configs/readings/ is not copied"
finish
