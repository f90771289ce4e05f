#!/usr/bin/env bash
# CI: a small sweep as a 4-task Slurm job array with a dependent merge job, checked row for row
# against the same sweep on this machine alone. Needs a running Slurm (slurm_single_node.sh).
set -euo pipefail
cd "$(dirname "$0")/../.."
hsim="$(pwd)/target/release/hsim"
sweep="$(pwd)/sweeps/ci_grid.toml"
work=$(mktemp -d /tmp/hsim-slurm.XXXXXX)

array=$(sbatch --parsable --array=0-3 --cpus-per-task=1 --output="$work/array-%a.out" \
  --wrap "$hsim sweep $sweep --shard auto --threads 1 --out $work/shard-\$SLURM_ARRAY_TASK_ID")
echo "submitted array job $array"
# The merge runs only once every task of the array has succeeded; --wait blocks until it ends.
sbatch --wait --parsable --dependency="afterok:$array" --output="$work/merge.out" \
  --wrap "$hsim merge $sweep $work/shard-0 $work/shard-1 $work/shard-2 $work/shard-3 -o $work/merged"
cat "$work"/array-*.out "$work/merge.out"
test -f "$work/merged/summary.csv"

"$hsim" sweep "$sweep" --out "$work/single"
python3 scripts/checks/compare_summaries.py "$work/merged/summary.csv" "$work/single/summary.csv"
