"""One model's affordance map and actor (A), another's critic scores (B; "mean": the mean of both critics), with the clearance check, z.

    .venv/bin/python models/experiments/clearance_2026-12-16/mix_models.py test_shapes critic OUT.json A.pt B.pt
"""
import json, sys
import numpy as np, torch
from eqv_planner.clearance import ClearanceConfig
from eqv_planner.evaluate import TASKS, task_success
from eqv_planner.learning.checkpoint import load_checkpoint
from eqv_planner.policy import Policy
split, mode, out = sys.argv[1:4]
torch.set_num_threads(1)
A, _ = load_checkpoint(path=sys.argv[4])  # map and actor
B, _ = load_checkpoint(path=sys.argv[5])  # critic
A.eval(); B.eval()

class Mix:
    """A model for Policy: A's encoding, affordance and proposals; B's critic (or both critics' mean)
    scoring them. Policy.score_proposals does the rest."""
    latent_dim = A.latent_dim

    def eval(self):
        return self

    def encode_observation(self, observation):
        return (A.encode_observation(observation), B.encode_observation(observation))

    def affordance(self, enc, primitive):
        return A.affordance(enc[0], primitive)

    def propose(self, enc, cloud, point, primitive, z):
        return A.propose(enc[0], cloud, point, primitive, z)

    def score(self, enc, cloud, point, R_WG, primitive):
        s = B.score(enc[1], cloud, point, R_WG, primitive)
        return 0.5 * (s + A.score(enc[0], cloud, point, R_WG, primitive)) if mode == "mean" else s


pol = Policy(Mix())
res = {}
for task in TASKS:
    res[task] = task_success(policy=pol, split=split, setting="z", task=task, episodes=200, seed=0, clearance=ClearanceConfig())
    print(task, res[task]["rate"], res[task]["outcomes"], flush=True)
json.dump(res, open(out, "w"), indent=1)
