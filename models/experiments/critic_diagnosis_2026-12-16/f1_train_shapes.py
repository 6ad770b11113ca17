# (models/experiments/critic_diagnosis_2026-12-16; run from the repo root with .venv/bin/python)
"""F1 of a critic on TRAINING shapes' valid trials (first N clouds of the offline run), with the
held-out protocol: is the held-out gap overfitting or is the critic weak everywhere?"""
import json, sys, torch
torch.set_num_threads(int(sys.argv[4]) if len(sys.argv) > 4 else 2)
from eqv_planner.policy import Policy
from eqv_planner.evaluate import critic_f1_per_task
r = critic_f1_per_task(policy=Policy.from_checkpoint(sys.argv[1]), data=sys.argv[2], max_units=int(sys.argv[3]))
print(sys.argv[1], sys.argv[2], json.dumps({t: (round(100 * v["f1"], 1), [round(100 * x, 1) for x in v["ci95"]], v.get("positives"), v.get("negatives")) for t, v in r.items()}))
