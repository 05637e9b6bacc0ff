# The manifest's `inputs`: every file a run reads by the SHA-256 of its bytes (the config
# file, the URDF, the trajectory, the MuJoCo model and the file it includes, the human
# replay), each digest what sha256sum says; a one-byte edit of any of them changes its
# digest, and only its.
source "$(dirname "$0")/lib/common.bash" "$@"
mkdir -p "$TMP/in/model/parts"
cp "$SRC/data/fetch.urdf" "$TMP/in/fetch.urdf"
head -n 12 "$SRC/data/trajectories/A.csv" >"$TMP/in/A10.csv"
# fetch_mujoco.xml with its actuators in parts/actuators.xml.
awk '/<actuator>/ { print "  <include file=\"parts/actuators.xml\"/>"; skip = 1 } !skip { print } /<\/actuator>/ { skip = 0 }' \
  "$SRC/data/fetch_mujoco.xml" >"$TMP/in/model/fetch.xml"
{
  echo '<mujoco>'
  sed -n '/<actuator>/,/<\/actuator>/p' "$SRC/data/fetch_mujoco.xml"
  echo '</mujoco>'
} >"$TMP/in/model/parts/actuators.xml"
{
  echo 't,hx,hy,hz'
  for t in $(seq 0 10); do echo "$t,0.00$t,-0.001,0.002"; done
} >"$TMP/in/human.csv"
cat >"$TMP/in/run.yaml" <<YAML
robot:
  preset: fetch
  urdf: fetch.urdf
  plant: mujoco
  mujoco: {model: model/fetch.xml}
simulation: {steps: 10, tau: 0.1}
controller: {horizon: 5, Q: 10000, R: 1}
human:
  mu: [0.0052, 0.0047, 0.0021]
  stddev: [0.014, 0.025, 0.010]
  replay: human.csv
trajectories:
  A: A10.csv
trajectory: A
seed: 7
YAML

run() {  # OUT
  "$UAMPC" run "$TMP/in/run.yaml" --quiet --out "$1" >/dev/null || fail "the run into $1 failed"
}
digest() {  # OUT FILE: the sha256 the manifest in OUT records for FILE
  sed -n "s|^  - {role: [^,]*, path: [^,]*$(basename "$2"), sha256: \([0-9a-f]*\)}$|\1|p" "$1/manifest.yaml"
}
files=(run.yaml fetch.urdf A10.csv model/fetch.xml model/parts/actuators.xml human.csv)
run "$TMP/base"
for f in "${files[@]}"; do
  want=$(sha256sum "$TMP/in/$f" | cut -d' ' -f1)
  [ "$(digest "$TMP/base" "$f")" = "$want" ] || fail "the manifest's digest of $f is not sha256sum's $want: $(grep -A8 '^inputs:' "$TMP/base/manifest.yaml")"
done
grep -q "^  - {role: \"robot.mujoco.model\[parts/actuators.xml\]\", path: .*parts/actuators.xml, sha256: " \
  "$TMP/base/manifest.yaml" || fail "the included file is not listed under its key"
# The preset the robot's values came from is an input too, by its installed file.
preset=$(sed -n 's|^  - {role: robot.preset, path: \([^,]*presets/fetch.yaml\), sha256: [0-9a-f]*}$|\1|p' "$TMP/base/manifest.yaml")
[ -n "$preset" ] && [ -f "$preset" ] || fail "the preset fetch is not listed as an input: $(grep -A9 '^inputs:' "$TMP/base/manifest.yaml")"
[ -z "$preset" ] || [ "$(digest "$TMP/base" "$preset")" = "$(sha256sum "$preset" | cut -d' ' -f1)" ] ||
  fail "the manifest's digest of $preset is not sha256sum's"
[ "$(sed -n '/^inputs:/,/^resolved_config:/p' "$TMP/base/manifest.yaml" | grep -c '^  - ')" -eq $((${#files[@]} + 1)) ] ||
  fail "the manifest lists other inputs than the ${#files[@]} files and the preset: $(sed -n '/^inputs:/,/^resolved_config:/p' "$TMP/base/manifest.yaml")"

# One byte of each file; its digest moves, the others' stay.
edits=(
  "run.yaml|seed: 7|seed: 8"
  "fetch.urdf|Kinematics-only|kinematics-only"
  "A10.csv|^10,0.9651122|10,0.9651123"
  "model/fetch.xml|<!-- The Fetch|<!-- the Fetch"
  "model/parts/actuators.xml|kv=\"1317.6\"|kv=\"1317.7\""
  "human.csv|^3,0.003,|3,0.004,"
)
for e in "${edits[@]}"; do
  IFS='|' read -r f from to <<<"$e"
  cp "$TMP/in/$f" "$TMP/orig"
  sed -i "0,/$from/s//$to/" "$TMP/in/$f"
  [ "$(cmp -l "$TMP/in/$f" "$TMP/orig" 2>/dev/null | wc -l)" -eq 1 ] || fail "the edit of $f is not one byte"
  run "$TMP/edited"
  for g in "${files[@]}"; do
    if [ "$g" = "$f" ]; then
      [ "$(digest "$TMP/edited" "$g")" != "$(digest "$TMP/base" "$g")" ] || fail "a one-byte edit of $f left its digest"
      [ "$(digest "$TMP/edited" "$g")" = "$(sha256sum "$TMP/in/$f" | cut -d' ' -f1)" ] || fail "the digest of the edited $f"
    else
      [ "$(digest "$TMP/edited" "$g")" = "$(digest "$TMP/base" "$g")" ] || fail "an edit of $f moved the digest of $g"
    fi
  done
  cp "$TMP/orig" "$TMP/in/$f"
done
finish
