#!/usr/bin/env bash
# Release 2 (benchmark v2: Where2Act's friction, both protocols), built as a chain of stages that
# each fit about 2 h on 2 cores and resume after a kill (run the stage again). Large inputs live in
# the cache, outside the work tree: ${EQV_PLANNER_CACHE:-~/.cache/eqv_planner}/release2; a stage
# whose inputs are missing rebuilds them first, deterministically (the same seeds give the same
# content: `dataset stats --check` prints the digest to compare). Each stage records the commit it
# ran from in release2/stages/STAGE.txt.
#   scripts/release2.sh data    offline push/pull data at friction 4 (configs/collect_v2_pushpull_z.yaml,
#                               about 4.5 h on 2 cores, then the extra pulls and pushes toward 10,000 positives
#                               each, configs/collect_v2_pull_z.yaml and _push_z.yaml, about 4 h: over several
#                               sittings, run it again, it resumes) and the two held-out sets
#                               (configs/heldout_v2.yaml, about 1 h each)
#   scripts/release2.sh train MODEL   release 2's MODEL, eqvafford or where2act (configs/train_v2_MODEL.yaml:
#                               the same data, steps and adaptive rounds for both), on its own merge of the
#                               offline sets (its adaptive rounds append there), into release2/runs/MODEL;
#                               about 2 h (eqvafford) and 3 h (where2act) on 2 cores: run it again, it
#                               resumes; then the small artefacts (checkpoint, metrics, curves, config,
#                               the data it was trained on) into models/v2/MODEL
#   scripts/release2.sh part_kind   the part-kind head of release 2's EqvAfford, as release 1's
#                               (scripts/part_kind.sh's three trainings, the same configs, the policy's
#                               weights unchanged), from release2/runs/eqvafford on the push/pull set's
#                               labelled clouds, into release2/runs/eqvafford_part_kind*; about 2 h on 2
#                               cores, resumed after a kill; then models/v2/eqvafford_part_kind
#   scripts/release2.sh eval MODEL   its cells at benchmark v2 into models/v2/eval (200 episodes a task):
#                               the deployed protocol with the critic's held-out figures, the paper's
#                               protocol, benchmark v1's physics (the robustness row), and for EqvAfford
#                               the deployed extensions release 1 adopted, the part-kind prior and the
#                               clearance check together (its part-kind checkpoint; release 1's power, gate
#                               and handle power: KIND_PRIOR, KIND_PRIOR_MIN_POINTS, KIND_PRIOR_HANDLE); z
#                               and SO(3) at once, one core each; a finished cell is kept, a killed one
#                               starts over
#   scripts/release2.sh report  the tables of every cell there: models/v2/RESULTS.{md,json,png} (release 1's
#                               models/RESULTS.* stay until release 2 ships)
#   scripts/release2.sh status  where the chain stands: each stage done (its commit and time) or not,
#                               and each dataset collected, under way (what it holds so far) or not started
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

# The offline random data (configs/collect_v2_SET.yaml each): push/pull, then the extra pulls and
# pushes toward 10,000 positives each; and the splits of the held-out sets (configs/heldout_v2.yaml).
offline_sets=(pushpull_z pull_z push_z)
heldout_splits=(test_shapes test_cats)
models=${MODELS_DIR:-models/v2}  # the small artefacts, committed (a test points it elsewhere)

offline() {
  local part
  for part in "${offline_sets[@]}"; do collect "$root/data/$part" --config "configs/collect_v2_$part.yaml"; done
}

data() {
  offline
  for split in "${heldout_splits[@]}"; do
    collect "$root/data/heldout_$split" --split "$split" --config configs/heldout_v2.yaml
  done
  local part
  for part in "${offline_sets[@]}"; do  # the summary to commit
    echo "$part:"
    $bin dataset stats "$root/data/$part" --check
  done > "$root/stages/data_stats.txt"
  record data
}

train() {  # train MODEL
  local model=${1:-}
  case $model in
    eqvafford|where2act) ;;
    *) echo "release2 train: MODEL '${model}': allowed eqvafford, where2act" >&2; exit 2 ;;
  esac
  offline  # its input first (done: nothing to do; missing or killed: collected the same way again)
  local data=$root/data/offline_z_$model out=$root/runs/$model
  if [[ ! -d "$data" ]]; then  # the three offline sets merged into the model's own, whole or not at all
    rm -rf "$data.tmp"
    local part
    for part in "${offline_sets[@]}"; do $bin dataset merge "$root/data/$part" "$data.tmp"; done
    mv "$data.tmp" "$data"
  fi
  train_once "train_$model" "$out" --config "configs/train_v2_$model.yaml" --data "$data"
  ship_run "$out" "$data" "train_$model" "$models/$model"
}

train_once() {  # train_once STAGE RUN ARGS...: `train ARGS` into RUN unless STAGE is recorded; a killed run resumed
  [[ -f "$root/stages/$1.txt" ]] && return 0
  local args=("${@:3}" --out "$2" --threads "${THREADS:-2}")
  mkdir -p "$root/runs"
  if has_state "$2"; then $bin train "${args[@]}" --resume; else $bin train "${args[@]}"; fi
  record "$1"
}

ship_run() {  # ship_run RUN DATA STAGE DEST: a run's small artefacts, its data's summary and its commit into DEST
  mkdir -p "$4"
  local f
  for f in checkpoint.pt train_config.json metrics.jsonl curves.png; do
    if [[ -f "$1/$f" ]]; then cp "$1/$f" "$4/"; fi
  done
  $bin dataset stats "$2" > "$4/data.txt"
  cp "$root/stages/$3.txt" "$4/commit.txt"
}

# The part-kind head's trainings, in order, each from the one before: release 1's configs
# (configs/train_eqvafford_NAME.yaml), given this release's start and labelled clouds.
head_runs=(part_kind part_kind_balanced part_kind_handle)

part_kind() {
  train eqvafford  # the policy the head is added to (trained once, shipped)
  # The labels are per point of each observation: any cloud set of the training shapes serves, and
  # the push/pull set, collected apart from the adaptive rounds, stays as it was collected.
  local labels=$root/data/pushpull_z start=$root/runs/eqvafford/checkpoint.pt name out
  for name in "${head_runs[@]}"; do
    out=$root/runs/eqvafford_$name
    train_once "train_eqvafford_$name" "$out" --config "configs/train_eqvafford_$name.yaml" --data "$labels" \
      --init-from "$start"
    start=$out/checkpoint.pt
  done
  ship_run "$out" "$labels" "train_eqvafford_$name" "$models/eqvafford_part_kind"
}

eval_dir=${EVAL_DIR:-models/v2/eval}  # small JSON, committed (a test points it elsewhere)

eval_cell() {  # eval_cell MODEL SETTING SPLIT VARIANT: one cell of release 2's tables, unless it is there
  local model=$1 setting=$2 split=$3 variant=$4
  local out="$eval_dir/${model}_${setting}_${split}${variant:+_$variant}.json"
  [[ -f "$out" ]] && return 0
  local held=$root/data/heldout_$([[ $split == train-cats ]] && echo test_shapes || echo test_cats)
  local args=(--benchmark v2 --data "$held") checkpoint=$model  # the deployed protocol, with the critic's held-out figures
  local prior=(--kind-prior "${KIND_PRIOR:-0.125}" --kind-prior-min-points "${KIND_PRIOR_MIN_POINTS:-50}"
               --handle-prior "${KIND_PRIOR_HANDLE:-1}")
  case $variant in
    paper) args=(--benchmark v2 --protocol paper) ;;  # the critic's figures are the deployed cell's
    v1_physics) args=(--benchmark v1) ;;  # the robustness row
    # With the head's held-out recall (the critic is the policy's, unchanged).
    kind_prior+clearance) args=(--benchmark v2 --data "$held" "${prior[@]}" --clearance)
                          checkpoint=${model}_part_kind ;;
  esac
  OMP_NUM_THREADS=1 $bin evaluate --checkpoint "$models/$checkpoint/checkpoint.pt" --setting "$setting" \
    --split "$split" --episodes "${EPISODES:-200}" "${args[@]}" --out "$out"  # written whole or not at all
}

evaluation() {  # evaluation MODEL: its cells, z and SO(3) at once (one core each), a finished cell kept
  local model=${1:-} split variant setting
  case $model in
    eqvafford|where2act) ;;
    *) echo "release2 eval: MODEL '${model}': allowed eqvafford, where2act" >&2; exit 2 ;;
  esac
  local variants=("" paper v1_physics)
  # Its checkpoint in this tree first (a trained model is not trained again, only shipped), and
  # EqvAfford's part-kind checkpoint (the part_kind stage ships the policy first).
  if [[ $model == eqvafford ]]; then
    part_kind
    variants+=(kind_prior+clearance)
  else
    train "$model"
  fi
  data  # and the held-out sets (each set finished is not collected again)
  mkdir -p "$eval_dir"
  for variant in "${variants[@]}"; do
    for split in train-cats test-cats; do
      for setting in z so3; do
        spawn "logs/v2_${model}_${setting}_${split}${variant:+_$variant}.log" \
          eval_cell "$model" "$setting" "$split" "$variant"
      done
      wait_spawned || { echo "release2 eval: a cell failed: logs/v2_${model}_*.log" >&2; return 1; }
    done
  done
  record "eval_$model"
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

status() {
  local name f part d
  for name in data train_eqvafford train_where2act "${head_runs[@]/#/train_eqvafford_}" eval_eqvafford \
              eval_where2act report goals; do
    f=$root/stages/$name.txt
    if [[ -f $f ]]; then
      printf '%-38s done %s, commit %s\n' "$name" "$(sed -n 2p "$f")" "$(head -c 12 "$f")"
    else
      printf '%-38s not done\n' "$name"
    fi
  done
  for part in "${offline_sets[@]}" "${heldout_splits[@]/#/heldout_}"; do
    d=$root/data/$part
    if [[ -f $root/.collected_$part ]]; then
      printf '%-38s collected\n' "data/$part"
    elif [[ -f $d/dataset.json ]]; then
      local stats
      stats=$($bin dataset stats "$d")
      stats=${stats%%$'\n'*}
      printf '%-38s under way: %s\n' "data/$part" "${stats#"$d": }"
    else
      printf '%-38s not started\n' "data/$part"
    fi
  done
}

case $stage in
  data) data ;;
  train) train "${2:-}" ;;
  part_kind) part_kind ;;
  eval) evaluation "${2:-}" ;;
  report) $bin report "$eval_dir"/*.json --out "${RESULTS:-models/v2/RESULTS}" && record report ;;
  goals) goals ;;
  status) status ;;
  *) echo "release2: unknown stage '${stage}'; stages: data, train, part_kind, eval, report, goals, status" >&2
     exit 2 ;;
esac
