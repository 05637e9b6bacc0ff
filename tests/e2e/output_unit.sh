# A run's outputs are one unit: a reused directory holds only the last run's files, a
# concurrent run is locked out, an interrupted or killed run leaves nothing visible and
# its temporaries are removed by the next run, oversized runs are refused.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)
head -n 52 "$SRC/data/trajectories/A.csv" >"$TMP/A50.csv"
short=(--set simulation.steps=50 --set "trajectories={A: $TMP/A50.csv}")
stale() { find "$TMP" -name '.*.tmp.*' -o -name '.*.staging.*'; }

# A second run into the same directory replaces the first run's files.
"$UAMPC" run "$cfg" "${short[@]}" --trials 3 --set output.trials=true --set output.per_step=true \
  --out "$TMP/reuse" --quiet >/dev/null
[ -f "$TMP/reuse/trials.csv" ] && [ -d "$TMP/reuse/steps" ] || fail "first run lacks trials.csv or steps/"
"$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/fresh" --quiet >/dev/null
"$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/reuse" --quiet >/dev/null
[ "$(cd "$TMP/reuse" && ls -A | tr '\n' ' ')" = "manifest.yaml table.csv " ] ||
  fail "the reused directory mixes runs: $(ls -A "$TMP/reuse")"
cmp -s "$TMP/fresh/table.csv" "$TMP/reuse/table.csv" || fail "table in a reused directory differs"
grep -q "output_directory: $TMP/reuse" "$TMP/reuse/manifest.yaml" || fail "manifest lacks the output directory"
grep -q "^argv: \[.*run, .*--out, $TMP/reuse, --quiet\]" "$TMP/reuse/manifest.yaml" ||
  fail "manifest lacks the command line: $(grep argv "$TMP/reuse/manifest.yaml")"

# A directory that is not a uampc output is never replaced (more below).
mkdir -p "$TMP/mine" && echo keep >"$TMP/mine/notes.txt"
expect_error 2 "$TMP/mine exists and is not a uampc output" "$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/mine" --quiet
[ "$(cat "$TMP/mine/notes.txt")" = keep ] && [ "$(ls -A "$TMP/mine")" = notes.txt ] || fail "a user's directory was touched"

# A second run while the first is writing: refused, naming the directory.
slow=(--set 'sweep={trajectory: [A, B, C], controller.Q: [10000, 5000]}' --trials 2000 --threads 1)
"$UAMPC" run "$cfg" "${slow[@]}" --set output.per_step=true --out "$TMP/busy" --quiet >/dev/null 2>"$TMP/busy.err" &
pid=$!
for _ in $(seq 100); do [ -n "$(ls -d "$TMP"/.busy.staging.* 2>/dev/null)" ] && break; sleep 0.1; done
expect_error 1 "output directory $TMP/busy is in use by another uampc run" \
  "$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/busy" --quiet
expect_error 1 "in use by another uampc run" "$UAMPC" run "$cfg" "${short[@]}" --shard 1/2 --out "$TMP/busy" --quiet
# Interrupted (per-step files already written in staging): nothing visible, the message says so.
sleep 0.5
kill -TERM $pid
status=0
wait $pid || status=$?
[ $status -eq 1 ] || fail "interrupted run exited $status, wanted 1"
grep -q "interrupted.*nothing was written" "$TMP/busy.err" || fail "interrupt message: $(cat "$TMP/busy.err")"
[ ! -e "$TMP/busy" ] || fail "an interrupted run left $(find "$TMP/busy")"
[ -z "$(stale)" ] || fail "an interrupted run left $(stale)"

# A failing run into an existing output leaves it as it was.
"$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/keep" --quiet >/dev/null
cp "$TMP/keep/table.csv" "$TMP/keep.before"
expect_error 2 "no_such_file.csv" "$UAMPC" run "$cfg" --set "trajectories={A: $TMP/no_such_file.csv}" --out "$TMP/keep" --quiet
cmp -s "$TMP/keep.before" "$TMP/keep/table.csv" || fail "a failed run changed the table"

# kill -9: the next run removes the dead run's staging directory and succeeds.
"$UAMPC" run "$cfg" "${slow[@]}" --set output.per_step=true --out "$TMP/killed" --quiet >/dev/null 2>&1 &
pid=$!
for _ in $(seq 100); do [ -n "$(find "$TMP" -path '*/.killed.pieces/steps/*' 2>/dev/null | head -n 1)" ] && break; sleep 0.1; done
kill -KILL $pid
wait $pid 2>/dev/null || true
[ -n "$(ls -d "$TMP"/.killed.staging.* 2>/dev/null)" ] || fail "the killed run left no staging directory to test with"
"$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/killed" --quiet >/dev/null || fail "rerun after kill -9 failed"
cmp -s "$TMP/fresh/table.csv" "$TMP/killed/table.csv" || fail "rerun after kill -9: table differs"
[ -z "$(stale)" ] || fail "stale files after a rerun: $(stale)"
# The same for a shard killed while writing its result: a dead process's temporary goes.
mkdir -p "$TMP/killed/shards" && echo partial >"$TMP/killed/shards/.shard-0001-of-0002.txt.tmp.99999999.0"
"$UAMPC" run "$cfg" "${short[@]}" --shard 1/2 --out "$TMP/killed" --quiet >/dev/null || fail "shard rerun failed"
[ -z "$(stale)" ] || fail "stale files after a shard run: $(stale)"

# Resource limits: refused with the estimate before computing, unless --force.
expect_error 2 "--force" "$UAMPC" run "$cfg" "${short[@]}" --trials 40000 --set output.per_step=true --out "$TMP/big" --quiet
expect_error 2 "closed-loop steps" "$UAMPC" run "$cfg" --trials 2000000 --out "$TMP/big" --quiet
[ ! -e "$TMP/big" ] || fail "a refused run wrote $TMP/big"

# merge FILE...: shard files given directly.
"$UAMPC" run "$cfg" "${short[@]}" --shard 1/2 --out "$TMP/sh" --quiet >/dev/null
"$UAMPC" run "$cfg" "${short[@]}" --shard 2/2 --out "$TMP/sh" --quiet >/dev/null
"$UAMPC" merge "$TMP/sh/shards/shard-0001-of-0002.txt" "$TMP/sh/shards/shard-0002-of-0002.txt" >/dev/null ||
  fail "merge of shard files failed"
cmp -s "$TMP/fresh/table.csv" "$TMP/sh/table.csv" || fail "merged shard files differ from the single run"
cp "$TMP/sh/shards/"*.txt "$TMP/"
expect_error 2 "--out DIR" "$UAMPC" merge "$TMP/shard-0001-of-0002.txt" "$TMP/shard-0002-of-0002.txt"
"$UAMPC" merge "$TMP/shard-0001-of-0002.txt" "$TMP/shard-0002-of-0002.txt" --out "$TMP/m" >/dev/null ||
  fail "merge --out of shard files failed"
cmp -s "$TMP/fresh/table.csv" "$TMP/m/table.csv" || fail "merge --out table differs"
# A directory is replaced, or written into by a shard, only when uampc wrote everything in
# it (its manifest known by the format marker); anything else is refused with exit 2 naming
# the directory and what uampc did not write, and neither it nor what lies beside it changes.
state() { (cd "$(dirname "$1")" && find . -printf '%y %p %l\n' | sort && find . -type f -exec cksum {} + | sort); }
refused() {  # refused DIR 'the entries named' command...
  local dir=$1 entries=$2 before
  shift 2
  before=$(state "$dir")
  expect_error 2 "output directory $dir exists and is not a uampc output: it holds what uampc did not write ($entries)" \
    "$@"
  [ "$(state "$dir")" = "$before" ] || fail "refused, yet $* changed $dir or what lies beside it"
}
mkdir -p "$TMP/own/out"
printf 'title: my experiment\nnotes: notes.txt\n' >"$TMP/own/out/manifest.yaml"
echo keep >"$TMP/own/out/notes.txt"
own_list="manifest.yaml (not a manifest uampc wrote), notes.txt"
refused "$TMP/own/out" "$own_list" "$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/own/out" --quiet
refused "$TMP/own/out" "$own_list" "$UAMPC" run "$cfg" "${short[@]}" --shard 1/2 --out "$TMP/own/out" --quiet
refused "$TMP/own/out" "$own_list" "$UAMPC" merge "$TMP/sh" --out "$TMP/own/out"
# uampc's file names alone, or a manifest that names uampc without being one of its, are not enough.
mkdir -p "$TMP/names/out" && echo mine >"$TMP/names/out/table.csv"
refused "$TMP/names/out" "table.csv (beside no uampc manifest.yaml)" \
  "$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/names/out" --quiet
printf 'uampc: {version: 1}\ncommand: run\n' >"$TMP/names/out/manifest.yaml"
refused "$TMP/names/out" "manifest.yaml (not a manifest uampc wrote), table.csv (beside no uampc manifest.yaml)" \
  "$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/names/out" --quiet
# A uampc output with a user's file in it, or in its steps/.
"$UAMPC" run "$cfg" "${short[@]}" --trials 2 --set output.per_step=true --out "$TMP/extra/out" --quiet >/dev/null
echo keep >"$TMP/extra/out/notes.txt"
refused "$TMP/extra/out" "notes.txt" "$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/extra/out" --quiet
refused "$TMP/extra/out" "notes.txt" "$UAMPC" merge "$TMP/sh" --out "$TMP/extra/out"
"$UAMPC" run "$cfg" "${short[@]}" --trials 2 --set output.per_step=true --out "$TMP/steps/out" --quiet >/dev/null
echo keep >"$TMP/steps/out/steps/notes.txt"
refused "$TMP/steps/out" "steps/notes.txt" "$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/steps/out" --quiet
rm -f "$TMP/steps/out/steps/notes.txt"
# A manifest of a version before the marker is uampc's: the directory is replaced.
sed -i '/^format: /d' "$TMP/steps/out/manifest.yaml"
"$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/steps/out" --quiet >/dev/null ||
  fail "an output with an earlier manifest was refused"
[ "$(cd "$TMP/steps/out" && ls -A | tr '\n' ' ')" = "manifest.yaml table.csv " ] ||
  fail "not replaced: $(ls -A "$TMP/steps/out")"
first=$(head -n 1 "$TMP/steps/out/manifest.yaml")
[ "$first" = "format: uampc-output 2" ] || fail "the manifest begins: $first"

# --out naming a link: followed. The outputs go into the directory it names, the lock
# beside that directory, the link stays a link, and a later run replaces what is there.
mkdir -p "$TMP/disk/out"
ln -s disk/out "$TMP/link"
"$UAMPC" run "$cfg" "${short[@]}" --trials 2 --set output.trials=true --out "$TMP/link" --quiet >/dev/null
"$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/link" --quiet >/dev/null
[ -L "$TMP/link" ] || fail "the link was replaced: $(ls -ld "$TMP/link")"
[ "$(cd "$TMP/disk/out" && ls -A | tr '\n' ' ')" = "manifest.yaml table.csv " ] ||
  fail "the link's directory holds $(ls -A "$TMP/disk/out")"
cmp -s "$TMP/fresh/table.csv" "$TMP/disk/out/table.csv" || fail "table through a link differs"
[ -e "$TMP/disk/.out.lock" ] && [ ! -e "$TMP/.link.lock" ] || fail "the lock is not beside the link's directory"
for i in 1 2; do "$UAMPC" run "$cfg" "${short[@]}" --shard $i/2 --out "$TMP/link" --quiet >/dev/null; done
"$UAMPC" merge "$TMP/link" >/dev/null || fail "merge through a link failed"
[ -L "$TMP/link" ] && [ "$(cd "$TMP/disk/out" && ls -A | tr '\n' ' ')" = "manifest.yaml shards table.csv " ] ||
  fail "merge through a link: $(ls -ld "$TMP/link"; ls -A "$TMP/disk/out")"
cmp -s "$TMP/fresh/table.csv" "$TMP/disk/out/table.csv" || fail "merged table through a link differs"
# A link to nothing is refused, and nothing is created where it points.
ln -s "$TMP/nowhere/out" "$TMP/dangling"
expect_error 2 "output directory $TMP/dangling is a symbolic link to $TMP/nowhere/out, which does not exist" \
  "$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/dangling" --quiet
expect_error 2 "is a symbolic link to" "$UAMPC" merge "$TMP/sh" --out "$TMP/dangling"
[ -L "$TMP/dangling" ] && [ ! -e "$TMP/nowhere" ] || fail "a dangling --out was acted on"

# The console summary shows every grid axis.
"$UAMPC" run "$cfg" "${short[@]}" --set 'sweep={controller.R: [1, 2]}' --out "$TMP/axes" --quiet >"$TMP/axes.out"
head -n 1 "$TMP/axes.out" | grep -q "controller.R" || fail "summary lacks the controller.R axis: $(head -n 1 "$TMP/axes.out")"
[ -z "$(stale)" ] || fail "stale files: $(stale)"
finish
