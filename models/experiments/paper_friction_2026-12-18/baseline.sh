#!/bin/bash
# The Where2Act baseline's checked cells (evaluate --clearance) at friction 4, z and SO(3).
# Usage: baseline.sh SPLIT  (train-cats | test-cats); skips files already there.
set -e
D=models/experiments/paper_friction_2026-12-18
for setting in z so3; do
  out=$D/where2act_mu4_${setting}_$1.json
  [ -f $out ] || .venv/bin/eqv-planner evaluate --checkpoint models/where2act_pushpull_z/checkpoint.pt \
      --setting $setting --split $1 --episodes 200 --seed 0 --clearance --friction 4 --out $out
done
