# An interrupted run continues with --resume. A run stopped by SIGINT, SIGTERM or kill -9
# at points spread over its length, then resumed (itself interrupted once more) until it
# publishes, writes the same table.csv, trials.csv and per-step files, byte for byte, as
# an uninterrupted run. A resume against a changed experiment is refused naming what
# differs, a damaged piece is computed again, a plain run starts afresh.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)
RANDOM=20261218  # the same interruption points in every run of this test
head -n 62 "$SRC/data/trajectories/A.csv" >"$TMP/A60.csv"
# 2 points x 5 jobs of 64 trials; the per-step files of every trial.
args=(--set 'sweep={controller.Q: [10000, 5000]}' --trials 320 --set output.trials=true --quiet)
steps=(--set simulation.steps=60 --set "trajectories={A: $TMP/A60.csv}" --set output.per_step=true)

same_outputs() {  # same_outputs REFERENCE DIR WHAT
  local f
  for f in table.csv trials.csv; do
    cmp -s "$1/$f" "$2/$f" || fail "$3: $f differs from the uninterrupted run's"
  done
  if [ -d "$1/steps" ]; then
    diff -rq "$1/steps" "$2/steps" >/dev/null || fail "$3: the per-step files differ: $(diff -rq "$1/steps" "$2/steps" | head -n 3)"
  fi
  [ -z "$(find "$TMP" -maxdepth 1 -name '.*.pieces' -newer "$TMP/start" 2>/dev/null)" ] ||
    fail "$3: pieces are left after publishing: $(find "$TMP" -maxdepth 1 -name '.*.pieces')"
}

# interrupt SIGNAL PIECES OUT ARGS...: runs uampc in the background and signals it once
# PIECES finished jobs are kept (or it ended), a random part of a job later: the points
# are random but the counts do not depend on how loaded the machine is.
interrupt() {
  local sig=$1 want=$2 out=$3
  shift 3
  "$UAMPC" run "$cfg" "$@" --threads 2 --out "$out" >/dev/null 2>>"$TMP/log" &
  local pid=$!
  for _ in $(seq 3000); do
    kill -0 "$pid" 2>/dev/null || break
    [ "$(ls "$TMP/.$(basename "$out").pieces" 2>/dev/null | grep -c '^job-')" -ge "$want" ] && break
    sleep 0.02
  done
  sleep "0.0$((RANDOM % 10))"
  kill "-$sig" "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
}

# Resumes until the run publishes (a resume that finds nothing kept starts afresh).
resume_to_end() {
  local out=$1
  shift
  for _ in 1 2 3; do
    "$UAMPC" run "$cfg" "$@" --out "$out" --resume >/dev/null 2>>"$TMP/log" && return 0
  done
  fail "--resume did not finish $out: $(tail -n 3 "$TMP/log")"
}

touch "$TMP/start"
for variant in plain steps; do
  extra=()
  [ $variant = steps ] && extra=("${steps[@]}")
  "$UAMPC" run "$cfg" "${args[@]}" "${extra[@]}" --threads 2 --out "$TMP/ref_$variant" >/dev/null
  i=0
  for sig in INT TERM KILL; do
    i=$((i + 1))
    out="$TMP/${variant}_$i"
    # After 1 to 6 of the 10 jobs, then (once) 1 or 2 jobs into the resume.
    first=$((1 + RANDOM % 6))
    interrupt "$sig" "$first" "$out" "${args[@]}" "${extra[@]}"
    interrupt "$sig" "$((first + 1 + RANDOM % 2))" "$out" "${args[@]}" "${extra[@]}" --resume
    resume_to_end "$out" "${args[@]}" "${extra[@]}"
    same_outputs "$TMP/ref_$variant" "$out" "$variant run stopped by SIG$sig, round $i"
  done
done
# The rounds exercised resuming from part of the jobs, not only from none or all.
grep -Eq "resuming: [1-9][0-9]* of 10 jobs" "$TMP/log" || fail "no round resumed from part of the jobs: $(cat "$TMP/log")"
grep -q "interrupted after .* jobs.*finished jobs are kept: run the same command with --resume" "$TMP/log" ||
  fail "no interrupted run said how to continue: $(cat "$TMP/log")"
grep -q "^resumed: .* of 10 jobs from an interrupted run" "$TMP"/plain_*/manifest.yaml ||
  fail "no manifest records that its run was resumed"

# A kept run: interrupted with SIGTERM once some pieces exist.
keep_some() {  # keep_some OUT [ARGS...]
  local out=$1
  shift
  "$UAMPC" run "$cfg" "${args[@]}" "$@" --threads 1 --out "$out" >/dev/null 2>"$TMP/keep.err" &
  local pid=$!
  for _ in $(seq 200); do
    [ -n "$(ls "$TMP/.$(basename "$out").pieces"/job-* 2>/dev/null | head -n 1)" ] && break
    sleep 0.05
  done
  kill -TERM $pid 2>/dev/null || true
  wait $pid 2>/dev/null || true
  ls "$TMP/.$(basename "$out").pieces"/job-* >/dev/null 2>&1 || fail "no piece was kept to test with: $(cat "$TMP/keep.err")"
}

# A resume against a changed experiment is refused, naming the key; the pieces stay.
keep_some "$TMP/changed"
before=$(ls "$TMP/.changed.pieces" | wc -l)
expect_error 2 "is of another experiment (they differ in controller.R)" \
  "$UAMPC" run "$cfg" "${args[@]}" --set controller.R=2 --out "$TMP/changed" --resume
expect_error 2 "they differ in seed" "$UAMPC" run "$cfg" "${args[@]}" --set seed=8 --out "$TMP/changed" --resume
[ "$(ls "$TMP/.changed.pieces" | wc -l)" -eq "$before" ] || fail "a refused resume changed the pieces"
[ ! -e "$TMP/changed" ] || fail "a refused resume wrote $TMP/changed"
# A damaged piece is dropped and its job runs again; the outputs are still the same.
piece=$(ls "$TMP/.changed.pieces"/job-* | head -n 1)
sed -i '3s/./X/' "$piece"
"$UAMPC" run "$cfg" "${args[@]}" --out "$TMP/changed" --resume >/dev/null 2>"$TMP/damaged.err" ||
  fail "resume with a damaged piece failed: $(cat "$TMP/damaged.err")"
grep -q "dropping the piece $piece (.*checksum does not match" "$TMP/damaged.err" ||
  fail "the damaged piece was not named: $(cat "$TMP/damaged.err")"
same_outputs "$TMP/ref_plain" "$TMP/changed" "resume with a damaged piece"

# Pieces whose per-step files are gone (a kill while publishing moves them) run again.
keep_some "$TMP/moved" "${steps[@]}"
rm -r "$TMP/.moved.pieces/steps"
"$UAMPC" run "$cfg" "${args[@]}" "${steps[@]}" --out "$TMP/moved" --resume >/dev/null 2>"$TMP/moved.err" ||
  fail "resume without the per-step files failed: $(cat "$TMP/moved.err")"
grep -q "dropping the piece .*(its per-step file steps/point000_trial00000_human.csv is missing)" "$TMP/moved.err" ||
  fail "the pieces without per-step files were not named: $(cat "$TMP/moved.err")"
grep -q "resuming: 0 of 10 jobs" "$TMP/moved.err" || fail "pieces without per-step files were kept: $(cat "$TMP/moved.err")"
same_outputs "$TMP/ref_steps" "$TMP/moved" "resume after the per-step files were lost"

# Without --resume the kept jobs are discarded, with a note; a sharded run cannot resume.
keep_some "$TMP/fresh"
"$UAMPC" run "$cfg" "${args[@]}" --out "$TMP/fresh" >/dev/null 2>"$TMP/fresh.err" || fail "plain rerun failed"
grep -q "discarding the [0-9]* finished jobs an interrupted run left" "$TMP/fresh.err" ||
  fail "a plain rerun did not say it discarded the kept jobs: $(cat "$TMP/fresh.err")"
same_outputs "$TMP/ref_plain" "$TMP/fresh" "plain rerun"
expect_error 2 "--resume continues an unsharded run" "$UAMPC" run "$cfg" "${args[@]}" --shard 1/2 --resume --out "$TMP/sh"
# Nothing to resume: a note, then the whole run.
"$UAMPC" run "$cfg" "${args[@]}" --out "$TMP/none" --resume >/dev/null 2>"$TMP/none.err" || fail "resume of nothing failed"
grep -q "no interrupted run of this output directory to continue" "$TMP/none.err" || fail "no note: $(cat "$TMP/none.err")"
same_outputs "$TMP/ref_plain" "$TMP/none" "resume with nothing kept"
finish
