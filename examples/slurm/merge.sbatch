#!/bin/bash
# Merges the shards of examples/slurm/sweep.sbatch once the whole array has finished:
#
#   array=$(sbatch --parsable --array=0-3 examples/slurm/sweep.sbatch SPEC.toml out/sweep)
#   sbatch --dependency=afterok:$array examples/slurm/merge.sbatch out/sweep
#SBATCH --job-name=ce150-sweep-merge
#SBATCH --output=%x-%j.out
set -euo pipefail
out=${1:?usage: sbatch --dependency=afterok:ARRAY merge.sbatch OUT_DIR}
runner=${HIL_RUNNER:-target/release/hil-runner}
"$runner" sweep merge "$out"/shard-* --out "$out/merged"
