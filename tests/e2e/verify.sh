# uampc verify: a one-byte edit of any kind of output file (table, trials, comparison,
# per-step files of a controller and of the human) is named as changed (exit 1), a file
# removed as missing, a file added as extra; the figures, shards/ and logs/ are not
# covered; an output of an older uampc (no digests) and a directory that is no output are
# refused (exit 2). Identical runs record identical digests of their outputs: at another
# thread count, merged from shards, and continued with --resume.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)
head -n 42 "$SRC/data/trajectories/A.csv" >"$TMP/A40.csv"
every=(--quiet --set simulation.steps=40 --set "trajectories={A: $TMP/A40.csv}" --set 'sweep={trajectory: [A]}'
  --set output.trials=true --set output.per_step=true --set "output.reference=$SRC/data/paper/table1.csv")
"$UAMPC" run "$cfg" "${every[@]}" --set trials=3 --out "$TMP/run" >/dev/null || fail "the run failed"
out=$("$UAMPC" verify "$TMP/run") || fail "verify of a fresh run failed: $out"
[[ "$out" == *"all 14 files match"* ]] || fail "verify of a fresh run: $out"

# outputs: what sha256sum says of each file, every file but the manifest listed.
outputs() { sed -n '/^outputs:/,$p' "$1/manifest.yaml"; }
listed=$(outputs "$TMP/run" | sed -n 's/^  \([^:]*\): [0-9a-f]\{64\}$/\1/p' | sort)
actual=$(cd "$TMP/run" && find . -type f ! -name manifest.yaml | sed 's|^\./||' | sort)
[ "$listed" = "$actual" ] || fail "the manifest lists $listed, the directory holds $actual"
for f in table.csv steps/point000_trial00001_human.csv; do
  want=$(cd "$TMP/run" && sha256sum "$f" | cut -d' ' -f1)
  grep -qx "  $f: $want" "$TMP/run/manifest.yaml" || fail "the digest of $f is not sha256sum's $want"
done

# One byte of each kind of file: named, and nothing else.
flip() {  # FILE: one byte in its middle, changed
  python3 - "$1" <<'PY'
import sys
p = sys.argv[1]
b = bytearray(open(p, "rb").read())
b[len(b) // 2] ^= 0x01
open(p, "wb").write(b)
PY
}
for f in table.csv trials.csv comparison.csv comparison.md comparison_figures.csv steps/point000_trial00002_bhu.csv \
  steps/point000_trial00000_nbhu.csv steps/point000_trial00001_human.csv; do
  rm -rf "$TMP/edit"
  cp -a "$TMP/run" "$TMP/edit"
  flip "$TMP/edit/$f"
  [ "$(cmp -l "$TMP/edit/$f" "$TMP/run/$f" | wc -l)" -eq 1 ] || fail "the edit of $f is not one byte"
  status=0
  msg=$("$UAMPC" verify "$TMP/edit") || status=$?
  [ "$status" -eq 1 ] || fail "verify after a one-byte edit of $f: exit $status: $msg"
  [ "$(head -n 1 <<<"$msg")" = "changed: $f" ] || fail "verify after a one-byte edit of $f: $msg"
  [[ "$msg" == *"1 changed, 0 missing, 0 extra, of the 14 files"* ]] || fail "verify's verdict for $f: $msg"
done

# Missing and extra; the figures, shards/ and logs/ are not outputs of the run.
rm -rf "$TMP/edit"
cp -a "$TMP/run" "$TMP/edit"
rm "$TMP/edit/steps/point000_trial00001_bhu.csv"
cp "$TMP/edit/steps/point000_trial00000_bhu.csv" "$TMP/edit/steps/point000_trial00009_bhu.csv"
echo note >"$TMP/edit/notes.txt"
expect_error 1 "missing: steps/point000_trial00001_bhu.csv" "$UAMPC" verify "$TMP/edit"
expect_error 1 "extra: notes.txt" "$UAMPC" verify "$TMP/edit"
expect_error 1 "extra: steps/point000_trial00009_bhu.csv" "$UAMPC" verify "$TMP/edit"
rm -rf "$TMP/edit"
cp -a "$TMP/run" "$TMP/edit"
mkdir -p "$TMP/edit/logs" "$TMP/edit/shards"
echo log >"$TMP/edit/logs/merge.log"
echo png >"$TMP/edit/table1.png"
msg=$("$UAMPC" verify "$TMP/edit") || fail "figures and logs made verify fail: $msg"
[[ "$msg" == *"not covered by digests: logs/, shards/, table1.png"* ]] || fail "verify does not say what it left out: $msg"

# Not an output, or an output of an older uampc: exit 2, saying so.
mkdir -p "$TMP/plain"
expect_error 2 "is not a uampc output directory" "$UAMPC" verify "$TMP/plain"
expect_error 2 "is not a directory" "$UAMPC" verify "$TMP/nothing"
sed -i '/^outputs:/,$d; s/^format: uampc-output 2$/format: uampc-output 1/' "$TMP/edit/manifest.yaml"
expect_error 2 "written by an older uampc (format uampc-output 1)" "$UAMPC" verify "$TMP/edit"
rm -rf "$TMP/edit"
cp -a "$TMP/run" "$TMP/edit"
sed -i 's|^  table.csv: .*|  ../table.csv: 0000000000000000000000000000000000000000000000000000000000000000|' "$TMP/edit/manifest.yaml"
expect_error 2 "'../table.csv' is not the name of a file under the output directory" "$UAMPC" verify "$TMP/edit"

# The same outputs, the same digests: another thread count, shards merged, a resumed run.
"$UAMPC" run "$cfg" "${every[@]}" --set trials=3 --threads 2 --out "$TMP/again" >/dev/null
[ "$(outputs "$TMP/again")" = "$(outputs "$TMP/run")" ] || fail "two identical runs record other output digests"
for f in $actual; do cmp -s "$TMP/run/$f" "$TMP/again/$f" || fail "$f differs between identical runs"; done
for i in 1 2; do
  "$UAMPC" run "$cfg" "${every[@]}" --set trials=3 --shard "$i/2" --out "$TMP/merged" >/dev/null || fail "shard $i/2"
done
"$UAMPC" merge "$TMP/merged" >/dev/null || fail "merge"
"$UAMPC" verify "$TMP/merged" >/dev/null || fail "verify of a merged output: $("$UAMPC" verify "$TMP/merged")"
[ "$(outputs "$TMP/merged")" = "$(outputs "$TMP/run")" ] || fail "the merged outputs' digests differ from the run's"
for i in 1 2; do
  grep -q "^  - {role: shard, path: $TMP/merged/shards/shard-000$i-of-0002.txt, sha256: $(sha256sum \
    "$TMP/merged/shards/shard-000$i-of-0002.txt" | cut -d' ' -f1)}" "$TMP/merged/manifest.yaml" ||
    fail "the merged manifest does not list shard $i/2 by its digest"
  grep -q "^  - {shard: $i/2, host: " "$TMP/merged/manifest.yaml" || fail "the merged manifest lacks where shard $i/2 ran"
done
grep -q "^  - {role: robot.urdf, path: $SRC/data/fetch.urdf, sha256: " "$TMP/merged/manifest.yaml" ||
  fail "the merged manifest lacks the shards' inputs"

# --resume: a run stopped once a piece is kept, then continued.
long=(--quiet --set simulation.steps=40 --set "trajectories={A: $TMP/A40.csv}" --set trials=1280 --set output.per_step=true)
"$UAMPC" run "$cfg" "${long[@]}" --threads 1 --out "$TMP/resumed" >/dev/null 2>"$TMP/stop.err" &
pid=$!
for _ in $(seq 600); do
  [ -n "$(ls "$TMP/.resumed.pieces"/job-* 2>/dev/null | head -n 1)" ] && break
  sleep 0.05
done
kill -TERM $pid 2>/dev/null || true
wait $pid 2>/dev/null || true
if ls "$TMP/.resumed.pieces"/job-* >/dev/null 2>&1; then
  "$UAMPC" run "$cfg" "${long[@]}" --out "$TMP/resumed" --resume >/dev/null 2>&1 || fail "the resumed run failed"
  grep -q "^resumed: " "$TMP/resumed/manifest.yaml" || fail "the run was not resumed: $(cat "$TMP/stop.err")"
  "$UAMPC" verify "$TMP/resumed" >/dev/null || fail "verify of a resumed run: $("$UAMPC" verify "$TMP/resumed")"
  "$UAMPC" run "$cfg" "${long[@]}" --out "$TMP/whole" >/dev/null
  [ "$(outputs "$TMP/resumed")" = "$(outputs "$TMP/whole")" ] || fail "the resumed run's output digests differ"
else
  fail "no piece was kept to resume from: $(cat "$TMP/stop.err")"
fi

finish
