#!/usr/bin/env bash
# Submits an experiment to Slurm as a job array of N shards and a merge that runs when
# every shard has succeeded.
#
#   scripts/slurm/submit.sh CONFIG N OUT [sbatch options...]
# OUT must be on a file system every node sees. Requeued or rerun shards replace their
# result atomically; `uampc merge OUT` can be rerun by hand at any time.
# Prints `array=ID` and `merge=ID` (the job ids, for squeue, scontrol or scancel).
set -euo pipefail
[ $# -ge 3 ] || { echo "usage: scripts/slurm/submit.sh CONFIG N OUT [sbatch options...]" >&2; exit 2; }
here=$(cd "$(dirname "$0")" && pwd)
config=$(realpath "$1") n=$2 out=$(realpath -m "$3")
shift 3
export UAMPC=${UAMPC:-$(realpath "$here/../../build/uampc")}
mkdir -p "$out/logs"
# The jobs get their settings from this environment (--export=ALL), not from
# --export=ALL,VAR=value, which would cut a path at its first comma.
export UAMPC_CONFIG=$config UAMPC_OUT=$out UAMPC_SHARDS=$n
array=$(sbatch --parsable --array=1-"$n" --output="$out/logs/shard-%a.log" "$@" \
  --export=ALL "$here/shard.sbatch")
array=${array%%;*} # --parsable prints ID or ID;CLUSTER
merge=$(sbatch --parsable --dependency=afterok:"$array" --output="$out/logs/merge.log" "$@" \
  --export=ALL "$here/merge.sbatch")
echo "array=$array"
echo "merge=${merge%%;*}"
echo "submitted $n shards and their merge; results in $out, logs in $out/logs" >&2
