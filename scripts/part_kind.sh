#!/usr/bin/env bash
# The shipped part-kind head (models/eqvafford_pushpull_z_part_kind/; models/README.md): labelled
# clouds (configs/collect_part_kind_z.yaml, about 15 min on 2 cores), the part_kind stage of
# `eqv-planner train` from the shipped EqvAfford (configs/train_eqvafford_part_kind.yaml, about 80 min
# on one thread), then its cells with `evaluate --kind-prior 0.25`, z and SO(3) at once, without and
# with the clearance check (about 35 min each on 2 cores), and the table again. Every step resumes
# after a kill (run the script again).
#   scripts/part_kind.sh [EPISODES_PER_TASK]   (default 200)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib.sh
episodes=${1:-200}
run=runs/eqvafford_z_part_kind

collect data/part_kind_z --config configs/collect_part_kind_z.yaml
if [[ ! -f runs/.trained_eqvafford_part_kind ]]; then
  args=(--config configs/train_eqvafford_part_kind.yaml --out "$run" --threads "${THREADS:-1}")
  if [[ -f $run/train_state.pt ]]; then $bin train "${args[@]}" --resume; else $bin train "${args[@]}"; fi
  $bin dataset stats data/part_kind_z > "$run/data.txt"
  touch runs/.trained_eqvafford_part_kind
fi

mkdir -p runs/eval_part_kind
evaluate_settings eqvafford _part_kind "$episodes" runs/eval_part_kind kind_prior
evaluate_settings eqvafford _part_kind "$episodes" runs/eval_part_kind kind_prior+clearance

dest=models/eqvafford_pushpull_z_part_kind
mkdir -p "$dest"
cp "$run"/{checkpoint.pt,train_config.json,metrics.jsonl,curves.png,data.txt} "$dest/"
cp runs/eval_part_kind/*.json models/eval/
$bin report models/eval/*.json --out models/RESULTS
