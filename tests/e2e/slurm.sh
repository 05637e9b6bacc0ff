# scripts/slurm/submit.sh on a real single-node Slurm cluster (Debian's slurm-wlm and
# munge), brought up entirely under $TMP: a 3-shard Monte Carlo array and its dependent
# merge must give the table and trials.csv of an unsharded run, byte for byte, and so
# must a merge after one shard was requeued and ran again.
#
# The daemons (munged, slurmctld, slurmd) run on non-default ports and sockets, so a
# system Slurm or munge on the same machine is not touched. They are stopped by process
# id on exit, pass or fail. Missing packages fail the test: scripts/setup.sh installs them.
source "$(dirname "$0")/lib/common.bash" "$@"

WAIT_NODE=30  # seconds for the node to come up idle
WAIT_JOBS=120 # seconds for the array and the merge to finish
WAIT_STOP=15  # seconds for a daemon to exit after SIGTERM

die() {
  echo "FAIL: $*" >&2
  exit 1
}

[ "$(id -u)" -eq 0 ] || die "the Slurm test runs slurmd and slurmctld as root (SlurmUser=root); run it as root"
for tool in munged mungekey slurmctld slurmd sbatch squeue scontrol sinfo scancel python3; do
  command -v "$tool" >/dev/null ||
    die "'$tool' not found: the Slurm test needs Debian's slurm-wlm and munge (bash scripts/setup.sh)"
done

# --- cleanup: cancel our jobs, then stop exactly the daemons we started -------------------
DAEMONS=() # "name pid", stopped in reverse order
JOBS=()
stop_pid() { # stop_pid NAME PID
  local name=$1 pid=$2 i
  kill -0 "$pid" 2>/dev/null || { wait "$pid" 2>/dev/null || true; return 0; }
  kill -TERM "$pid" 2>/dev/null || true
  for ((i = 0; i < WAIT_STOP * 10; i++)); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  if kill -0 "$pid" 2>/dev/null; then
    echo "slurm test: $name (pid $pid) ignored SIGTERM for ${WAIT_STOP}s, killing it" >&2
    kill -KILL "$pid" 2>/dev/null || true
  fi
  wait "$pid" 2>/dev/null || true
}
cleanup() {
  local status=$? i name pid
  set +e
  if [ ${#JOBS[@]} -gt 0 ] && [ -n "${SLURM_CONF:-}" ]; then
    scancel "${JOBS[@]}" 2>/dev/null
    for ((i = 0; i < 100; i++)); do
      [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
      sleep 0.1
    done
  fi
  if [ "$status" -ne 0 ] && [ -d "$TMP/slurm/log" ]; then
    for f in "$TMP"/slurm/log/* "${OUT:-$TMP/out}"/logs/*; do
      [ -f "$f" ] || continue
      echo "--- $f (last lines)" >&2
      tail -n 15 "$f" >&2
    done
  fi
  for ((i = ${#DAEMONS[@]} - 1; i >= 0; i--)); do
    read -r name pid <<<"${DAEMONS[i]}"
    stop_pid "$name" "$pid"
  done
  rm -rf "$TMP"
  exit "$status"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# The results directory has a comma in its name: sbatch --export=A=x,B=y would cut it.
OUT=$TMP/out,1

# --- a cluster of one node under $TMP/slurm ----------------------------------------------
S=$TMP/slurm
mkdir -p "$S/etc" "$S/state" "$S/spool" "$S/log" "$S/run"
# munged insists that every directory above its socket be searchable by all.
chmod 755 "$TMP" "$S" "$S/run"
chmod 700 "$S/etc"
[ ${#S} -le 80 ] || die "temporary directory $S too long for a socket path (set TMPDIR shorter)"

mungekey --create --keyfile="$S/etc/munge.key" || die "mungekey could not create a key"
munged --foreground --force --socket="$S/run/munge.sock" --key-file="$S/etc/munge.key" \
  --pid-file="$S/run/munged.pid" --log-file="$S/log/munged.log" --seed-file="$S/etc/munge.seed" \
  >>"$S/log/munged.log" 2>&1 &
DAEMONS+=("munged $!")
for ((i = 0; i < 50; i++)); do
  [ -S "$S/run/munge.sock" ] && break
  kill -0 "$!" 2>/dev/null || break
  sleep 0.1
done
[ -S "$S/run/munge.sock" ] || die "munged did not start: $(tail -n 5 "$S/log/munged.log")"

# Two free TCP ports on localhost (the kernel's choice; released just before use).
read -r ctld_port d_port < <(python3 -c '
import socket
ss = [socket.socket() for _ in range(2)]
for s in ss: s.bind(("127.0.0.1", 0))
print(*[s.getsockname()[1] for s in ss])')

# The node as slurmd sees it: its name, CPUs and layout, memory (a little less, so that a
# small drift in free memory cannot make the node invalid).
node_line=$(slurmd -C | head -n 1)
[[ "$node_line" == NodeName=* ]] || die "slurmd -C printed no node line: $node_line"
node=${node_line%% *}
node=${node#NodeName=}
mem=$(sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' <<<"$node_line")
[ "${mem:-0}" -gt 256 ] && node_line=${node_line/RealMemory=$mem/RealMemory=$((mem - 64))}

export SLURM_CONF=$S/etc/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=uampc-e2e
SlurmctldHost=localhost
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$S/run/munge.sock
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
StateSaveLocation=$S/state
SlurmdSpoolDir=$S/spool
SlurmctldPidFile=$S/run/slurmctld.pid
SlurmdPidFile=$S/run/slurmd.pid
SlurmctldLogFile=$S/log/slurmctld.log
SlurmdLogFile=$S/log/slurmd.log
$node_line NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=e2e Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF

# Foreground (-D) so that $! is the daemon itself.
slurmctld -D -f "$SLURM_CONF" >>"$S/log/slurmctld.out" 2>&1 &
DAEMONS+=("slurmctld $!")
slurmd -D -f "$SLURM_CONF" >>"$S/log/slurmd.out" 2>&1 &
DAEMONS+=("slurmd $!")

state=
for ((i = 0; i < WAIT_NODE * 5; i++)); do
  state=$(sinfo -h -n "$node" -o %T 2>/dev/null || true)
  [ "$state" = idle ] && break
  for d in "${DAEMONS[@]}"; do
    kill -0 "${d#* }" 2>/dev/null || die "${d% *} exited while the cluster was starting"
  done
  sleep 0.2
done
[ "$state" = idle ] || die "node $node not idle after ${WAIT_NODE}s (state: '${state:-no answer}')"

# --- the experiment: 2 trajectories cut to 40 steps, 130 trials, per-trial output ---------
head -n 42 "$SRC/data/trajectories/A.csv" >"$TMP/A40.csv"
head -n 42 "$SRC/data/trajectories/C.csv" >"$TMP/C40.csv"
cat >"$TMP/mc.yaml" <<YAML
robot:
  urdf: $SRC/data/fetch.urdf
simulation: {steps: 40, tau: 0.1}
controller: {horizon: 5, Q: 10000, R: 1}
human:
  mu: [0.0052, 0.0047, 0.0021]
  stddev: [0.014, 0.025, 0.010]
trajectories:
  A: $TMP/A40.csv
  C: $TMP/C40.csv
trajectory: A
seed: 7
trials: 130
sweep:
  trajectory: [A, C]
output:
  trials: true
YAML
"$UAMPC" run "$TMP/mc.yaml" --out "$TMP/single" --quiet >/dev/null || die "unsharded run failed"

# wait_jobs SECONDS JOBID...: until none of them is pending or running.
wait_jobs() {
  local limit=$1 i left
  shift
  for ((i = 0; i < limit * 2; i++)); do
    # Done when squeue answers and lists none of them (a failed squeue is no answer).
    left=$(squeue -h -o %i -j "$(IFS=,; echo "$*")" 2>/dev/null) && [ -z "$left" ] && return 0
    sleep 0.5
  done
  die "jobs $* not finished after ${limit}s: $(squeue -o '%i %T %r' 2>&1)"
}
# job_field FIELD JOBID: that field of the job, or of every element of an array, one a line.
job_field() {
  scontrol -o show job "$2" | sed -n "s/.* $1=\([^ ]*\) .*/\1/p"
}
job_states() { job_field JobState "$1"; }

# One CPU per shard, so that the test runs on a node of any size (and the option reaches
# both sbatch calls).
submitted=$(UAMPC=$UAMPC bash "$SRC/scripts/slurm/submit.sh" "$TMP/mc.yaml" 3 "$OUT" \
  --cpus-per-task=1 2>"$TMP/submit.err") || die "submit.sh failed: $submitted $(cat "$TMP/submit.err")"
array=$(sed -n 's/^array=\([0-9]*\).*/\1/p' <<<"$submitted")
merge=$(sed -n 's/^merge=\([0-9]*\).*/\1/p' <<<"$submitted")
[ -n "$array" ] && [ -n "$merge" ] || die "no job ids in submit.sh's output: $submitted"
JOBS+=("$array" "$merge")
wait_jobs "$WAIT_JOBS" "$array" "$merge"

[ "$(job_states "$array" | sort | uniq -c | xargs)" = "3 COMPLETED" ] ||
  fail "array $array: $(job_states "$array" | xargs) (wanted 3 x COMPLETED)"
[ "$(job_states "$merge")" = COMPLETED ] || fail "merge $merge: $(job_states "$merge")"
# afterok: the merge started only once every shard had ended (ISO times sort as text).
last_end=$(job_field EndTime "$array" | sort | tail -n 1)
merge_start=$(job_field StartTime "$merge")
[ -n "$last_end" ] && [[ ! "$merge_start" < "$last_end" ]] || fail "merge started at $merge_start, before a shard ended ($last_end)"
[ "$(ls "$OUT/shards" 2>/dev/null | wc -l)" -eq 3 ] || fail "expected 3 shard results"
cmp "$TMP/single/table.csv" "$OUT/table.csv" || fail "Slurm table.csv differs from the unsharded run"
cmp "$TMP/single/trials.csv" "$OUT/trials.csv" || fail "Slurm trials.csv differs from the unsharded run"

# --- requeue shard 2 (completed) and merge again ------------------------------------------
# Slurm 22.05 requeues a completed batch job, but holds it until its credential has
# expired (BeginTime = now + 121 s by default); releasing it now is what an impatient
# user does too.
shard2=$OUT/shards/shard-0002-of-0003.txt
inode=$(stat -c %i "$shard2")
scontrol requeue "${array}_2" || die "scontrol requeue ${array}_2 refused"
scontrol update JobId="${array}_2" StartTime=now || die "could not release the requeued shard"
wait_jobs "$WAIT_JOBS" "${array}_2"
[ "$(job_states "${array}_2")" = COMPLETED ] || fail "requeued shard: $(job_states "${array}_2")"
scontrol -o show job "${array}_2" | grep -q ' Restarts=1 ' || fail "shard 2 did not run again"
[ "$(stat -c %i "$shard2")" != "$inode" ] || fail "the rerun of shard 2 did not replace its result"
merge2=$(UAMPC=$UAMPC UAMPC_OUT=$OUT sbatch --parsable --output="$OUT/logs/merge-2.log" \
  --export=ALL "$SRC/scripts/slurm/merge.sbatch") ||
  die "sbatch of the second merge failed"
JOBS+=("$merge2")
wait_jobs "$WAIT_JOBS" "$merge2"
[ "$(job_states "$merge2")" = COMPLETED ] || fail "second merge: $(job_states "$merge2")"
cmp "$TMP/single/table.csv" "$OUT/table.csv" || fail "table.csv after the requeue differs"
cmp "$TMP/single/trials.csv" "$OUT/trials.csv" || fail "trials.csv after the requeue differs"
finish
