#!/usr/bin/env bash
# The on-policy leg of the shipped EqvAfford, run by scripts/release.sh after the first leg and
# scripts/pull_leg.sh: the first leg's EqvAfford (runs/eqvafford_z) collects 1000 observations of
# its own choices (configs/collect_onpolicy_z.yaml), they are merged into its training set, and it
# trains further on all of it (configs/train_eqvafford_pushpull_z_op.yaml, into runs/eqvafford_z_op,
# both cores), then is evaluated into runs/eval_op (z and SO(3) at once) with its report
# runs/eval_op/RESULTS.md. The baseline is not retrained here: the first leg's evaluations of it
# (runs/eval) are copied in, so the table has all its columns. About 1.5 h on 2 cores; resumes
# after a kill.
#   scripts/onpolicy_leg.sh [EPISODES_PER_TASK]   (default 200)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib.sh
episodes=${1:-200}

data=data/onpolicy_z; config=configs/collect_onpolicy_z.yaml; suffix=_op; baseline_eval=runs/eval
needs=("eqvafford:runs/eqvafford_z: run scripts/release.sh first"
       "eqvafford_r3:the more-pulls leg: run scripts/pull_leg.sh first (its data is part of this leg's)")
for need in "${needs[@]}"; do
  [[ -f runs/.trained_${need%%:*} ]] || { echo "the on-policy leg needs ${need#*:}" >&2; exit 2; }
done
baseline=("$baseline_eval"/where2act_*.json)
[[ -f ${baseline[0]} ]] || { echo "the on-policy leg needs $baseline_eval/where2act_*.json: run scripts/release.sh first" >&2; exit 2; }

collect "$data" --config "$config"
$bin dataset merge "$data" "$(data_of eqvafford)"
THREADS=2 leg eqvafford "$suffix"
eval_dir=runs/eval$suffix
mkdir -p "$eval_dir"
evaluate_settings eqvafford "$suffix" "$episodes" "$eval_dir"
for f in "${baseline[@]}"; do [[ -e $eval_dir/${f##*/} ]] || cp "$f" "$eval_dir/"; done
$bin report "$eval_dir"/*.json --out "$eval_dir/RESULTS"
