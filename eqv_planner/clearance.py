"""Is a proposal's start pose (and a push's approach) free of the observed points?

A perception-only feasibility check: the gripper's collision boxes, placed where the primitive
puts them in the action's flight frame F (origin at the action point, axes of R_WG), against the
observed cloud. It needs no object model, so the policy can apply it wherever it acts (unlike
`planner.check_action`, which queries the scene's geometry).

Measured on the 1000 held-out clouds of random trials of train-category test shapes
(`models/experiments/clearance_2026-12-16/`), with the defaults: the start-pose boxes, grown by
5 mm because 2048 points leave gaps of about a centimetre, flag 91 % of the pulls that Drake
finds in collision at the start and none of the successful pulls; with a push's approach swept
too, 98 % of the pushes in collision at the start and 68 % of those with unexpected contact, at
3.6 % of the successful pushes. The defaults are the largest margins that flag at most 5 % of
either primitive's successful trials there. Pulls are not swept: their open fingers pass either
side of a handle, which the cloud cannot resolve (the sweep flagged 26 % of successful pulls).
"""

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from eqv_planner.primitives import PrimitiveConfig, check_primitive, primitive_waypoints


SWEEP_STEP = 0.01  # [m]


@dataclass(frozen=True)
class ClearanceConfig:
    margin: float = 0.005  # [m] the boxes grow by this: the sparse cloud has gaps between points
    sweep_pushes: bool = True  # also check a push's approach, start pose -> contact
    sweep_margin: float = 0.0  # [m] the same along the approach (3 mm already flags 8 % of good pushes)
    tip_tolerance: float = 0.02  # [m] the sweep ignores points less than this behind the action point's plane
    # Policy.decide: where no proposal at the top points is clear, the next points by affordance
    # are tried one at a time, up to this many points in all (1: the top point only).
    fallback_points: int = 10

    def __post_init__(self) -> None:
        for name in ("margin", "sweep_margin", "tip_tolerance"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    np.isfinite(value) and 0.0 <= value <= 0.05):
                raise ValueError(f"clearance.{name}={value!r}: must be a number in [0, 0.05] m")
        if not (isinstance(self.fallback_points, int) and not isinstance(self.fallback_points, bool)
                and 1 <= self.fallback_points <= 10_000):
            raise ValueError(f"clearance.fallback_points={self.fallback_points!r}: must be an integer in [1, 10000]")
        if not isinstance(self.sweep_pushes, bool):
            raise ValueError(f"clearance.sweep_pushes={self.sweep_pushes!r}: must be true or false")


@lru_cache(maxsize=8)
def gripper_boxes_G(finger_opening: float) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]:
    """The gripper's proximity boxes in G at this finger opening [m per finger], read from its
    SDFormat through Drake: (R_GB (3, 3), p_GB (3,), half extents (3,)) each."""
    from pydrake.geometry import Role
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    from eqv_planner.gripper import FINGER_JOINTS, TOOL_BODY, add_gripper, finalize_gripper

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    handles = add_gripper(plant=plant)
    plant.Finalize()
    finalize_gripper(plant=plant, handles=handles)
    context = plant.CreateDefaultContext()
    for name in FINGER_JOINTS:
        plant.GetJointByName(name, handles.instance).set_translation(context, finger_opening)
    inspector = scene_graph.model_inspector()
    frame_G = plant.GetBodyByName(TOOL_BODY, handles.instance).body_frame()
    boxes = []
    for name in handles.body_names:
        body = plant.GetBodyByName(name, handles.instance)
        X_GBody = plant.CalcRelativeTransform(context, frame_G, body.body_frame())
        for gid in inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(body.index()), Role.kProximity):
            obb = inspector.GetObbInGeometryFrame(gid)
            X_GB = X_GBody @ inspector.GetPoseInFrame(gid) @ obb.pose()
            box = (X_GB.rotation().matrix(), X_GB.translation(), np.array(obb.half_width()))
            for a in box:
                a.flags.writeable = False  # cached: shared by every caller
            boxes.append(box)
    return tuple(boxes)


def blocked(*, p_W: np.ndarray, point_W: np.ndarray, R_WG: np.ndarray, primitive: str,
            primitive_config: PrimitiveConfig | None = None, config: ClearanceConfig | None = None) -> np.ndarray:
    """(K,) bool: proposal k's gripper would start among observed points (or, for a push, meet
    them on its approach). p_W (N, 3) the cloud; point_W (3,) the action point; R_WG (K, 3, 3)."""
    check_primitive(primitive)
    primitive_config = primitive_config or PrimitiveConfig()
    config = config or ClearanceConfig()
    waypoints = primitive_waypoints(primitive=primitive, config=primitive_config)
    start, contact = waypoints.q[0], waypoints.q[1]  # rows [x y z rx ry rz finger_l finger_r] in F
    boxes = gripper_boxes_G(float(start[6]))
    d_W = np.asarray(p_W, float) - np.asarray(point_W, float)
    # Only points within the hand's reach of the action point can be inside a box (any R_WG).
    grown = max(config.margin, config.sweep_margin)
    reach = max(np.linalg.norm(p_GB) + np.linalg.norm(half + grown) for _, p_GB, half in boxes)
    reach += max(abs(start[2]), abs(contact[2]))
    d_W = d_W[np.einsum("nj,nj->n", d_W, d_W) <= reach * reach]
    p_F = np.einsum("nj,kji->kni", d_W, np.asarray(R_WG, float))
    # In F the hand keeps G's axes and moves along z_F only. The sweep places it every SWEEP_STEP
    # from start to contact; the boxes are longer than that along z, so together they cover it.
    z = [start[2]]
    if config.sweep_pushes and primitive.startswith("pushing"):
        z = np.linspace(start[2], contact[2], int(np.ceil(abs(contact[2] - start[2]) / SWEEP_STEP)) + 1)
    out = np.zeros(len(p_F), dtype=bool)
    for i, z_FG in enumerate(z):
        # Away from the start, the target surface itself is in reach: points less than
        # tip_tolerance behind the action point's plane (z_F = 0) are where the fingertips arrive.
        near = p_F[..., 2] < -config.tip_tolerance if i > 0 else True
        margin = config.sweep_margin if i > 0 else config.margin
        for R_GB, p_GB, half in boxes:
            p_B = (p_F - (p_GB + [0.0, 0.0, z_FG])) @ R_GB
            out |= np.any(np.all(np.abs(p_B) <= half + margin, axis=2) & near, axis=1)
    return out
