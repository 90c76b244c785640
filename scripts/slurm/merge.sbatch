#!/bin/bash
# Joins the N shards an array job (campaign.sbatch or batch.sbatch) wrote under OUT into OUT/merged: the
# files one unsharded run writes. Submit it to start when every array task has succeeded:
#
#   sbatch --dependency=afterok:"$jid" scripts/slurm/merge.sbatch OUT N
#
# `graspflow merge` names missing or doubled trials and shards run with other graphs or params, and then
# writes nothing (exit 1). The program is $GRASPFLOW, else `graspflow` on the PATH.
#SBATCH --job-name=gf-merge
#SBATCH --cpus-per-task=1
set -euo pipefail
: "${GRASPFLOW:=graspflow}"
out=${1:?usage: sbatch --dependency=afterok:JOBID merge.sbatch OUT N}
n=${2:?usage: sbatch --dependency=afterok:JOBID merge.sbatch OUT N (N: the array task count)}
dirs=()
for ((i = 0; i < n; ++i)); do dirs+=("$out/shard_$i"); done
exec "$GRASPFLOW" merge "${dirs[@]}" --out "$out/merged"
