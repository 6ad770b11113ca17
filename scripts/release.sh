#!/usr/bin/env bash
# Reproduce the released checkpoints and table (models/). Long (about 2.5 h on 2 cores): run it
# in the background; every stage resumes after a kill (run the script again).
#   scripts/release.sh [EPISODES_PER_TASK]   (default 200)
set -euo pipefail
cd "$(dirname "$0")/.."
episodes=${1:-200}
bin=.venv/bin/eqv-planner
mkdir -p runs/eval logs

# 1. Data: offline random push/pull interactions (z setting, train shapes), and held-out sets.
collect() {  # collect OUT ARGS...: resume a killed run, else start one; once done, skip
  local out=$1; shift
  local done_mark="runs/.collected_$(basename "$out")"
  [[ -f "$done_mark" ]] && return 0
  if [[ -f "$out/dataset.json" ]]; then
    $bin collect --out "$out" "$@" --workers 2 --resume
  else
    $bin collect --out "$out" "$@" --workers 2
  fi
  touch "$done_mark"  # later runs append (adaptive rounds): never resume those as offline collection
}
collect data/pushpull_z --config configs/collect_pushpull_z.yaml
for split in test_shapes test_cats; do
  for setting in z so3; do
    collect "data/${split}_${setting}" --split "$split" --config "configs/heldout_${setting}.yaml"
  done
done

# 2. Training (z setting only, as in the paper) and 3. evaluation (z and SO(3), train-category
#    test shapes and test categories), one pipeline per model, both at once on one core each.
#    Adaptive rounds append to the training data, so the baseline gets its own copy of it.
[[ -d data/pushpull_z_where2act ]] || cp -r data/pushpull_z data/pushpull_z_where2act
train() {  # train MODEL DATA
  local args=(--config "configs/train_$1_pushpull_z.yaml" --data "$2" --out "runs/$1_z" --threads 1)
  if [[ -f "runs/$1_z/train_config.json" ]]; then
    $bin train "${args[@]}" --resume
  else
    $bin train "${args[@]}"
  fi
}
evaluate() {  # evaluate MODEL: its four cells, one after the other
  for setting in z so3; do
    for split in train-cats test-cats; do
      local data=data/$([[ $split == train-cats ]] && echo test_shapes || echo test_cats)_${setting}
      local out="runs/eval/$1_${setting}_${split}.json"
      [[ -f "$out" ]] && continue
      OMP_NUM_THREADS=1 $bin evaluate --checkpoint "runs/$1_z/checkpoint.pt" --setting "$setting" \
        --split "$split" --episodes "$episodes" --data "$data" --out "$out"
    done
  done
}
pipeline() {  # pipeline MODEL DATA
  [[ -f "runs/.trained_$1" ]] || { train "$1" "$2" && touch "runs/.trained_$1"; }
  evaluate "$1"
}
pipeline eqvafford data/pushpull_z > logs/eqvafford.log 2>&1 &
pipeline where2act data/pushpull_z_where2act > logs/where2act.log 2>&1 &
wait
$bin report runs/eval/*.json --out models/RESULTS

# 4. Ship: checkpoints with their config, curves, metrics and data summary.
for model in eqvafford where2act; do
  dest=models/${model}_pushpull_z
  mkdir -p "$dest"
  cp runs/${model}_z/{checkpoint.pt,train_config.json,metrics.jsonl,curves.png} "$dest/"
  data=$([[ $model == eqvafford ]] && echo data/pushpull_z || echo data/pushpull_z_where2act)
  $bin dataset stats "$data" > "$dest/data.txt"
done
mkdir -p models/eval && cp runs/eval/*.json models/eval/
