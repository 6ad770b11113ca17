"""Is a proposal's start pose (and a push's approach) free of the observed points?

A perception-only feasibility check: the gripper's collision boxes, placed where the primitive
puts them in the action's flight frame F (origin at the action point, axes of R_WG), against the
observed cloud. It needs no object model, so the policy can apply it wherever it acts (unlike
`planner.check_action`, which queries the scene's geometry).

The margins are calibrated on 1000 held-out clouds of random trials of train-category test
shapes: the start-pose boxes, grown by 5 mm because 2048 points leave gaps of about a
centimetre, flag 91 % of the pulls that Drake finds in collision at the start and none of the
successful pulls; with a push's approach swept too, 98 % of the pushes in collision at the start
and 68 % of those with unexpected contact, at 3.6 % of the successful pushes. The defaults are
the largest margins that flag at most 5 % of either primitive's successful trials there. Pulls
are not swept: their open fingers pass either side of a handle, which the cloud cannot resolve
(a sweep flags 26 % of successful pulls).

A cloud says nothing of what lies behind its surfaces, and most start-pose collisions that pass
the check above are there: the hand placed behind a door, a drawer or the carcass as the camera
saw them. So a proposal is also blocked where more than `hidden_limit` of its hand at the start
pose lies in that hidden space (`SeenSurface`): space the camera saw through is free, space
behind a seen surface is not known to be. On fresh episodes (seed 1, z, the shipped part-kind
settings) this raises push drawer from 49.0 to 64.5 % on training-category shapes and the 8 task
cells by 23 points in all, no cell more than 1 point lower; hence it is on by default
(`hidden_limit=None`: the observed points alone). docs/FINDINGS.md has the measurements.
"""

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from eqv_planner.sim.primitives import PrimitiveConfig, primitive_waypoints
from eqv_planner.types import check_primitive
from eqv_planner.validation import is_real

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
    # Blocked where more than this fraction of the hand at its start pose lies behind the seen
    # surfaces by more than hidden_tolerance (None: not checked; then `blocked` needs no `seen`).
    hidden_limit: float | None = 0.5
    hidden_tolerance: float = 0.01  # [m] depth noise and the surfaces' own thickness as seen

    def __post_init__(self) -> None:
        for name in ("margin", "sweep_margin", "tip_tolerance", "hidden_tolerance"):
            value = getattr(self, name)
            if not (is_real(value) and 0.0 <= value <= 0.05):
                raise ValueError(f"clearance.{name}={value!r}: must be a number in [0, 0.05] m")
        if not (isinstance(self.fallback_points, int) and not isinstance(self.fallback_points, bool)
                and 1 <= self.fallback_points <= 10_000):
            raise ValueError(f"clearance.fallback_points={self.fallback_points!r}: must be an integer in [1, 10000]")
        if not isinstance(self.sweep_pushes, bool):
            raise ValueError(f"clearance.sweep_pushes={self.sweep_pushes!r}: must be true or false")
        limit = self.hidden_limit
        if limit is not None and not (is_real(limit) and 0.0 <= limit < 1.0):
            raise ValueError(f"clearance.hidden_limit={limit!r}: must be a fraction in [0, 1) or None (not checked)")


@dataclass(frozen=True)
class SeenSurface:
    """What the camera saw of the object, as a coarse depth map: per image cell (about one
    cloud point's spacing in pixels), the nearest observed depth in it and its 8 neighbours, so
    that the gaps between the sampled points do not read as holes. Built from the cloud alone
    (points, their pixels, the camera), so it moves with the object and the camera."""

    R_CW: np.ndarray  # (3, 3)
    p_CW: np.ndarray  # (3,)
    focal: float  # [px]
    center_uv: tuple[float, float]  # [px] the principal point, as observation._back_project uses it
    shape: tuple[int, int]  # image rows, columns [px]
    cell: int  # [px]
    z_min: np.ndarray  # (rows / cell, columns / cell) [m]; inf where nothing was seen

    @classmethod
    def from_observation(cls, observation) -> "SeenSurface":
        from eqv_planner.perception.observation import CameraConfig

        meta = observation.meta.get("camera")
        if not meta:
            raise ValueError("observation.meta['camera'] is missing: the hidden-space check needs the camera's "
                             "intrinsics (observation.observe writes them)")
        info = CameraConfig(width=int(meta["width"]), height=int(meta["height"]),
                            fov_y_deg=float(meta["fov_y_deg"])).camera_info()
        X_CW = np.linalg.inv(np.asarray(observation.X_WC, float))
        z = (np.asarray(observation.p_W, float) @ X_CW[:3, :3].T + X_CW[:3, 3])[:, 2]
        vu = np.asarray(observation.pixel_vu, int)
        pixels = observation.meta.get("n_object_pixels") or len(z)
        cell = max(1, int(np.ceil(np.sqrt(pixels / len(z)))))
        rows, cols = -(-info.height() // cell), -(-info.width() // cell)
        z_min = np.full((rows + 2, cols + 2), np.inf)
        np.minimum.at(z_min, (vu[:, 0] // cell + 1, vu[:, 1] // cell + 1), z)
        grown = np.full((rows, cols), np.inf)
        for dv in (0, 1, 2):
            for du in (0, 1, 2):
                grown = np.minimum(grown, z_min[dv:dv + rows, du:du + cols])
        # _back_project: pixel u is the ray through u + 1/2 - center_x.
        return cls(R_CW=X_CW[:3, :3], p_CW=X_CW[:3, 3], focal=float(info.focal_y()),
                   center_uv=(info.center_x() - 0.5, info.center_y() - 0.5),
                   shape=(info.height(), info.width()), cell=cell, z_min=grown)

    def hidden(self, p_W: np.ndarray, *, tolerance: float) -> np.ndarray:
        """(...) bool: the points p_W (..., 3) lie in the image and farther from the camera than the
        nearest seen surface there by more than tolerance [m]."""
        p_C = np.asarray(p_W, float) @ self.R_CW.T + self.p_CW
        z = p_C[..., 2]
        ahead = z > 1e-6
        safe = np.where(ahead, z, 1.0)
        u = np.rint(p_C[..., 0] / safe * self.focal + self.center_uv[0]).astype(np.int64)
        v = np.rint(p_C[..., 1] / safe * self.focal + self.center_uv[1]).astype(np.int64)
        inside = ahead & (u >= 0) & (u < self.shape[1]) & (v >= 0) & (v < self.shape[0])
        seen = self.z_min[np.where(inside, v, 0) // self.cell, np.where(inside, u, 0) // self.cell]
        return inside & (z > seen + tolerance)


@lru_cache(maxsize=8)
def hand_samples_G(finger_opening: float, per_axis: int = 4) -> np.ndarray:
    """(S, 3) points filling the gripper's proximity boxes in G, per_axis^3 per box (corners
    included)."""
    g = np.linspace(-1.0, 1.0, per_axis)
    unit = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    out = np.concatenate([(unit * half) @ R_GB.T + p_GB
                          for R_GB, p_GB, half in gripper_boxes_G(finger_opening)])
    out.flags.writeable = False  # cached: shared by every caller
    return out


@lru_cache(maxsize=8)
def gripper_boxes_G(finger_opening: float) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]:
    """The gripper's proximity boxes in G at this finger opening [m per finger], read from its
    SDFormat through Drake: (R_GB (3, 3), p_GB (3,), half extents (3,)) each."""
    from pydrake.geometry import Role
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    from pydrake.systems.framework import DiagramBuilder

    from eqv_planner.sim.gripper import FINGER_JOINTS, TOOL_BODY, add_gripper, finalize_gripper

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


def hidden_share(*, seen: SeenSurface, point_W: np.ndarray, R_WG: np.ndarray, primitive: str,
                 primitive_config: PrimitiveConfig | None = None,
                 tolerance: float = ClearanceConfig.hidden_tolerance) -> np.ndarray:
    """(K,) the fraction of proposal k's hand at its start pose that lies behind the seen
    surfaces by more than tolerance [m]. point_W (3,) the action point; R_WG (K, 3, 3)."""
    start = primitive_waypoints(primitive=primitive, config=primitive_config or PrimitiveConfig()).q[0]
    s_F = hand_samples_G(float(start[6])) + [0.0, 0.0, start[2]]  # F keeps G's axes at the start
    p_W = np.einsum("kij,sj->ksi", np.asarray(R_WG, float), s_F) + np.asarray(point_W, float)
    return seen.hidden(p_W, tolerance=tolerance).mean(axis=1)


def blocked(*, p_W: np.ndarray, point_W: np.ndarray, R_WG: np.ndarray, primitive: str,
            primitive_config: PrimitiveConfig | None = None, config: ClearanceConfig | None = None,
            seen: SeenSurface | None = None) -> np.ndarray:
    """(K,) bool: proposal k's gripper would start among observed points (or, for a push, meet
    them on its approach), or (config.hidden_limit) with too much of it behind the seen surfaces.
    p_W (N, 3) the cloud; point_W (3,) the action point; R_WG (K, 3, 3); seen the cloud's
    SeenSurface (needed with hidden_limit)."""
    check_primitive(primitive)
    primitive_config = primitive_config or PrimitiveConfig()
    config = config or ClearanceConfig()
    if config.hidden_limit is not None and seen is None:
        raise ValueError(f"clearance.hidden_limit={config.hidden_limit}: needs seen=SeenSurface.from_observation(...)")
    waypoints = primitive_waypoints(primitive=primitive, config=primitive_config)
    start, contact = waypoints.q[0], waypoints.q[1]  # rows [x y z rx ry rz finger_l finger_r] in F
    boxes = gripper_boxes_G(float(start[6]))
    p_F = _points_in_F(p_W=p_W, point_W=point_W, R_WG=R_WG, boxes=boxes,
                       grown=max(config.margin, config.sweep_margin),
                       travel=max(abs(start[2]), abs(contact[2])))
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
        out |= _any_in_boxes(p_F, boxes, z_FG=z_FG, margin=margin, mask=near)
    # The hidden-space check only for the proposals still clear: a verdict needs one reason.
    R_WG = np.asarray(R_WG, float)
    if config.hidden_limit is not None and not out.all():
        out[~out] = hidden_share(seen=seen, point_W=point_W, R_WG=R_WG[~out], primitive=primitive,
                                 primitive_config=primitive_config,
                                 tolerance=config.hidden_tolerance) > config.hidden_limit
    return out


def _points_in_F(*, p_W, point_W, R_WG, boxes, grown: float, travel: float) -> np.ndarray:
    """(K, M, 3) the cloud's points within reach of the boxes (grown by `grown`, moved up to
    `travel` along z_F, any R_WG) in each proposal's flight frame F (origin at point_W, axes R_WG)."""
    d_W = np.asarray(p_W, float) - np.asarray(point_W, float)
    reach = max(np.linalg.norm(p_GB) + np.linalg.norm(half + grown) for _, p_GB, half in boxes) + travel
    d_W = d_W[np.einsum("nj,nj->n", d_W, d_W) <= reach * reach]
    return np.einsum("nj,kji->kni", d_W, np.asarray(R_WG, float))


def _any_in_boxes(p_F: np.ndarray, boxes, *, z_FG: float, margin: float, mask=True) -> np.ndarray:
    """(K,) bool: some point of p_F (K, M, 3) (where mask, (K, M) or True) lies inside a box
    grown by margin, with the hand at z_FG along z_F (it keeps G's axes in F)."""
    out = np.zeros(len(p_F), dtype=bool)
    for R_GB, p_GB, half in boxes:
        p_B = (p_F - (p_GB + [0.0, 0.0, z_FG])) @ R_GB
        out |= np.any(np.all(np.abs(p_B) <= half + margin, axis=2) & mask, axis=1)
    return out
