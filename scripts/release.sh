#!/usr/bin/env bash
# Reproduce the released checkpoints and table (models/). Long (about 4.5 h on 2 cores): run it
# in the background; every stage resumes after a kill (run the script again).
#   scripts/release.sh [EPISODES_PER_TASK]   (default 200)
# The release is trained in two legs: the second release's recipe (configs/train_*_pushpull_z.yaml,
# into runs/MODEL_z), then the third release's, which goes on from that checkpoint with more pulls
# and more adaptive rounds (configs/train_*_pushpull_z_r3.yaml, into runs/MODEL_z_r3).
set -euo pipefail
cd "$(dirname "$0")/.."
episodes=${1:-200}
bin=.venv/bin/eqv-planner
mkdir -p runs/eval_r3 logs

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

# 2. Training (z setting only, as in the paper), one model per core, both at once. Adaptive
#    rounds append to the training data, so the baseline gets its own copy of it.
[[ -d data/pushpull_z_where2act ]] || cp -r data/pushpull_z data/pushpull_z_where2act
data_of() { [[ $1 == eqvafford ]] && echo data/pushpull_z || echo data/pushpull_z_where2act; }
train() {  # train MODEL CONFIG OUT
  local args=(--config "$2" --data "$(data_of "$1")" --out "$3" --threads 1)
  if [[ -f "$3/train_state.pt" ]]; then  # a run killed before its first checkpoint starts over
    $bin train "${args[@]}" --resume
  else
    $bin train "${args[@]}"
  fi
}
leg() {  # leg MODEL SUFFIX: train configs/train_MODEL_pushpull_zSUFFIX.yaml into runs/MODEL_zSUFFIX
  local mark="runs/.trained_$1$2"
  [[ -f "$mark" ]] || { train "$1" "configs/train_$1_pushpull_z$2.yaml" "runs/$1_z$2" && touch "$mark"; }
}
both() {  # both CMD...: CMD MODEL for each model at once (log: logs/<MODEL>_<CMD>.log); fail if either does
  local pids=() rc=0
  for model in eqvafford where2act; do "$@" "$model" > "logs/${model}_$1.log" 2>&1 & pids+=($!); done
  trap 'kill "${pids[@]}" 2>/dev/null' INT TERM  # killing the script stops both
  for pid in "${pids[@]}"; do wait "$pid" || rc=1; done  # never leave one running: a re-run would race it
  trap - INT TERM
  return $rc
}
leg1() { leg "$1" ""; }
both leg1

# 3. The third release's extra pulls, merged into both training sets (merge never duplicates).
collect data/pull_z_extra --config configs/collect_pull_z_extra.yaml
for model in eqvafford where2act; do $bin dataset merge data/pull_z_extra "$(data_of "$model")"; done

# 4. Second leg of training, then evaluation (z and SO(3), train-category test shapes and test
#    categories), one pipeline per model, both at once.
evaluate() {  # evaluate MODEL: its four cells, one after the other
  for setting in z so3; do
    for split in train-cats test-cats; do
      local data=data/$([[ $split == train-cats ]] && echo test_shapes || echo test_cats)_${setting}
      local out="runs/eval_r3/$1_${setting}_${split}.json"
      [[ -f "$out" ]] && continue
      OMP_NUM_THREADS=1 $bin evaluate --checkpoint "runs/$1_z_r3/checkpoint.pt" --setting "$setting" \
        --split "$split" --episodes "$episodes" --data "$data" --out "$out"
    done
  done
}
leg2() { leg "$1" _r3 && evaluate "$1"; }
both leg2
$bin report runs/eval_r3/*.json --out models/RESULTS

# 5. Ship: checkpoints with their config, curves, metrics and data summary.
for model in eqvafford where2act; do
  dest=models/${model}_pushpull_z
  mkdir -p "$dest"
  cp runs/${model}_z_r3/{checkpoint.pt,train_config.json,metrics.jsonl,curves.png} "$dest/"
  cp runs/${model}_z/train_config.json "$dest/train_config_leg1.json"
  $bin dataset stats "$(data_of "$model")" > "$dest/data.txt"
done
rm -f models/eval/*.json && mkdir -p models/eval && cp runs/eval_r3/*.json models/eval/
