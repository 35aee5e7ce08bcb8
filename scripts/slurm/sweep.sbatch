#!/usr/bin/env bash
# A Slurm job array running one flowguide sweep in N shards, one shard per array task.
#   sbatch --array=0-15 scripts/slurm/sweep.sbatch config/sweeps/seed.toml out/seed
# Each task writes out/seed/shard-I-of-N.jsonl (resumable: resubmitting a failed task re-runs
# only its missing points). Then, once every task has finished:
#   flowguide sweep merge out/seed/shard-*-of-16.jsonl --spec config/sweeps/seed.toml --out out/seed.jsonl
#SBATCH --job-name=flowguide-sweep
#SBATCH --cpus-per-task=8
#SBATCH --time=01:00:00
#SBATCH --output=%x-%A_%a.log
set -euo pipefail
spec=${1:?usage: sbatch --array=0-(N-1) sweep.sbatch SPEC.toml OUTDIR}
outdir=${2:?usage: sbatch --array=0-(N-1) sweep.sbatch SPEC.toml OUTDIR}
n=${SLURM_ARRAY_TASK_COUNT:?run as a job array}
i=${SLURM_ARRAY_TASK_ID:?run as a job array}
mkdir -p "$outdir"
exec flowguide sweep "$spec" --shard "$i/$n" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$outdir/shard-$i-of-$n.jsonl"
