#!/bin/bash
# A sweep as a Slurm job array: task K of N runs `--shard K/N` into out/sweep/shard-K; a job
# depending on the array merges the shards into out/sweep/merged (the files one process writes).
#
#   sbatch --array=0-3 examples/slurm/sweep.sbatch examples/sweep-table2.toml out/sweep
#
# Run from the repository (dist/ packed by `cargo xtask fmus`, hil-runner built with
# `cargo build --release -p hil-runner`), on a file system every node sees.
#SBATCH --job-name=ce150-sweep
#SBATCH --output=%x-%A_%a.out
#SBATCH --cpus-per-task=2
set -euo pipefail
spec=${1:?usage: sbatch --array=0-N sweep.sbatch SPEC.toml OUT_DIR}
out=${2:?usage: sbatch --array=0-N sweep.sbatch SPEC.toml OUT_DIR}
runner=${HIL_RUNNER:-target/release/hil-runner}
n=${SLURM_ARRAY_TASK_COUNT:?submit as an array: sbatch --array=0-N}
k=${SLURM_ARRAY_TASK_ID:?submit as an array: sbatch --array=0-N}
"$runner" sweep "$spec" --shard "$k/$n" --jobs "${SLURM_CPUS_PER_TASK:-1}" --out "$out/shard-$k"
# The last task to finish submits nothing; the merge is its own job (see merge.sbatch).
