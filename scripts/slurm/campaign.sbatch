#!/bin/bash
# A mission campaign as a Slurm array job: array task i of N flies shard i/N (the worlds k with k mod N = i)
# and writes it to OUT/shard_i (trials.csv, eval.json, table.txt, plots, timing.json, shard.json).
#
#   jid=$(sbatch --parsable --array=0-3 scripts/slurm/campaign.sbatch out/c200 --trials 200 --seed 1)
#   squeue -j "$jid"                                         # watch
#   sbatch --dependency=afterok:"$jid" scripts/slurm/merge.sbatch out/c200 4   # or: graspflow merge ...
#
# Arguments after OUT go to `graspflow eval --protocol mission` (--trials, --seed, --worlds, --odometry,
# --no-map, --graphs ...). --cpus-per-task sets --jobs (default 1). The array must be 0-(N-1), step 1.
# The program is $GRASPFLOW, else `graspflow` on the PATH; sbatch passes the submitting shell's
# environment and working folder on, so relative paths are the submitter's.
#SBATCH --job-name=gf-campaign
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${GRASPFLOW:=graspflow}"
out=${1:?usage: sbatch --array=0-(N-1) campaign.sbatch OUT [graspflow eval args...]}
shift
i=${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=0-(N-1)}
min=${SLURM_ARRAY_TASK_MIN:-0} step=${SLURM_ARRAY_TASK_STEP:-1}
if [ "$min" != 0 ] || [ "$step" != 1 ]; then
  echo "campaign.sbatch: the array must be 0-(N-1) with step 1 (got min $min, step $step)" >&2
  exit 2
fi
n=$((SLURM_ARRAY_TASK_MAX + 1))
exec "$GRASPFLOW" eval --protocol mission --jobs "${SLURM_CPUS_PER_TASK:-1}" --shard "$i/$n" \
  --out "$out/shard_$i" "$@"
