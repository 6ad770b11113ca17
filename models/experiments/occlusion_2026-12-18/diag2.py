"""After the adoption: what the remaining failures look like, on the training shapes (a
diagnostic; labels read, never used by the policy). Usage: diag2.py TASK EPISODES OUT.jsonl [SEED [POWER]]

The evaluation's draws on split `train` (seed 2 by default: neither the protocol's 0 nor the
calibration's 1), z, shipped settings with the clearance check as now adopted. Per episode: the
outcome; the executed hand's hidden share at its start pose and, for pushes, the largest share
along its approach (start -> contact, every 1 cm); where the top point is (part kind, at a handle).
"""
import json
import sys

import numpy as np

from eqv_planner.clearance import ClearanceConfig, SeenSurface, hand_samples_G
from eqv_planner.evaluate import TASKS, decided_episodes, episode_outcome, task_specs
from eqv_planner.learning.part_kind import KindPrior, handle_points
from eqv_planner.observation import PART_KINDS
from eqv_planner.policy import Policy
from eqv_planner.primitives import PrimitiveConfig, primitive_waypoints
from eqv_planner.rollout import execute

CKPT = "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"


def main():
    task, episodes, out_path = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    seed = int(sys.argv[4]) if len(sys.argv) > 4 else 2
    power = float(sys.argv[5]) if len(sys.argv) > 5 else 0.125  # the kind prior's
    policy = Policy.from_checkpoint(CKPT)
    primitive, kind = TASKS[task]
    prior = KindPrior(part_kind=kind, power=power, min_points=50, handle_power=1.0 if primitive == "pulling" else 0.0)
    clearance = ClearanceConfig()
    wp = primitive_waypoints(primitive=primitive, config=PrimitiveConfig())
    s_G = hand_samples_G(float(wp.q[0][6]))
    z_steps = np.arange(wp.q[0][2], wp.q[1][2] + 1e-9, 0.01)
    with open(out_path, "w") as fh:
        for d in decided_episodes(policy=policy, specs=task_specs(task=task, split="train"), setting="z", task=task,
                                  episodes=episodes, seed=seed, clearance=clearance, kind_prior=prior):
            if d.ranked is None:
                continue
            ep, obs, best = d.episode, d.episode.observed.observation, d.ranked[0]
            i = ep.index
            reason = episode_outcome(best=best, outcome=execute(scene=ep.scene, action=best.action, state=ep.state),
                                     kind=kind)
            seen = SeenSurface.from_observation(obs)
            R, p = best.action.R_WG, best.action.p_W
            share = [float(seen.hidden((s_G + [0, 0, z]) @ R.T + p, tolerance=clearance.hidden_tolerance).mean())
                     for z in z_steps]
            k = best.point_index
            handle = handle_points(obs.p_W, obs.n_W, obs.part_id)
            rec = {"task": task, "seed": seed, "power": power, "i": i, "ok": reason == "success", "reason": reason,
                   "hidden_start": share[0], "hidden_sweep_max": max(share),
                   "top_kind": PART_KINDS[int(obs.part_kind[k])], "top_at_handle": bool(handle[k]),
                   "handle_seen": int(handle[obs.part_kind == PART_KINDS.index(kind)].sum())}
            fh.write(json.dumps(rec) + "\n")
            fh.flush()


if __name__ == "__main__":
    main()
