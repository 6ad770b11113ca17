#!/usr/bin/env bash
# Reproduce the released checkpoints and table (models/). Long: run it in the background.
#   scripts/release.sh [EPISODES_PER_TASK]   (default 200)
set -euo pipefail
cd "$(dirname "$0")/.."
episodes=${1:-200}
bin=.venv/bin/eqv-planner

# 1. Data: offline random push/pull interactions (z setting, train shapes), and held-out sets.
$bin collect --config configs/collect_pushpull_z.yaml --out data/pushpull_z --workers 2 || \
  $bin collect --config configs/collect_pushpull_z.yaml --out data/pushpull_z --workers 2 --resume
for split in test_shapes test_cats; do
  for setting in z so3; do
    $bin collect --split "$split" --config configs/heldout_${setting}.yaml --out "data/${split}_${setting}" --workers 2
  done
done

# 2. Training (z setting only, as in the paper).
for model in eqvafford where2act; do
  $bin train --config "configs/train_${model}_pushpull_z.yaml" --out "runs/${model}_z" \
    || $bin train --config "configs/train_${model}_pushpull_z.yaml" --out "runs/${model}_z" --resume
done

# 3. Evaluation: both models, z and SO(3), train-category test shapes and test categories.
mkdir -p runs/eval
for model in eqvafford where2act; do
  for setting in z so3; do
    for split in train-cats test-cats; do
      data=data/$([[ $split == train-cats ]] && echo test_shapes || echo test_cats)_${setting}
      $bin evaluate --checkpoint "runs/${model}_z/checkpoint.pt" --setting "$setting" --split "$split" \
        --episodes "$episodes" --data "$data" --out "runs/eval/${model}_${setting}_${split}.json"
    done
  done
done
$bin report runs/eval/*.json --out models/RESULTS
