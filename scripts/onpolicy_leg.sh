#!/usr/bin/env bash
# The on-policy leg of 2026-12-16 (models/README.md), which made the shipped EqvAfford. Run by
# scripts/release.sh after the first leg and scripts/pull_leg.sh: the first leg's EqvAfford
# (runs/eqvafford_z) collects 1000 observations of its own choices
# (configs/collect_onpolicy_z.yaml), they are merged into its training set, and it trains
# further on all of it (configs/train_eqvafford_pushpull_z_op.yaml, into runs/eqvafford_z_op,
# both cores), then is evaluated into runs/eval_op (z and SO(3) at once) with its report
# runs/eval_op/RESULTS.md. The baseline is not retrained: the first leg's evaluations of it are
# copied in, so the table has all its columns. About 1.5 h on 2 cores; resumes after a kill.
#   scripts/onpolicy_leg.sh [EPISODES_PER_TASK]   (default 200)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib.sh
episodes=${1:-200}

[[ -f runs/.trained_eqvafford ]] || { echo "run scripts/release.sh first (no runs/eqvafford_z)" >&2; exit 2; }
[[ -f runs/.trained_eqvafford_r3 ]] || { echo "run scripts/pull_leg.sh first (its data is part of this leg's)" >&2; exit 2; }
collect data/onpolicy_z --config configs/collect_onpolicy_z.yaml
$bin dataset merge data/onpolicy_z "$(data_of eqvafford)"
THREADS=2 leg eqvafford _op
mkdir -p runs/eval_op
evaluate_settings eqvafford _op "$episodes" runs/eval_op
baseline=(runs/eval/where2act_*.json)
[[ -f ${baseline[0]} ]] || { echo "no runs/eval/where2act_*.json: run scripts/release.sh first" >&2; exit 2; }
for f in "${baseline[@]}"; do [[ -e runs/eval_op/${f##*/} ]] || cp "$f" runs/eval_op/; done
$bin report runs/eval_op/*.json --out runs/eval_op/RESULTS
