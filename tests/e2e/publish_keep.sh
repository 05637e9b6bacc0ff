# What publishing carries or keeps is never lost. A carried directory (shards/, logs/,
# steps/ for merge) that cannot be moved leaves every one of them where it was; a run
# refused at publishing keeps its finished jobs with their per-step files, says how to
# continue, and --resume publishes them without running them again; a staging directory
# left by an earlier process with the run's PID is never taken over; a temporary whose PID
# is no process ID is a foreign entry, never an error.
source "$(dirname "$0")/lib/common.bash" "$@"
cfg=$(small_config)
head -n 62 "$SRC/data/trajectories/A.csv" >"$TMP/A60.csv"
short=(--set simulation.steps=60 --set "trajectories={A: $TMP/A60.csv}" --quiet)
# 2 points x 2 jobs of 64 trials, with trials.csv and the per-step files of every trial.
jobs=(--set 'sweep={controller.Q: [10000, 5000]}' --trials 128 --set output.trials=true --set output.per_step=true)
state() { (cd "$1" && find . -printf '%y %p\n' | sort && find . -type f -exec cksum {} + | sort); }
inodes() { (cd "$1" 2>/dev/null && stat -c '%i %n' -- * | sort) || true; }  # of the files in DIR
staging() { find "$TMP" -maxdepth 1 -name '.*.staging.*'; }

# unmovable DIR: DIR cannot be moved to another directory, for root too (an immutable
# directory; for an ordinary user one without write permission, whose '..' cannot change).
frozen=()
unmovable() {
  if [ "$(id -u)" -ne 0 ]; then
    chmod a-w "$1"
  elif chattr +i "$1" 2>/dev/null; then
    frozen+=("$1")
  else
    return 1
  fi
}
movable() {
  if [ "$(id -u)" -ne 0 ]; then chmod u+w "$1"; else chattr -i "$1"; fi
}
trap 'for d in "${frozen[@]}"; do chattr -i "$d" 2>/dev/null; done; chmod -R u+w "$TMP" 2>/dev/null; rm -rf "$TMP"' EXIT

# --- A carried directory that cannot be moved: nothing moved is lost --------------------
"$UAMPC" run "$cfg" "${short[@]}" --trials 4 --shard 1/2 --out "$TMP/run" >/dev/null
"$UAMPC" run "$cfg" "${short[@]}" --trials 4 --shard 2/2 --out "$TMP/run" >/dev/null
mkdir -p "$TMP/run/logs" && echo log >"$TMP/run/logs/job-1.err"
if unmovable "$TMP/run/logs"; then
  before=$(state "$TMP/run")
  # shards/ is moved first, then logs/ fails.
  expect_error 1 "cannot move $TMP/run/logs into the new output" "$UAMPC" run "$cfg" "${short[@]}" --trials 4 --out "$TMP/run"
  [ "$(state "$TMP/run")" = "$before" ] || fail "a run whose logs/ could not be moved changed $TMP/run: $(state "$TMP/run")"
  [ -z "$(staging)" ] || fail "a failed publishing left $(staging)"
  movable "$TMP/run/logs"
  "$UAMPC" run "$cfg" "${short[@]}" --trials 4 --out "$TMP/run" --resume >/dev/null 2>"$TMP/run.err" ||
    fail "the run did not publish once logs/ could be moved: $(cat "$TMP/run.err")"
  [ -f "$TMP/run/shards/shard-0001-of-0002.txt" ] && [ -f "$TMP/run/shards/shard-0002-of-0002.txt" ] &&
    [ "$(cat "$TMP/run/logs/job-1.err")" = log ] && [ -f "$TMP/run/table.csv" ] ||
    fail "the published run lacks its shards/ or logs/: $(state "$TMP/run")"

  # merge moves shards/, logs/, then steps/: with steps/ fixed in place, all three stay.
  "$UAMPC" run "$cfg" "${short[@]}" --trials 4 --set output.per_step=true --shard 1/2 --out "$TMP/merge" >/dev/null
  "$UAMPC" run "$cfg" "${short[@]}" --trials 4 --set output.per_step=true --shard 2/2 --out "$TMP/merge" >/dev/null
  mkdir -p "$TMP/merge/logs" && echo log >"$TMP/merge/logs/job-1.err"
  unmovable "$TMP/merge/steps"
  before=$(state "$TMP/merge")
  expect_error 1 "cannot move $TMP/merge/steps into the new output" "$UAMPC" merge "$TMP/merge"
  [ "$(state "$TMP/merge")" = "$before" ] || fail "a merge whose steps/ could not be moved changed $TMP/merge"
  [ -z "$(staging)" ] || fail "a failed merge left $(staging)"
  movable "$TMP/merge/steps"
  "$UAMPC" merge "$TMP/merge" >/dev/null || fail "the merge failed once steps/ could be moved"
  [ "$(ls "$TMP/merge/shards" | wc -l)" -eq 2 ] && [ "$(ls "$TMP/merge/steps" | wc -l)" -eq 12 ] &&
    [ "$(cat "$TMP/merge/logs/job-1.err")" = log ] || fail "the merged output lacks what it carried: $(state "$TMP/merge")"
else
  echo "skipped the unmovable carried directories: chattr +i is not permitted here"
fi

# Waits (10 s at most) until the run writing the pieces directory $1 has finished a job.
first_piece() {
  for _ in $(seq 1000); do
    [ -n "$(ls "$1"/job-* 2>/dev/null | head -n 1)" ] && return 0
    sleep 0.01
  done
}

# --- A run refused at publishing keeps its jobs and their per-step files ----------------
"$UAMPC" run "$cfg" "${short[@]}" "${jobs[@]}" --threads 2 --out "$TMP/ref" >/dev/null
"$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/late" >/dev/null  # an output to replace
"$UAMPC" run "$cfg" "${short[@]}" "${jobs[@]}" --threads 1 --out "$TMP/late" >/dev/null 2>"$TMP/late.err" &
pid=$!
first_piece "$TMP/.late.pieces"
kill -STOP $pid 2>/dev/null || true
echo mine >"$TMP/late/notes.txt"  # added while it computes
kill -CONT $pid 2>/dev/null || true
status=0
wait $pid || status=$?
[ $status -eq 1 ] || fail "a run refused at publishing exited $status, wanted 1: $(cat "$TMP/late.err")"
grep -q "holds what uampc did not write (notes.txt).*the 4 finished jobs are kept: .*run the same command with --resume" \
  "$TMP/late.err" || fail "the refusal does not say how to continue: $(cat "$TMP/late.err")"
[ "$(ls "$TMP/.late.pieces/steps" 2>/dev/null | wc -l)" -eq $((256 * 3)) ] ||
  fail "the refused run kept $(ls "$TMP/.late.pieces/steps" 2>/dev/null | wc -l) of the 768 per-step files of its jobs"
[ -z "$(staging)" ] || fail "a refused run left $(staging)"
# --resume keeps every job and runs none of them again: the kept per-step files are
# published as they are (the same inodes: a job run again would write them anew).
inodes "$TMP/.late.pieces/steps" >"$TMP/kept.inodes"
rm "$TMP/late/notes.txt"
"$UAMPC" run "$cfg" "${short[@]}" "${jobs[@]}" --threads 2 --out "$TMP/late" --resume >/dev/null 2>"$TMP/resume.err" ||
  fail "--resume after the refusal failed: $(cat "$TMP/resume.err")"
grep -q "resuming: 4 of 4 jobs were finished before and are kept" "$TMP/resume.err" ||
  fail "--resume did not keep every job: $(cat "$TMP/resume.err")"
grep -q "^resumed: 4 of 4 jobs from an interrupted run" "$TMP/late/manifest.yaml" || fail "the manifest lacks resumed"
for f in table.csv trials.csv; do cmp -s "$TMP/ref/$f" "$TMP/late/$f" || fail "resumed after the refusal: $f differs"; done
diff -rq "$TMP/ref/steps" "$TMP/late/steps" >/dev/null || fail "resumed after the refusal: the per-step files differ"
[ -s "$TMP/kept.inodes" ] && inodes "$TMP/late/steps" | cmp -s - "$TMP/kept.inodes" ||
  fail "--resume wrote the per-step files of finished jobs anew: they were run again"

# --- A finished job is not run again by --resume ----------------------------------------
"$UAMPC" run "$cfg" "${short[@]}" "${jobs[@]}" --threads 1 --out "$TMP/stopped" >/dev/null 2>"$TMP/stopped.err" &
pid=$!
first_piece "$TMP/.stopped.pieces"
# Stopped at once, then told to end: it ends after the job it is in.
kill -STOP $pid 2>/dev/null || true
kill -TERM $pid 2>/dev/null || true
kill -CONT $pid 2>/dev/null || true
wait $pid 2>/dev/null || true
kept=$(ls "$TMP/.stopped.pieces" 2>/dev/null | grep -c '^job-' || true)
if [ "$kept" -ge 1 ] && [ "$kept" -lt 4 ]; then
  # The per-step files so far: those of the kept jobs (64 trials each, 3 files a trial)
  # must be published as they are; those of a job stopped midway are written anew.
  inodes "$TMP/.stopped.pieces/steps" >"$TMP/stopped.inodes"
  "$UAMPC" run "$cfg" "${short[@]}" "${jobs[@]}" --threads 2 --out "$TMP/stopped" --resume >/dev/null 2>"$TMP/stopped.err" ||
    fail "--resume of the stopped run failed: $(cat "$TMP/stopped.err")"
  grep -q "resuming: $kept of 4 jobs" "$TMP/stopped.err" || fail "--resume did not keep $kept jobs: $(cat "$TMP/stopped.err")"
  same=$(inodes "$TMP/stopped/steps" | grep -cFxf "$TMP/stopped.inodes" || true)
  [ "$same" -ge $((kept * 64 * 3)) ] ||
    fail "--resume ran finished jobs again: $same of the $((kept * 64 * 3)) per-step files of the $kept kept jobs are as they were"
  for f in table.csv trials.csv; do cmp -s "$TMP/ref/$f" "$TMP/stopped/$f" || fail "resumed run: $f differs"; done
else
  fail "the stopped run kept $kept of 4 jobs, wanted some but not all: $(cat "$TMP/stopped.err")"
fi

# --- A stale staging directory with the run's PID is never taken over -------------------
# exec keeps the shell's PID: the run gets the PID whose staging directory was left.
bash -c 'mkdir -p "$1/.reused.staging.$$.0/steps" "$1/.reused.staging.$$.1"
         echo stale >"$1/.reused.staging.$$.0/comparison.md"
         echo stale >"$1/.reused.staging.$$.0/steps/point000_trial00000_bhu.csv"
         echo stale >"$1/.reused.staging.$$.1/comparison.md"
         shift; exec "$@"' _ "$TMP" "$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/reused" >/dev/null ||
  fail "the run beside a stale staging directory with its PID failed"
[ "$(cd "$TMP/reused" && ls -A | tr '\n' ' ')" = "manifest.yaml table.csv " ] ||
  fail "a stale staging directory was published: $(cd "$TMP/reused" && find .)"

# --- A temporary whose PID is no process ID: foreign in the directory, ignored beside it ---
"$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/odd" >/dev/null
mkdir "$TMP/.odd.staging.99999999999999999999.0"
"$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/odd" >/dev/null 2>"$TMP/odd.err" ||
  fail "an odd staging name beside the directory stopped the run: $(cat "$TMP/odd.err")"
[ -d "$TMP/.odd.staging.99999999999999999999.0" ] || fail "an entry that is not uampc's was removed"
echo x >"$TMP/odd/.table.csv.tmp.99999999999999999999.0"
expect_error 2 "holds what uampc did not write (.table.csv.tmp.99999999999999999999.0)" \
  "$UAMPC" run "$cfg" "${short[@]}" --out "$TMP/odd"
expect_error 2 "holds what uampc did not write (.table.csv.tmp.99999999999999999999.0)" "$UAMPC" merge "$TMP/run" --out "$TMP/odd"
finish
