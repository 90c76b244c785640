#!/bin/bash
# A batch run (one graph over many recordings, with sweeps) as a Slurm array job: array task i of N runs
# shard i/N (the items k with k mod N = i) and writes it to OUT/shard_i (its items' folders, eval.json,
# summary.csv, table.txt, timing.json, shard.json).
#
#   jid=$(sbatch --parsable --array=0-3 scripts/slurm/batch.sbatch out/b graphs/find_cylinders.json \
#         --recordings tests/data --sweep blobs.min_area_px=[150,3000])
#   squeue -j "$jid"                                          # watch
#   sbatch --dependency=afterok:"$jid" scripts/slurm/merge.sbatch out/b 4
#
# Arguments after OUT go to `graspflow batch` (the graph first). --cpus-per-task sets --threads (default 1).
# The array must be 0-(N-1), step 1. The program is $GRASPFLOW, else `graspflow` on the PATH.
#SBATCH --job-name=gf-batch
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${GRASPFLOW:=graspflow}"
out=${1:?usage: sbatch --array=0-(N-1) batch.sbatch OUT GRAPH --recordings LIST|DIR [graspflow batch args...]}
shift
i=${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=0-(N-1)}
min=${SLURM_ARRAY_TASK_MIN:-0} step=${SLURM_ARRAY_TASK_STEP:-1}
if [ "$min" != 0 ] || [ "$step" != 1 ]; then
  echo "batch.sbatch: the array must be 0-(N-1) with step 1 (got min $min, step $step)" >&2
  exit 2
fi
n=$((SLURM_ARRAY_TASK_MAX + 1))
exec "$GRASPFLOW" batch "$@" --threads "${SLURM_CPUS_PER_TASK:-1}" --shard "$i/$n" --out "$out/shard_$i"
