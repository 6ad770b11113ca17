#!/usr/bin/env bash
# Release 2 (benchmark v2: Where2Act's friction, both protocols), built as a chain of stages that
# each fit about 2 h on 2 cores and resume after a kill (run the stage again). Large inputs live in
# the cache, outside the work tree: ${EQV_PLANNER_CACHE:-~/.cache/eqv_planner}/release2; a stage
# whose inputs are missing rebuilds them first, deterministically (the same seeds give the same
# content: `dataset stats --check` prints the digest to compare). Each stage records the commit it
# ran from in release2/stages/STAGE.txt.
#   scripts/release2.sh data    offline push/pull data at friction 4 (configs/collect_v2_pushpull_z.yaml:
#                               about 4.5 h on 2 cores, over several sittings: run it again, it resumes) and
#                               the two held-out sets (configs/heldout_v2.yaml, about 1 h each)
#   scripts/release2.sh goals   the shipped EqvAfford's goal runs (evaluate --goals, the six goal tasks, 200 runs
#                               each, with the part-kind prior and memory as the planning-integration suite runs
#                               them): a cell per setting and split into models/goals/, z and SO(3) at once, one
#                               core each, about 1.7 h a split; a killed cell starts over, a finished one is kept;
#                               then their table, models/goals/GOALS.md
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib.sh
cache=${EQV_PLANNER_CACHE:-$HOME/.cache/eqv_planner}
root=$cache/release2
mkdir -p "$root/stages"
export MARKS=$root  # the done marks travel with the data, not with a work tree
stage=${1:-}

record() {  # record STAGE: the commit and time this stage finished at
  { git rev-parse HEAD; date -u +%Y-%m-%dT%H:%M:%SZ; } > "$root/stages/$1.txt"
}

data() {
  collect "$root/data/pushpull_z" --config configs/collect_v2_pushpull_z.yaml
  for split in test_shapes test_cats; do
    collect "$root/data/heldout_$split" --split "$split" --config configs/heldout_v2.yaml
  done
  $bin dataset stats "$root/data/pushpull_z" --check > "$root/stages/data_stats.txt"  # the summary to commit
  record data
}

goals_dir=${GOALS_DIR:-models/goals}  # small JSON, committed (a test points it elsewhere)

goal_cell() {  # goal_cell SETTING SPLIT: one cell of the goal runs' table, unless it is there
  local out="$goals_dir/eqvafford_$1_$2.json"
  [[ -f "$out" ]] && return 0
  OMP_NUM_THREADS=1 $bin evaluate --goals --checkpoint models/eqvafford_pushpull_z_part_kind/checkpoint.pt \
    --kind-prior 0.125 --kind-prior-min-points 50 --memory --setting "$1" --split "$2" \
    --episodes "${GOAL_EPISODES:-200}" --out "$out"  # written whole or not at all
}

goals() {
  mkdir -p "$goals_dir"
  local split setting
  for split in train-cats test-cats; do
    for setting in z so3; do spawn "logs/goals_${setting}_${split}.log" goal_cell "$setting" "$split"; done
    wait_spawned || { echo "release2 goals: a cell failed: logs/goals_*_${split}.log" >&2; return 1; }
  done
  $bin report "$goals_dir"/eqvafford_*.json --out "$goals_dir/GOALS"
  record goals
}

case $stage in
  data) data ;;
  goals) goals ;;
  *) echo "release2: unknown stage '${stage}'; stages: data, goals" >&2; exit 2 ;;
esac
