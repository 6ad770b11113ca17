"""Post hoc: are push door's no-motion episodes pushes on a door's edge? diag4's draws again
(the same decisions), for every executed push on a door: the angle between the approach and the
door's front normal (its link's x axis, where procedural doors face), |n . front| of the observed
normal at the point (near 0 on the door's thin edge faces), and |z_G . v| with v the unit
velocity of the point when the door turns about its hinge (near 0: the push cannot turn it).
Usage: edge.py DIAG4.jsonl"""
import json
import sys

import numpy as np
from pydrake.math import RigidTransform

from eqv_planner.clearance import ClearanceConfig
from eqv_planner.evaluate import decided_episodes, task_specs
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.policy import Policy
from eqv_planner.primitives import PrimitiveConfig, primitive_waypoints

diag = {r["i"]: r for r in map(json.loads, open(sys.argv[1]))}
policy = Policy.from_checkpoint("models/eqvafford_pushpull_z_part_kind/checkpoint.pt")
prior = KindPrior(part_kind="door", power=0.125, min_points=50)
start = primitive_waypoints(primitive="pushing", config=PrimitiveConfig()).start
for d in decided_episodes(policy=policy, specs=task_specs(task="push door", split="train"), setting="z",
                          task="push door", episodes=max(diag) + 1, seed=2, clearance=ClearanceConfig(), kind_prior=prior):
    if d.ranked is None:
        continue
    ep, obs, best = d.episode, d.episode.observed.observation, d.ranked[0]
    part_id = int(obs.part_id[best.point_index])
    part = ep.scene.object_model.parts[part_id]
    if part.kind != "door":
        continue
    ep.scene.reset(state=ep.state, X_WF=RigidTransform(), q_gripper=start)
    front = ep.scene.X_WB(part.link_name).rotation().matrix()[:, 0]
    n = obs.n_W[best.point_index]
    X_WO = ep.state.X_WO
    axis_W = X_WO.rotation().matrix() @ np.asarray(part.axis_O, float)
    v = np.cross(axis_W, best.action.p_W - X_WO @ np.asarray(part.p_OAxis, float))
    v = v / np.linalg.norm(v)
    print(json.dumps({"i": ep.index, "reason": diag[ep.index]["reason"],
                      "n_dot_front": round(float(abs(n @ front)), 3),
                      "approach_dot_front": round(float(abs(best.action.R_WG[:, 2] @ front)), 3),
                      "approach_dot_swing": round(float(abs(best.action.R_WG[:, 2] @ v)), 3)}))
