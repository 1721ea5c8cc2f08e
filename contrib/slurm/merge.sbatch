#!/usr/bin/env bash
# Joins a campaign's shards once every task of its array has succeeded
# (`sbatch --dependency=afterok:ARRAY`, as `contrib/slurm/submit` does):
#
#   sbatch --dependency=afterok:1234 contrib/slurm/merge.sbatch OUT [merge options]
#
# writes OUT/campaign/. A missing shard fails the merge (see --partial).
#SBATCH --job-name=helmsman-merge
set -euo pipefail
out=${1:?usage: merge.sbatch OUT [supervisor campaign merge options]}
shift
exec "${SUPERVISOR:-supervisor}" campaign merge "$out"/shards/* --out "$out/campaign" "$@"
