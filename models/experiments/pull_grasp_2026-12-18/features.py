"""The calibration records' trials again, without executing them: the same draws and decisions
as diag3.py (checked: each trial's recorded critic score), with the dense grasp measure
`grasp_hidden_share` of each trial (rule 2's candidate, not adopted, so kept here) at tolerances 0.005 and 0.01 m, and the number of
observed points inside the open fingers at the grasp pose. Usage: features.py TASK CALIB.jsonl OUT.jsonl"""
import json
import sys

import numpy as np

from eqv_planner.clearance import FINGER_BODIES, ClearanceConfig, SeenSurface, gripper_boxes_G, hand_samples_G
from eqv_planner.evaluate import TASKS, decided_episodes, task_specs
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.policy import Policy
from eqv_planner.primitives import PrimitiveConfig, check_primitive, primitive_waypoints

from diag3 import top_point_trials  # run as a script: its folder is on the path

CKPT = "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"
TOLERANCES = (0.005, 0.01)


def grasp_hidden_share(*, seen, point_W, R_WG, primitive, tolerance):
    """(K,) the fraction of a pull's open fingers at the grasp pose (the approach's end) that lies
    behind the seen surfaces by more than tolerance [m]."""
    check_primitive(primitive)
    grasp = primitive_waypoints(primitive=primitive, config=PrimitiveConfig()).q[1]
    s_F = hand_samples_G(float(grasp[6]), 4, FINGER_BODIES) + [0.0, 0.0, grasp[2]]
    p_W = np.einsum("kij,sj->ksi", np.asarray(R_WG, float), s_F) + np.asarray(point_W, float)
    return seen.hidden(p_W, tolerance=tolerance).mean(axis=1)


def inside_count(p_W, point_W, R_WG, grasp):
    p_F = (p_W - point_W) @ R_WG
    n = 0
    for R_GB, p_GB, half in gripper_boxes_G(float(grasp[6]), FINGER_BODIES):
        p_B = (p_F - (p_GB + [0.0, 0.0, grasp[2]])) @ R_GB
        n += int(np.all(np.abs(p_B) <= half, axis=1).sum())
    return n


def main():
    task, calib_path, out_path = sys.argv[1:4]
    calib = {r["i"]: r for r in map(json.loads, open(calib_path))}
    seed = next(iter(calib.values()))["seed"]
    policy = Policy.from_checkpoint(CKPT)
    primitive, kind = TASKS[task]
    prior = KindPrior(part_kind=kind, power=0.125, min_points=50, handle_power=1.0)
    grasp = primitive_waypoints(primitive=primitive, config=PrimitiveConfig()).q[1]
    with open(out_path, "w") as fh:
        for d in decided_episodes(policy=policy, specs=task_specs(task=task, split="train"), setting="z", task=task,
                                  episodes=max(calib) + 1, seed=seed, clearance=ClearanceConfig(), kind_prior=prior):
            if d.ranked is None:
                continue
            ep, obs, ranked = d.episode, d.episode.observed.observation, d.ranked
            k = ranked[0].point_index
            best, others = top_point_trials(ranked, seed=seed, index=ep.index)
            trials = [*best, *others]
            rec = calib[ep.index]
            recorded = [rec["executed"], *rec["best8"], *rec["random8"]]
            assert [round(t.score, 6) for t in trials] == [round(t["score"], 6) for t in recorded], ep.index
            seen = SeenSurface.from_observation(obs)
            R = np.stack([t.action.R_WG for t in trials])
            shares = {str(tol): grasp_hidden_share(seen=seen, point_W=obs.p_W[k], R_WG=R, primitive=primitive,
                                                   tolerance=tol).tolist() for tol in TOLERANCES}
            inside = [inside_count(obs.p_W, obs.p_W[k], t.action.R_WG, grasp) for t in trials]
            fh.write(json.dumps({"task": task, "seed": seed, "i": ep.index, "hidden": shares, "inside": inside}) + "\n")
            fh.flush()


if __name__ == "__main__":
    main()
