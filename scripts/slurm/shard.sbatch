#!/usr/bin/env bash
#SBATCH --job-name=uampc-shard
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
# One shard of a uampc experiment; SLURM_ARRAY_TASK_ID (1..N) selects it.
set -euo pipefail
exec "$UAMPC" run "$UAMPC_CONFIG" --shard "$SLURM_ARRAY_TASK_ID/$UAMPC_SHARDS" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --out "$UAMPC_OUT" --quiet
