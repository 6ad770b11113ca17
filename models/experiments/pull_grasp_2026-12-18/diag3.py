"""Why pulls at a handle fail (a diagnostic; labels read, never used by the policy).
Usage: diag3.py TASK EPISODES OUT.jsonl [SEED]

The evaluation's draws on split `train`, seed 2 by default (as diag2's `after_*` records), z,
the shipped settings (kind prior 0.125, gate 50, handle power 1, the clearance check). Every
episode is recorded, with `at_handle` (learning.part_kind.handle_points at the top point; the
first version recorded only those, `seen_*.jsonl`, without `grasp`): the
executed action's outcome and contacts, how its hand sits on the handle (|y_G . bar axis|: the
fingers close across a bar at 0; -z_G . front normal: 1 when the approach is square to the
front), and the same for the 8 best-ranked and 8 random other proposals at that point, each
executed from the same state (an oracle: which proposals would have worked), and the grasp
check's verdict on each (`grasp`: margin -> blocked, clearance.grasp_blocked).
"""
import json
import sys

import numpy as np
from pydrake.math import RigidTransform

from eqv_planner.clearance import ClearanceConfig, grasp_blocked
from eqv_planner.evaluate import TASKS, decided_episodes, episode_outcome, task_specs
from eqv_planner.learning.part_kind import KindPrior, handle_points
from eqv_planner.observation import PART_KINDS
from eqv_planner.policy import Policy
from eqv_planner.primitives import PrimitiveConfig, primitive_waypoints
from eqv_planner.rollout import execute

CKPT = "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"
MARGINS = (0.0, 0.0025, 0.005)
BAR_AXIS_P = {"bar_h": np.array([0.0, 1.0, 0.0]), "bar_v": np.array([0.0, 0.0, 1.0])}


def geometry(scene, state, part_id, start_q):
    """Front normal and bar axis (None for knobs and meshes) of the part, in W, at `state`."""
    scene.reset(state=state, X_WF=RigidTransform(), q_gripper=start_q)
    part = scene.object_model.parts[part_id]
    R_WP = scene.X_WB(part.link_name).rotation().matrix()
    axis = BAR_AXIS_P.get(part.handle)
    return R_WP @ np.array([1.0, 0.0, 0.0]), (None if axis is None else R_WP @ axis), part.handle


def top_point_trials(ranked, *, seed, index):
    """The proposals tried at the top point: the 8 best-ranked (the executed one first) and up
    to 8 random others of the rest (features.py replays this choice)."""
    same = [r for r in ranked if r.point_index == ranked[0].point_index]
    rng = np.random.default_rng([seed, index, 7])
    others = [same[j] for j in 8 + rng.choice(len(same) - 8, size=min(8, len(same) - 8), replace=False)]
    return same[:8], others


def trial(ep, ranked, kind, n_W, bar_W, cloud_W):
    flags = {str(m): bool(grasp_blocked(p_W=cloud_W, point_W=ranked.action.p_W, R_WG=ranked.action.R_WG[None],
                                        primitive=ranked.action.primitive, margin=m)[0]) for m in MARGINS}
    outcome = execute(scene=ep.scene, action=ranked.action, state=ep.state)
    R = ranked.action.R_WG
    c = outcome.contacts
    return {"reason": episode_outcome(best=ranked, outcome=outcome, kind=kind), "score": ranked.score,
            "clear": ranked.clear, "dq": outcome.dq, "cos": outcome.motion_cos,
            "square": float(-R[:, 2] @ n_W),
            "across": None if bar_W is None else float(abs(R[:, 1] @ bar_W)),
            "pairs": [] if c is None else [list(p) for p in c.pairs],
            "force": None if c is None else c.max_normal_force, "grasp": flags}


def main():
    task, episodes, out_path = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    seed = int(sys.argv[4]) if len(sys.argv) > 4 else 2
    policy = Policy.from_checkpoint(CKPT)
    primitive, kind = TASKS[task]
    prior = KindPrior(part_kind=kind, power=0.125, min_points=50, handle_power=1.0)
    start_q = primitive_waypoints(primitive=primitive, config=PrimitiveConfig()).start
    with open(out_path, "w") as fh:
        for d in decided_episodes(policy=policy, specs=task_specs(task=task, split="train"), setting="z", task=task,
                                  episodes=episodes, seed=seed, clearance=ClearanceConfig(), kind_prior=prior):
            if d.ranked is None:
                continue
            ep, obs, ranked = d.episode, d.episode.observed.observation, d.ranked
            k = ranked[0].point_index
            at_handle = bool(handle_points(obs.p_W, obs.n_W, obs.part_id)[k])
            part_id = int(obs.part_id[k])
            n_W, bar_W, handle = geometry(ep.scene, ep.state, part_id, start_q)
            best, others = top_point_trials(ranked, seed=seed, index=ep.index)
            rec = {"task": task, "seed": seed, "i": ep.index, "part_kind": PART_KINDS[int(obs.part_kind[k])],
                   "at_handle": at_handle,
                   "handle": handle, "n_obs": obs.n_W[k].tolist(),
                   "executed": trial(ep, ranked[0], kind, n_W, bar_W, obs.p_W),
                   "best8": [trial(ep, r, kind, n_W, bar_W, obs.p_W) for r in best[1:]],
                   "random8": [trial(ep, r, kind, n_W, bar_W, obs.p_W) for r in others]}
            fh.write(json.dumps(rec) + "\n")
            fh.flush()


if __name__ == "__main__":
    main()
