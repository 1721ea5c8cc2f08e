#!/usr/bin/env bash
# One shard of a helmsman campaign per task of a Slurm job array. The shard is
# the task's index out of the array's task count, and the campaign sails on the
# CPUs Slurm gave the task, never on the whole node:
#
#   sbatch --array=0-15 --cpus-per-task=4 contrib/slurm/campaign.sbatch OUT [campaign options]
#
# writes OUT/shards/<index>/. `contrib/slurm/submit` submits it with its merge.
# SUPERVISOR names the program (default: supervisor on the PATH).
#SBATCH --job-name=helmsman-campaign
set -euo pipefail
out=${1:?usage: campaign.sbatch OUT [supervisor campaign options]}
shift
: "${SLURM_ARRAY_TASK_ID:?campaign.sbatch: not a task of a job array (sbatch --array=0-N)}"
count=${SLURM_ARRAY_TASK_COUNT:?campaign.sbatch: Slurm did not say the array task count}
# Shard I of N is the draws congruent to I modulo N: the indices must be 0..N-1.
if [ "${SLURM_ARRAY_TASK_MIN:-0}" != 0 ] || [ "${SLURM_ARRAY_TASK_MAX:-}" != $((count - 1)) ]; then
    echo "campaign.sbatch: the array must be 0-$((count - 1)) without steps (got ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?} of $count tasks)" >&2
    exit 2
fi
# Without --cpus-per-task Slurm gives a task one CPU.
threads=${SLURM_CPUS_PER_TASK:-1}
exec "${SUPERVISOR:-supervisor}" campaign --shard "$SLURM_ARRAY_TASK_ID/$count" \
    --threads "$threads" --no-figures --out "$out/shards/$SLURM_ARRAY_TASK_ID" "$@"
