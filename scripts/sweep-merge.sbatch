#!/usr/bin/env bash
# Merges the shards of a hydrohil sweep (docs/scaling.md); submit it with
# --dependency=afterok:ARRAY_JOB_ID so it runs once every array task succeeded.
#SBATCH --job-name=hydrohil-sweep-merge
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --time=00:20:00
#SBATCH --output=slurm-%j-merge.out
set -euo pipefail
OUT=${1:?usage: sweep-merge.sbatch OUTDIR N}
N=${2:?usage: sweep-merge.sbatch OUTDIR N}
HYDROHIL=${HYDROHIL:-hydrohil}
dirs=()
for ((i = 0; i < N; i++)); do dirs+=("$OUT/shard-$i"); done
exec "$HYDROHIL" sweep merge "${dirs[@]}" --out "$OUT/merged"
