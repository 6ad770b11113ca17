"""From ranked actions to a plan: primitive waypoints, collision-checked approach, ruckig timing.

For each action, best first: the gripper is placed kinematically at samples along the approach
(start pose -> `clearance` before contact) and must touch nothing; at samples over the first
part of the stroke it must touch no part other than the target (the target is what it pushes
or pulls). The first action that passes is timed with ruckig; the others are kept with their
reason. A failure to plan is a result with a status, not an exception.
"""

import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from eqv_planner.sim.primitives import PrimitiveConfig, primitive_waypoints
from eqv_planner.sim.rollout import gripper_contacts, nearest_part
from eqv_planner.sim.scene import Scene
from eqv_planner.sim.timing import TimedPath, time_polyline
from eqv_planner.types import Action, ObjectState

PLAN_STATUSES = ("ok", "no_feasible_proposal", "no_proposals")


@dataclass
class PlannerConfig:
    max_candidates: int = 100  # ranked actions tried before giving up (a check costs ~2 ms)
    approach_samples: int = 8  # kinematic collision checks along the approach
    clearance: float = 0.01  # [m] the approach is checked up to this far before contact
    stroke_fraction: float = 0.3  # share of the stroke checked against non-target parts
    stroke_samples: int = 3
    primitive: PrimitiveConfig = field(default_factory=PrimitiveConfig)

    def __post_init__(self) -> None:
        if self.max_candidates < 1 or self.approach_samples < 2 or self.stroke_samples < 1:
            raise ValueError("planner: max_candidates >= 1, approach_samples >= 2, stroke_samples >= 1")
        if not (0.0 <= self.stroke_fraction <= 1.0):
            raise ValueError(f"planner.stroke_fraction={self.stroke_fraction!r}: must be in [0, 1]")
        if not (0.0 <= self.clearance < self.primitive.start_offset):
            raise ValueError(f"planner.clearance={self.clearance!r}: must be in [0, start_offset)")


@dataclass
class Rejected:
    action: Action
    score: float
    reason: str


@dataclass
class PlanResult:
    status: str  # one of PLAN_STATUSES
    action: Action | None = None
    score: float = float("nan")
    path: TimedPath | None = None  # flight-frame joint trajectory (F = (R_WG, p_W) of the action)
    rejected: list = field(default_factory=list)
    planning_time: float = 0.0  # [s]

    @property
    def duration(self) -> float:
        return self.path.duration if self.path else 0.0

    def summary(self) -> dict:
        return {"status": self.status, "score": self.score, "duration": self.duration,
                "planning_time": self.planning_time,
                "action": None if self.action is None else {"p_W": self.action.p_W.tolist(),
                                                             "R_WG": self.action.R_WG.tolist(),
                                                             "primitive": self.action.primitive},
                "rejected": [{"score": r.score, "reason": r.reason, "p_W": r.action.p_W.tolist()} for r in self.rejected]}


def check_action(*, scene: Scene, state: ObjectState, action: Action, config: PlannerConfig) -> str:
    """'ok' or why the action cannot be executed from `state` (kinematic checks only)."""
    waypoints = primitive_waypoints(primitive=action.primitive, config=config.primitive)
    X_WF = RigidTransform(RotationMatrix(action.R_WG), action.p_W)
    scene.reset(state=state, X_WF=X_WF, q_gripper=waypoints.start)
    distance, body = nearest_part(scene, action.p_W)
    if distance > 0.01 or body is None:
        return "point_not_on_object"
    target = scene.part_by_body[body]
    start, contact = waypoints.q[0], waypoints.q[1]
    approach_len = contact[2] - start[2]
    stop = max(0.0, 1.0 - config.clearance / approach_len) if approach_len > 0 else 1.0
    for s in np.linspace(0.0, stop, config.approach_samples):
        scene.set_gripper_positions(q_gripper=start + s * (contact - start))
        if gripper_contacts(scene):
            return "approach_in_collision" if s > 0 else "start_pose_in_collision"
    before, end = waypoints.q[-2], waypoints.q[-1]
    for s in np.linspace(0.0, config.stroke_fraction, config.stroke_samples + 1)[1:]:
        scene.set_gripper_positions(q_gripper=before + s * (end - before))
        if gripper_contacts(scene) - {target}:
            return "stroke_hits_another_part"
    return "ok"


def plan(*, scene: Scene, state: ObjectState, ranked: list, config: PlannerConfig | None = None) -> PlanResult:
    """ranked: policy.RankedAction (or (Action, score) pairs), best first."""
    config = config or PlannerConfig()
    t0 = time.perf_counter()
    if not ranked:
        return PlanResult(status="no_proposals", planning_time=time.perf_counter() - t0)
    rejected = []
    for item in ranked[: config.max_candidates]:
        action, score = (item.action, item.score) if hasattr(item, "action") else item
        reason = check_action(scene=scene, state=state, action=action, config=config)
        if reason != "ok":
            rejected.append(Rejected(action=action, score=score, reason=reason))
            continue
        waypoints = primitive_waypoints(primitive=action.primitive, config=config.primitive)
        path = time_polyline(waypoints=waypoints.q, limits=config.primitive.limits)
        return PlanResult(status="ok", action=action, score=score, path=path, rejected=rejected,
                          planning_time=time.perf_counter() - t0)
    return PlanResult(status="no_feasible_proposal", rejected=rejected, planning_time=time.perf_counter() - t0)
