#!/usr/bin/env bash
# Reproduce the released checkpoints and table (models/). Long (about 2.5 h on 2 cores): run it
# in the background; every stage resumes after a kill (run the script again).
#   scripts/release.sh [EPISODES_PER_TASK]   (default 200)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib.sh
episodes=${1:-200}

# 1. Data: offline random push/pull interactions (z setting, train shapes), and held-out sets.
collect data/pushpull_z --config configs/collect_pushpull_z.yaml
for split in test_shapes test_cats; do
  for setting in z so3; do
    collect "data/${split}_${setting}" --split "$split" --config "configs/heldout_${setting}.yaml"
  done
done
[[ -d data/pushpull_z_where2act ]] || cp -r data/pushpull_z data/pushpull_z_where2act

# 2. Training (z setting only, as in the paper), then evaluation (z and SO(3), train-category
#    test shapes and test categories), one pipeline per model, both at once.
pipeline() { leg "$1" "" && evaluate "$1" "" "$episodes" runs/eval; }
mkdir -p runs/eval
both release pipeline
$bin report runs/eval/*.json --out models/RESULTS

# 3. Ship: checkpoints with their config, curves, metrics and data summary.
for model in eqvafford where2act; do
  dest=models/${model}_pushpull_z
  mkdir -p "$dest"
  cp runs/${model}_z/{checkpoint.pt,train_config.json,metrics.jsonl,curves.png} "$dest/"
  $bin dataset stats "$(data_of "$model")" > "$dest/data.txt"
done
mkdir -p models/eval && cp runs/eval/*.json models/eval/
