#!/usr/bin/env bash
#SBATCH --job-name=uampc-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:10:00
# Folds every shard result of the array into OUT/table.csv (and its companions).
set -euo pipefail
exec "$UAMPC" merge "$UAMPC_OUT"
