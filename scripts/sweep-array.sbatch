#!/usr/bin/env bash
# One shard of a hydrohil sweep per Slurm array task (docs/scaling.md).
#   sbatch --array=0-63 scripts/sweep-array.sbatch sweeps/fig9-mc.toml out/fig9-mc
#   sbatch --dependency=afterok:JOBID scripts/sweep-merge.sbatch out/fig9-mc 64
# Each task runs the cases with index % N == I on the node's cores; the merge job joins
# the shards into DIR/results.csv, results.parquet and plots, exactly as one machine would.
#SBATCH --job-name=hydrohil-sweep
#SBATCH --array=0-63
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
SWEEP=${1:?usage: sweep-array.sbatch SWEEP.toml OUTDIR}
OUT=${2:?usage: sweep-array.sbatch SWEEP.toml OUTDIR}
HYDROHIL=${HYDROHIL:-hydrohil}
# The array's size is the shard count: --array=0-63 gives 64 shards.
N=${SLURM_ARRAY_TASK_COUNT:-64}
I=${SLURM_ARRAY_TASK_ID:?not a Slurm array task (set SLURM_ARRAY_TASK_ID)}
exec "$HYDROHIL" sweep "$SWEEP" --out "$OUT/shard-$I" --shard "$I/$N" \
    --jobs "${SLURM_CPUS_PER_TASK:-0}" --no-plot
