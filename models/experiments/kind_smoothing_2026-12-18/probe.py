"""Does averaging the part-kind head's P(kind) over a neighbourhood put the top point on the
task's part (pushes) or at a handle of it (pulls) more often? A probe without rollouts.
Usage: probe.py TASK EPISODES OUT.jsonl [SEED]

The evaluation's draws on split `train` (seed 2 by default), z; the shipped prior (power 0.125,
gate 50, handle power 1 on pulls), with P(kind) replaced by its mean over the observed points
within radius r of each point, for r in RADII (0: the shipped prior). Per episode and r: the top
point's true part kind and whether it is at a handle (learning.part_kind.handle_points).
Labels are read for the record only."""
import json
import sys

import numpy as np

from eqv_planner.evaluate import TASKS, task_episodes, task_specs
from eqv_planner.learning.part_kind import KindPrior, handle_points
from eqv_planner.observation import PART_KINDS
from eqv_planner.policy import Policy

CKPT = "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"
RADII = (0.0, 0.02, 0.04, 0.08)


def smoothed(p_W, probs, radius):
    """(N, K) the mean of probs over the points within radius of each point (itself included)."""
    if radius == 0:
        return probs
    p = np.asarray(p_W, np.float64)
    sq = (p * p).sum(1)
    near = (sq[:, None] + sq[None, :] - 2 * p @ p.T <= radius * radius).astype(np.float64)  # (N, N)
    return near @ probs / near.sum(axis=1, keepdims=True)


def main():
    task, episodes, out_path = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    seed = int(sys.argv[4]) if len(sys.argv) > 4 else 2
    policy = Policy.from_checkpoint(CKPT)
    primitive, kind = TASKS[task]
    pull = primitive == "pulling"
    prior = KindPrior(part_kind=kind, power=0.125, min_points=50, handle_power=1.0 if pull else 0.0)
    with open(out_path, "w") as fh:
        for ep in task_episodes(specs=task_specs(task=task, split="train"), setting="z", task=task,
                                episodes=episodes, seed=seed):
            if not ep.observed.ok:
                continue
            obs = ep.observed.observation
            aff = policy.affordance(policy.encode(obs), primitive)
            probs, handle = (policy.model.part_kind_and_handle_probs(obs) if pull
                             else (policy.model.part_kind_probs(obs), None))
            at_handle = handle_points(obs.p_W, obs.n_W, obs.part_id)
            rec = {"task": task, "seed": seed, "i": ep.index}
            for r in RADII:
                k = int(np.argmax(aff * prior.weight(smoothed(obs.p_W, probs, r), handle)))
                rec[str(r)] = {"kind": PART_KINDS[int(obs.part_kind[k])], "at_handle": bool(at_handle[k])}
            fh.write(json.dumps(rec) + "\n")
            fh.flush()


if __name__ == "__main__":
    main()
