#!/usr/bin/env bash
# A sweep of guidance-sim runs as a Slurm job array: task i runs shard i/N and writes
# results/shard-i.jsonl. Submit from the repository root after deploy/build:
#   sbatch --array=0-7 deploy/slurm/guidance-sim-batch.sbatch
# then merge with deploy/merge-results results/shard-*.jsonl > results/all.jsonl (docs/batch.md).
#SBATCH --job-name=walkguide-sweep
#SBATCH --cpus-per-task=2
#SBATCH --mem=2G
#SBATCH --time=02:00:00
#SBATCH --output=results/slurm-%A_%a.log
set -euo pipefail
shards="${SLURM_ARRAY_TASK_COUNT:?submit as an array job}"
index="${SLURM_ARRAY_TASK_ID:?submit as an array job}"
mkdir -p results
exec build/sim/guidance-sim batch sim/scenarios/*.json \
  --seeds "${SEEDS:-1..300}" --jobs "${SLURM_CPUS_PER_TASK:-2}" \
  --shard "${index}/${shards}" --out "results/shard-${index}.jsonl"
