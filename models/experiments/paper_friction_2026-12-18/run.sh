#!/bin/bash
# Two lanes on 2 cores: the control (MU 1, train-cats) then MU 4 test-cats; MU 4 train-cats.
set -e
D=models/experiments/paper_friction_2026-12-18
P=.venv/bin/python
( [ -f $D/mu1_train-cats.json ] || $P $D/evaluate_mu.py --split train-cats --mu 1 --out $D/mu1_train-cats.json
  [ -f $D/mu4_test-cats.json ] || $P $D/evaluate_mu.py --split test-cats --mu 4 --out $D/mu4_test-cats.json ) &
( [ -f $D/mu4_train-cats.json ] || $P $D/evaluate_mu.py --split train-cats --mu 4 --out $D/mu4_train-cats.json ) &
wait
