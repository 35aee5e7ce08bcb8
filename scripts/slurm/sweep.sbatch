#!/usr/bin/env bash
# A Slurm job array running one flowguide sweep in N shards, one shard per array task.
#   sbatch --array=0-15 scripts/slurm/sweep.sbatch config/sweeps/seed.toml out/seed 16 [FLAGS...]
# Task I runs `flowguide sweep SPEC --shard I/N FLAGS...` (FLAGS: more flags of flowguide sweep,
# such as --no-timing) and writes out/seed/shard-I-of-N.jsonl. N is an argument, not the size of
# the array, so that a failed task resubmitted alone (sbatch --array=7 ... out/seed 16) is still
# shard 7 of 16 and re-runs only its missing points. Then, once every task has finished:
#   flowguide sweep merge out/seed/shard-*-of-16.jsonl --spec config/sweeps/seed.toml --out out/seed.jsonl
# Each task asks for 8 CPUs (flowguide's --threads follows); on nodes with fewer, give
# sbatch --cpus-per-task=K, else the tasks stay pending (reason PartitionConfig).
# Tested on a real single-node Slurm by scripts/slurm/test-slurm (run by scripts/test).
#SBATCH --job-name=flowguide-sweep
#SBATCH --cpus-per-task=8
#SBATCH --time=01:00:00
#SBATCH --output=%x-%A_%a.log
set -euo pipefail
usage="usage: sbatch --array=0-(N-1) sweep.sbatch SPEC.toml OUTDIR N [FLAGS...]"
spec=${1:?$usage}
outdir=${2:?$usage}
n=${3:?$usage}
shift 3
i=${SLURM_ARRAY_TASK_ID:?run as a job array: $usage}
if ! [[ $n =~ ^[1-9][0-9]*$ ]] || ((i >= n)); then
  echo "sweep.sbatch: array task $i is not a shard of N = $n: $usage" >&2
  exit 2
fi
mkdir -p "$outdir"
exec flowguide sweep "$spec" --shard "$i/$n" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$outdir/shard-$i-of-$n.jsonl" "$@"
