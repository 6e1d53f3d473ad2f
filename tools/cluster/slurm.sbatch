#!/usr/bin/env bash
# A twin sweep as a Slurm job array: one array task per shard, then one merge job.
#
#   N=8 SPEC=scenarios/sweeps/encoder_noise.ron
#   mkdir -p out/sweep   # Slurm opens the --output log before the script runs
#   jid=$(sbatch --parsable --array=0-$((N-1)) tools/cluster/slurm.sbatch "$SPEC")
#   sbatch --dependency=afterok:$jid --wrap \
#       "target/release/twin sweep merge --spec $SPEC out/sweep/shard-* --out out/sweep/merged"
#
# `twin sweep --shard auto` reads SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT and
# SLURM_ARRAY_TASK_MIN / _STEP (so --array=1-8 or --array=0-70:10 work as well as 0-7). A shard
# is resumable: rerunning it finishes the runs its runs.csv lacks. Rerun a failed task with
# `scontrol requeue JOBID_5`, which keeps the array's variables; a new `sbatch --array=5` would be
# an array of one task, i.e. shard 0 of 1 (the whole sweep). Run from the repository root, with
# target/release/twin built (cargo build --release), on a filesystem the nodes share.
#SBATCH --job-name=twin-sweep
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=02:00:00
#SBATCH --output=out/sweep/slurm-%A_%a.log
set -euo pipefail
SPEC=${1:?usage: sbatch --array=0-N-1 tools/cluster/slurm.sbatch SPEC.ron}
OUT=${TWIN_SWEEP_OUT:-out/sweep}
mkdir -p "$OUT"
exec "${TWIN:-target/release/twin}" sweep "$SPEC" --shard auto \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$OUT/shard-$SLURM_ARRAY_TASK_ID"
