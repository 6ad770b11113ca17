#!/usr/bin/env bash
# Reproduce the shipped EqvAfford and Where2Act checkpoints, their evaluation cells and the table
# (models/; models/README.md). Long (about 7.5 h on 2 cores: the held-out sets 0.5 h, the first leg
# 2.5 h, scripts/pull_leg.sh 2 h, scripts/onpolicy_leg.sh 1.5 h, the shipped baseline's training and
# evaluation 0.5 h, the clearance-checked cells 0.5 h): run it in the background; every stage
# resumes after a kill (run the script again). The part-kind checkpoint is scripts/part_kind.sh's:
# run that afterwards, since step 6 here replaces models/eval/.
#   scripts/release.sh [EPISODES_PER_TASK]   (default 200)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib.sh
episodes=${1:-200}

# 1. Data: offline random push/pull interactions (z setting, train shapes), and the held-out sets
#    of the critic's F1 (one per split, for both settings: evaluate moves each cloud to its pose).
collect data/pushpull_z --config configs/collect_pushpull_z.yaml
for split in test_shapes test_cats; do
  collect "data/heldout_${split}" --split "$split" --config configs/heldout.yaml
done
[[ -d data/pushpull_z_where2act ]] || cp -r data/pushpull_z data/pushpull_z_where2act

# 2. First leg: training (z setting only, as in the paper), then evaluation (z and SO(3),
#    train-category test shapes and test categories), one pipeline per model, both at once.
pipeline() { leg "$1" "" && evaluate "$1" "" "$episodes" runs/eval; }
mkdir -p runs/eval
both release pipeline
$bin report runs/eval/*.json --out runs/eval/RESULTS
ship() {  # ship MODEL RUN: checkpoint with its config, curves, metrics and data summary
  local dest=models/$1_pushpull_z
  mkdir -p "$dest"
  cp "$2"/{checkpoint.pt,train_config.json,metrics.jsonl,curves.png,data.txt} "$dest/"
}

# 3. EqvAfford goes on: more pulls with 3 more adaptive rounds (its data), then 1000
#    observations of the first leg's own choices, on all of which it trains further from the
#    first leg. The released EqvAfford is that on-policy leg's (runs/eqvafford_z_op).
# In the background and waited for: a kill of this script then stops them too.
spawn logs/pull_leg.log scripts/pull_leg.sh "$episodes" && wait_spawned
spawn logs/onpolicy_leg.log scripts/onpolicy_leg.sh "$episodes" && wait_spawned

# 4. The shipped baseline: from scratch on its data as the earlier legs left it (their adaptive
#    rounds included), with the points' coordinates at its finest PointNet++ level
#    (configs/train_where2act_pushpull_z_v2.yaml), evaluated into runs/eval_v2 (z and SO(3) at once).
THREADS=2 leg where2act _v2
mkdir -p runs/eval_v2
evaluate_settings where2act _v2 "$episodes" runs/eval_v2

# 5. Both shipped models with their proposals checked against the observed cloud (evaluate
#    --clearance, a stated change of the protocol: its own table in the report), z and SO(3) at once.
mkdir -p runs/eval_clearance
evaluate_settings eqvafford _op "$episodes" runs/eval_clearance clearance
evaluate_settings where2act _v2 "$episodes" runs/eval_clearance clearance

# 6. Ship both and the table.
ship eqvafford runs/eqvafford_z_op
ship where2act runs/where2act_z_v2
rm -f models/eval/*.json && mkdir -p models/eval
cp runs/eval_op/eqvafford_*.json runs/eval_v2/where2act_*.json runs/eval_clearance/*.json models/eval/
$bin report models/eval/*.json --out models/RESULTS
