#!/usr/bin/env bash
# A sweep as a Slurm job array: each array task runs one shard of the cases
# into the same folder (optcon reads SLURM_ARRAY_TASK_ID, _COUNT and _MIN),
# and `optcon sweep merge` joins them afterwards.
#
#   sbatch scripts/sweep-slurm.sh                 # 8 tasks, 4 cores each
#   sbatch --dependency=afterany:JOBID --wrap "optcon sweep merge out/duration"
#
# A task that is killed (time limit, pre-emption) can be resubmitted as it
# is: cases with a solution.json are skipped and never rewritten.
#SBATCH --job-name=optcon-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=optcon-sweep-%A_%a.log
set -euo pipefail
optcon sweep models/arm_sagittal.toml --set T=0.3:1.0:0.05 --criterion cc \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" --out out/duration
