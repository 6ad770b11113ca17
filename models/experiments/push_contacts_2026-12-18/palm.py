"""diag4's pushes again, without executing them (the same draws and decisions; the outcome is
read from diag4's record): how close the executed push's palm comes to the observed points along
its approach and stroke. Per station s along the motion (every 1 cm from the start, through
contact, to the stroke's end), the number of observed points inside the palm's collision box
grown by g in {0, 0.01} m. Usage: palm.py TASK DIAG4.jsonl OUT.jsonl"""
import json
import sys

import numpy as np

from eqv_planner.clearance import ClearanceConfig, gripper_boxes_G
from eqv_planner.evaluate import TASKS, decided_episodes, task_specs
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.policy import Policy
from eqv_planner.primitives import PrimitiveConfig, primitive_waypoints

CKPT = "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"
GROW = (0.0, 0.01)


def main():
    task, diag_path, out_path = sys.argv[1:4]
    diag = {r["i"]: r for r in map(json.loads, open(diag_path))}
    seed = next(iter(diag.values()))["seed"]
    policy = Policy.from_checkpoint(CKPT)
    primitive, kind = TASKS[task]
    prior = KindPrior(part_kind=kind, power=0.125, min_points=50)
    wp = primitive_waypoints(primitive=primitive, config=PrimitiveConfig())
    z0, z1 = wp.q[0][2], wp.q[-1][2]
    stations = np.arange(z0, z1 + 1e-9, 0.01)
    palm = [b for b in gripper_boxes_G(float(wp.q[0][6])) if b[2][1] > 0.05]  # the 20 cm wide palm
    assert len(palm) == 1
    R_GB, p_GB, half = palm[0]
    with open(out_path, "w") as fh:
        for d in decided_episodes(policy=policy, specs=task_specs(task=task, split="train"), setting="z", task=task,
                                  episodes=max(diag) + 1, seed=seed, clearance=ClearanceConfig(), kind_prior=prior):
            if d.ranked is None:
                continue
            ep, obs, best = d.episode, d.episode.observed.observation, d.ranked[0]
            p_F = (obs.p_W - best.action.p_W) @ best.action.R_WG
            counts = {}
            for g in GROW:
                counts[str(g)] = [int(np.all(np.abs((p_F - (p_GB + [0, 0, z])) @ R_GB) <= half + g, axis=1).sum())
                                  for z in stations]
            fh.write(json.dumps({"i": ep.index, "reason": diag[ep.index]["reason"], "stations": stations.tolist(),
                                 "palm_points": counts}) + "\n")
            fh.flush()


if __name__ == "__main__":
    main()
