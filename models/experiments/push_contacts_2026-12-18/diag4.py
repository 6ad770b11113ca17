"""What the pushes' unexpected contacts and no-motion episodes are (a diagnostic; labels read,
never used by the policy). Usage: diag4.py TASK EPISODES OUT.jsonl [SEED]

The evaluation's draws on split `train`, seed 2 by default (diag2's), z, the shipped settings
(kind prior 0.125, gate 50, the clearance check). Per episode: the outcome, the executed push's
contacts (which gripper body met which link, and the strict rule's complaints), the target
joint's motion and the touched point's, and the top point's kind and the joint state of its part
(its share of the range: how far open it was)."""
import json
import sys

from eqv_planner.clearance import ClearanceConfig
from eqv_planner.evaluate import TASKS, decided_episodes, episode_outcome, task_specs
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.observation import PART_KINDS
from eqv_planner.policy import Policy
from eqv_planner.rollout import execute

CKPT = "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"


def main():
    task, episodes, out_path = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    seed = int(sys.argv[4]) if len(sys.argv) > 4 else 2
    policy = Policy.from_checkpoint(CKPT)
    primitive, kind = TASKS[task]
    prior = KindPrior(part_kind=kind, power=0.125, min_points=50)
    with open(out_path, "w") as fh:
        for d in decided_episodes(policy=policy, specs=task_specs(task=task, split="train"), setting="z", task=task,
                                  episodes=episodes, seed=seed, clearance=ClearanceConfig(), kind_prior=prior):
            if d.ranked is None:
                continue
            ep, obs, best = d.episode, d.episode.observed.observation, d.ranked[0]
            o = execute(scene=ep.scene, action=best.action, state=ep.state)
            part = ep.scene.object_model.parts[o.target_part_id] if o.target_part_id is not None else None
            opening = None
            if part is not None and part.movable and part.upper > part.lower:
                opening = (ep.state.q.get(part.joint_name, part.lower) - part.lower) / (part.upper - part.lower)
            c = o.contacts
            rec = {"task": task, "seed": seed, "i": ep.index,
                   "reason": episode_outcome(best=best, outcome=o, kind=kind),
                   "top_kind": PART_KINDS[int(obs.part_kind[best.point_index])], "target_kind": o.target_kind,
                   "opening": opening, "dq": o.dq, "cos": o.motion_cos,
                   "approach_cos": float(-best.action.R_WG[:, 2] @ obs.n_W[best.point_index]),
                   "pairs": [] if c is None else [list(p) for p in c.pairs],
                   "unexpected": [] if c is None else c.unexpected}
            fh.write(json.dumps(rec) + "\n")
            fh.flush()


if __name__ == "__main__":
    main()
