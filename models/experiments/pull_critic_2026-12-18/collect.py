"""Pull trials where the policy acts, for a roll-aware critic: at each episode's top point, the
8 best-ranked and 16 random other proposals of the shipped policy, each executed in Drake.
Usage: collect.py TASK EPISODES OUT_DIR [SEED]

The evaluation's draws on split `train` (the training shapes), seed 3 by default (no earlier
experiment's), z, the shipped settings (kind prior 0.125, gate 50, handle power 1, the adopted
clearance check). One file per episode, OUT_DIR/TASK_SEED_I.npz, written atomically; existing
ones are skipped, so a killed run resumes. Per file: p_W, n_W (N, 3) float32 the cloud; k the
top point; R_WG (24, 3, 3); success (24,) the rollout rule's verdict on whatever part moved (the
critic's label); right_kind (24,) the part was of the task's kind; rank (24,) the policy's rank; clear (24,) the
clearance check's verdict (the policy executes the best-scored clear one)."""
import os
import sys
from pathlib import Path

import numpy as np

from eqv_planner.clearance import ClearanceConfig
from eqv_planner.evaluate import TASKS, task_episodes, task_specs
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.policy import Policy
from eqv_planner.rollout import execute

CKPT = "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"


def main():
    task, episodes, out_dir = sys.argv[1], int(sys.argv[2]), Path(sys.argv[3])
    seed = int(sys.argv[4]) if len(sys.argv) > 4 else 3
    out_dir.mkdir(parents=True, exist_ok=True)
    policy = Policy.from_checkpoint(CKPT)
    primitive, kind = TASKS[task]
    prior = KindPrior(part_kind=kind, power=0.125, min_points=50, handle_power=1.0)
    for ep in task_episodes(specs=task_specs(task=task, split="train"), setting="z", task=task,
                            episodes=episodes, seed=seed, progress=True):
        path = out_dir / f"{task.replace(' ', '_')}_{seed}_{ep.index:04d}.npz"
        if path.exists() or not ep.observed.ok:
            continue
        obs = ep.observed.observation
        ranked = policy.decide(observation=obs, primitive=primitive, proposals=100,
                               seed=int(ep.rng.integers(1 << 31)), clearance=ClearanceConfig(), kind_prior=prior)
        k = ranked[0].point_index
        ranks = [j for j, r in enumerate(ranked) if r.point_index == k]
        rng = np.random.default_rng([seed, ep.index, 11])
        picked = ranks[:8] + sorted(rng.choice(ranks[8:], size=min(16, len(ranks) - 8), replace=False).tolist())
        success, right_kind = [], []
        for j in picked:
            o = execute(scene=ep.scene, action=ranked[j].action, state=ep.state)
            success.append(bool(o.success))
            right_kind.append(o.target_kind == kind)
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, p_W=obs.p_W.astype(np.float32), n_W=obs.n_W.astype(np.float32), k=k,
                 R_WG=np.stack([ranked[j].action.R_WG for j in picked]), success=np.array(success),
                 right_kind=np.array(right_kind), rank=np.array(picked),
                 clear=np.array([bool(ranked[j].clear) for j in picked]), task=task, index=ep.index)
        os.replace(tmp, path)


if __name__ == "__main__":
    main()
