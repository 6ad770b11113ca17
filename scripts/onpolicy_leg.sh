#!/usr/bin/env bash
# The on-policy legs of 2026-12-16 (models/README.md). Round 1 is run by scripts/release.sh
# after the first leg and scripts/pull_leg.sh: the first leg's EqvAfford (runs/eqvafford_z)
# collects 1000 observations of its own choices (configs/collect_onpolicy_z.yaml), they are
# merged into its training set, and it trains further on all of it
# (configs/train_eqvafford_pushpull_z_op.yaml, into runs/eqvafford_z_op, both cores), then is
# evaluated into runs/eval_op (z and SO(3) at once) with its report runs/eval_op/RESULTS.md.
# Round 2 (tried, not shipped; run it by hand after scripts/release.sh) does the same with round 1's
# model (configs/collect_onpolicy_z2.yaml, configs/train_eqvafford_pushpull_z_op2.yaml,
# runs/eqvafford_z_op2, runs/eval_op2). The baseline is not retrained here: the evaluations of
# the baseline of its time are copied in (round 1: the first leg's, runs/eval; round 2: the
# retrained one's, runs/eval_v2), so the table has all its columns. About 1.5 h per round on
# 2 cores; resumes after a kill.
#   scripts/onpolicy_leg.sh [EPISODES_PER_TASK [ROUND]]   (defaults 200, 1)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib.sh
episodes=${1:-200}
round=${2:-1}

case $round in
  1) data=data/onpolicy_z; config=configs/collect_onpolicy_z.yaml; suffix=_op; baseline_eval=runs/eval
     needs=("eqvafford:runs/eqvafford_z: run scripts/release.sh first"
            "eqvafford_r3:the more-pulls leg: run scripts/pull_leg.sh first (its data is part of this leg's)") ;;
  2) data=data/onpolicy_z2; config=configs/collect_onpolicy_z2.yaml; suffix=_op2; baseline_eval=runs/eval_v2
     needs=("eqvafford_op:runs/eqvafford_z_op: run scripts/onpolicy_leg.sh EPISODES 1 first"
            "where2act_v2:runs/where2act_z_v2: run scripts/release.sh first (its step 4)") ;;
  *) echo "ROUND must be 1 or 2, got '$round'" >&2; exit 2 ;;
esac
for need in "${needs[@]}"; do
  [[ -f runs/.trained_${need%%:*} ]] || { echo "round $round needs ${need#*:}" >&2; exit 2; }
done
baseline=("$baseline_eval"/where2act_*.json)
[[ -f ${baseline[0]} ]] || { echo "round $round needs $baseline_eval/where2act_*.json: run scripts/release.sh first" >&2; exit 2; }

collect "$data" --config "$config"
$bin dataset merge "$data" "$(data_of eqvafford)"
THREADS=2 leg eqvafford "$suffix"
eval_dir=runs/eval$suffix
mkdir -p "$eval_dir"
evaluate_settings eqvafford "$suffix" "$episodes" "$eval_dir"
for f in "${baseline[@]}"; do [[ -e $eval_dir/${f##*/} ]] || cp "$f" "$eval_dir/"; done
$bin report "$eval_dir"/*.json --out "$eval_dir/RESULTS"
