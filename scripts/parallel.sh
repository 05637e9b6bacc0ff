#!/usr/bin/env bash
# Runs an experiment as N shards with GNU parallel and merges them: on the local cores,
# or on other hosts with parallel's own options (e.g. --sshlogin host1,host2 with a shared
# output directory).
#
#   scripts/parallel.sh CONFIG N OUT [parallel options...]
# e.g.  scripts/parallel.sh configs/table1_mc.yaml 4 out/mc --jobs 2
#       scripts/parallel.sh configs/table1_mc.yaml 8 /shared/mc --sshlogin 4/node1,4/node2
set -euo pipefail
[ $# -ge 3 ] || { echo "usage: scripts/parallel.sh CONFIG N OUT [parallel options...]" >&2; exit 2; }
root=$(cd "$(dirname "$0")/.." && pwd)
uampc=${UAMPC:-$root/build/uampc}
config=$1 n=$2 out=$3
shift 3
command -v parallel >/dev/null || { echo "parallel.sh: GNU parallel is missing (apt-get install parallel)" >&2; exit 2; }
# Each shard uses one thread; parallel decides how many shards run at once.
parallel --halt now,fail=1 "$@" "$uampc" run "$config" --shard {}/"$n" --threads 1 --out "$out" --quiet \
  ::: $(seq 1 "$n")
"$uampc" merge "$out"
