"""One model's affordance map and actor (A), another's critic scores (B; "mean": the mean of both critics), with the clearance check, z.

    .venv/bin/python models/experiments/clearance_2026-12-16/mix_models.py test_shapes critic OUT.json A.pt B.pt
"""
"""Release map + actor, critic scores from another model (or the mean of both)."""
import json, sys
import numpy as np, torch
from eqv_planner.clearance import ClearanceConfig
from eqv_planner.evaluate import TASKS, task_success
from eqv_planner.learning.checkpoint import load_checkpoint
from eqv_planner.policy import Policy
from eqv_planner.primitives import PRIMITIVES
split, mode, out = sys.argv[1:4]
torch.set_num_threads(1)
A, _ = load_checkpoint(path=sys.argv[4])  # map and actor
B, _ = load_checkpoint(path=sys.argv[5])  # critic
A.eval(); B.eval()

class Mix(Policy):
    @torch.no_grad()
    def encode(self, observation):
        return (A.encode_observation(observation), B.encode_observation(observation))
    @torch.no_grad()
    def affordance(self, enc, primitive):
        return A.affordance(enc[0], torch.tensor([PRIMITIVES.index(primitive)]))[0].numpy()
    @torch.no_grad()
    def score_proposals(self, enc, *, point_index, primitive, proposals, seed):
        m = len(point_index)
        g = torch.Generator().manual_seed(seed)
        z = torch.randn(m, proposals, A.latent_dim, generator=g)
        cloud = torch.zeros(m, dtype=torch.long)
        point = torch.as_tensor(np.asarray(point_index), dtype=torch.long)
        pid = torch.as_tensor([PRIMITIVES.index(p) for p in primitive], dtype=torch.long)
        R = A.propose(enc[0], cloud, point, pid, z)
        rep = lambda t: t.unsqueeze(1).expand(-1, proposals).reshape(-1)
        sB = B.score(enc[1], rep(cloud), rep(point), R.reshape(-1, 3, 3), rep(pid))
        if mode == "mean":
            sB = 0.5 * (sB + A.score(enc[0], rep(cloud), rep(point), R.reshape(-1, 3, 3), rep(pid)))
        return R.double().numpy(), sB.reshape(m, proposals).numpy()

pol = Mix(A)
res = {}
for task in TASKS:
    res[task] = task_success(policy=pol, split=split, setting="z", task=task, episodes=200, seed=0, clearance=ClearanceConfig())
    print(task, res[task]["rate"], res[task]["outcomes"], flush=True)
json.dump(res, open(out, "w"), indent=1)
