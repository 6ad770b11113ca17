"""Actions and poses the simulation tests share: an action on a part's handle or front centre,
and a seeded random object pose."""

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from eqv_planner.apps.pipeline import rotation_from_approach
from eqv_planner.sim.part_geometry import body_pose, part_target
from eqv_planner.sim.sampling import random_rotation
from eqv_planner.types import Action


def handle_action(scene, state, link, primitive, at="handle", approach_O=(-1.0, 0.0, 0.0)) -> Action:
    """Action on a part's handle (or front centre), approach in the part's closed frame."""
    target = part_target(scene=scene, link_name=link, at=at)
    X_WB = body_pose(scene=scene, state=state, link_name=link)
    R_WPart = X_WB.rotation().matrix() @ target.X_OB_closed.rotation().matrix().T
    R = R_WPart @ rotation_from_approach(approach=np.array(approach_O), closing=target.closing_O)
    return Action(p_W=X_WB @ target.p_B, R_WG=R, primitive=primitive)


def random_pose(seed: int) -> RigidTransform:
    """X_WO: a uniform rotation and a translation in [-1, 1]^3 m, from `seed`."""
    rng = np.random.default_rng(seed)
    return RigidTransform(RotationMatrix(random_rotation(rng)), rng.uniform(-1.0, 1.0, 3))


def drawer_link(model):
    """The model's first drawer part."""
    return next(p for p in model.movable_parts if p.kind == "drawer")
