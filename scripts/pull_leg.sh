#!/usr/bin/env bash
# The more-pulls leg, run by scripts/release.sh after the first leg (models/README.md): collect
# 1800 more observations of random pulls, merge them into both training sets, train each
# first-leg model further (configs/train_*_pushpull_z_r3.yaml, into runs/MODEL_z_r3, 3 more
# adaptive rounds) and evaluate it into runs/eval_r3 with its report runs/eval_r3/RESULTS.md.
# Its checkpoints are not shipped: its pulls and adaptive rounds are there for the shipped models'
# training data (random pulls succeed rarely, so pull positives are the scarcest).
# About 2 h on 2 cores; resumes after a kill (run it again).
#   scripts/pull_leg.sh [EPISODES_PER_TASK]   (default 200)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib.sh
episodes=${1:-200}

for model in eqvafford where2act; do
  [[ -f "runs/.trained_$model" ]] || { echo "run scripts/release.sh first (no runs/${model}_z)" >&2; exit 2; }
done
collect data/pull_z_extra --config configs/collect_pull_z_extra.yaml
for model in eqvafford where2act; do $bin dataset merge data/pull_z_extra "$(data_of "$model")"; done
pipeline() { leg "$1" _r3 && evaluate "$1" _r3 "$episodes" runs/eval_r3; }
mkdir -p runs/eval_r3
both pull_leg pipeline
$bin report runs/eval_r3/*.json --out runs/eval_r3/RESULTS
