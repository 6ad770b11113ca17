"""Execute one action in a Scene and label it: the one rollout path for collection, evaluation
and scenario runs.

Where2Act's success rule, on our gripper: the trial is valid (point on the object, start pose
collision-free, no unexpected contact for strict pushes, finite simulation); it succeeds when the
touched part's joint moved by more than `success_dq` (m or rad) or by `success_range_fraction`
of its range, and, for directed primitives, the touched point moved with cosine >
`direction_cos` to the stroke direction.
"""


import functools
import time
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import EventStatus

from eqv_planner.sim.follow_through import FollowThroughConfig, FollowThroughSummary, follow
from eqv_planner.sim.objects.types import PartInfo
from eqv_planner.sim.primitives import PrimitiveConfig, primitive_waypoints
from eqv_planner.sim.scene import Scene
from eqv_planner.sim.timing import time_polyline
from eqv_planner.types import DIRECTED, Action, ObjectState

REASONS = (
    "ok",
    "point_not_on_object",
    "start_pose_in_collision",
    "unexpected_contact",
    "non_finite_state",
    "simulation_failed",
)


@dataclass
class RolloutConfig:
    primitive: PrimitiveConfig = field(default_factory=PrimitiveConfig)
    on_surface_tolerance: float = 0.01  # [m] a point farther from every part is not on the object
    far_distance: float = 0.25  # [m] a point this far away is a caller's bug (wrong frame?): raise
    success_dq: float = 0.01  # [m] or [rad]
    success_range_fraction: float = 0.5
    direction_cos: float = 0.5
    strict_push: bool = True  # pushes: palm contact or finger contact with another part invalidates
    # Label only once the object is at rest (Where2Act waits 2000 steps): after the primitive's
    # settle time, simulate on in 50 ms chunks while any object joint moves faster than this...
    # Contacts are read every this many seconds of simulation (rounded to whole steps, at least
    # every step): reading them costs ~45 µs a step in Python, a quarter of a trial at every step.
    contact_check_period: float = 0.01  # [s]
    rest_speed: float = 1e-3  # [m/s] or [rad/s]
    max_extra_settle: float = 1.0  # [s] ...but no longer than this

    def __post_init__(self) -> None:
        positive = (
            "on_surface_tolerance",
            "far_distance",
            "success_dq",
            "success_range_fraction",
            "rest_speed",
            "contact_check_period",
        )
        for name in positive:
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"rollout.{name}={value!r}: must be finite and > 0")
        if self.far_distance <= self.on_surface_tolerance:
            raise ValueError(
                f"rollout.far_distance={self.far_distance!r} must exceed on_surface_tolerance={self.on_surface_tolerance!r}"
            )
        if not (np.isfinite(self.max_extra_settle) and 0.0 <= self.max_extra_settle <= 10.0):
            raise ValueError(f"rollout.max_extra_settle={self.max_extra_settle!r}: must be in [0, 10] s")
        if not (-1.0 <= self.direction_cos < 1.0):
            raise ValueError(f"rollout.direction_cos={self.direction_cos!r}: must be in [-1, 1)")


@dataclass
class ContactSummary:
    """Gripper-object contact seen during the simulated part of the trial."""

    pairs: list[tuple[str, str]]  # (gripper body, object link), each once
    first_contact_time: float | None  # [s]
    target_contact: bool  # a finger touched the target part
    unexpected: list[str]  # why the contact broke the strict-push rule, if it did
    max_normal_force: float  # [N]


@dataclass
class Outcome:
    """The label of one trial. Invalid trials are kept (with their reason), never dropped."""

    valid: bool
    reason: str  # one of REASONS
    success: bool
    primitive: str
    target_part_id: int | None  # None when the point is not on the object
    target_link: str | None
    target_joint: str | None  # None for the carcass
    target_kind: str | None  # door / drawer / fixed
    distance_to_surface: float  # [m] from p_W to the nearest object geometry
    dq: float  # change of the target joint [m] or [rad]; 0 for the carcass
    dq_all: dict[str, float]
    # cosine(touched point motion, stroke direction), over the stroke alone where a follow-through
    # ran (point_displacement_W covers the whole trial); None if undefined
    motion_cos: float | None
    point_displacement_W: list[float]  # [m]
    contacts: ContactSummary | None
    sim_time: float  # [s] simulated
    wall_time: float  # [s]
    follow_through: FollowThroughSummary | None = None  # where execute ran one (the stroke engaged its part)

    def to_dict(self) -> dict:
        return asdict(self)


class _ContactMonitor:
    """Called after every simulator step; records gripper-object contact pairs."""

    def __init__(self, scene: Scene, target_part: int | None, every: int) -> None:
        self.scene, self.target_part, self.every, self.calls = scene, target_part, every, 0
        self.pairs: set[tuple[int, int]] = set()
        self.first_time: float | None = None
        self.max_force = 0.0
        # For the follow-through: checks that found a finger on the target, and the largest force
        # since the follow-through last set window_force to 0.
        self.target_checks, self.window_force = 0, 0.0
        self.port = scene.plant.get_contact_results_output_port()

    def __call__(self, root_context):
        self.calls += 1
        if self.calls % self.every:
            return EventStatus.Succeeded()
        results = self.port.Eval(self.scene.plant_context)
        gripper, parts = self.scene.gripper_bodies, self.scene.part_by_body
        on_target = False
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            a, b = int(info.bodyA_index()), int(info.bodyB_index())
            if a in parts and b in gripper:
                a, b = b, a
            if a in gripper and b in parts:
                self.pairs.add((a, b))
                if self.first_time is None:
                    self.first_time = root_context.get_time()
                force = float(np.linalg.norm(info.contact_force()))
                self.max_force, self.window_force = max(self.max_force, force), max(self.window_force, force)
                on_target |= parts[b] == self.target_part and gripper[a] != "hand"
        self.target_checks += on_target
        return EventStatus.Succeeded()

    def summary(self) -> ContactSummary:
        sc = self.scene
        names = sorted(
            (sc.gripper_bodies[g], sc.object_model.parts[sc.part_by_body[o]].link_name) for g, o in self.pairs
        )
        unexpected = []
        for g, o in self.pairs:
            gname = sc.gripper_bodies[g]
            oname = sc.object_model.parts[sc.part_by_body[o]].link_name
            if gname == "hand":
                unexpected.append(f"palm touched {oname}")
            elif sc.part_by_body[o] != self.target_part:
                unexpected.append(f"{gname} touched non-target {oname}")
        target = any(sc.part_by_body[o] == self.target_part and sc.gripper_bodies[g] != "hand" for g, o in self.pairs)
        return ContactSummary(
            pairs=names,
            first_contact_time=self.first_time,
            target_contact=target,
            unexpected=sorted(unexpected),
            max_normal_force=self.max_force,
        )


def nearest_part(scene: Scene, p_W: np.ndarray) -> tuple[float, int | None]:
    """Distance from p_W to the nearest object geometry and that geometry's body index."""
    query = scene.scene_graph.get_query_output_port().Eval(scene.sg_context)
    inspector = query.inspector()
    best, body = np.inf, None
    for d in query.ComputeSignedDistanceToPoint(p_W, threshold=np.inf):
        b = scene.plant.GetBodyFromFrameId(inspector.GetFrameId(d.id_G))
        if b is None or int(b.index()) not in scene.part_by_body:
            continue
        if abs(d.distance) < best:
            best, body = abs(d.distance), int(b.index())
    return best, body


def gripper_contacts(scene: Scene) -> set[int]:
    """Part ids the gripper's geometry penetrates at the current kinematic state."""
    query = scene.scene_graph.get_query_output_port().Eval(scene.sg_context)
    inspector = query.inspector()
    touched = set()
    for pair in query.ComputePointPairPenetration():
        bodies = [int(scene.plant.GetBodyFromFrameId(inspector.GetFrameId(g)).index()) for g in (pair.id_A, pair.id_B)]
        if any(b in scene.gripper_bodies for b in bodies):
            touched |= {scene.part_by_body[b] for b in bodies if b in scene.part_by_body}
    return touched


def execute(
    *,
    scene: Scene,
    action: Action,
    state: ObjectState | None = None,
    config: RolloutConfig | None = None,
    recorder=None,
    follow_through: FollowThroughConfig | None = None,
    until: Callable[[dict], bool] | None = None,
    follow_if: Callable[[PartInfo, float], bool] | None = None,
) -> Outcome:
    """Reset the scene to `state`, run `action`, label the result.

    recorder: an `eqv_planner.viz.recording.Recorder` sampling body poses for playback (None:
    nothing is added to the simulation loop). follow_through: where the stroke engaged its part
    (it moved as the success rule asks), go on along the part's motion (sim.follow_through) until
    until(q) holds for the object's joint values q, or another of its stops, where follow_if(part,
    dq) holds for the part and its joint's change over the stroke (None: any engaged part; a goal
    run carries on only with a part of its goal's kind, moved the goal's way); None (the benchmark's
    protocol): Where2Act's single stroke, simulated exactly as without the option. The label's dq
    and contacts cover the whole trial; the direction rule (motion_cos) reads the stroke's motion
    (a follow-through goes along the part's own path, which turns away from the stroke's direction
    as a door swings open) and the strict-push rule the stroke's contacts."""
    t_wall = time.perf_counter()
    config = config or RolloutConfig()
    state = state or ObjectState()
    # The flight frame F: origin at p, axes of R_WG, so the primitive is axis-aligned in F.
    X_WF = RigidTransform(RotationMatrix(action.R_WG), action.p_W)
    waypoints = primitive_waypoints(primitive=action.primitive, config=config.primitive)
    scene.reset(state=state, X_WF=X_WF, q_gripper=waypoints.start)

    distance, body = nearest_part(scene, action.p_W)
    if distance > config.far_distance:
        raise ValueError(
            f"action.p_W={action.p_W.tolist()} is {distance:.3f} m from the object "
            f"(more than far_distance={config.far_distance} m); is the point in the world frame?"
        )
    q_before = scene.object_q()
    label = functools.partial(_outcome, action=action, distance=distance, q_before=q_before, t_wall=t_wall)
    if distance > config.on_surface_tolerance:
        return label(part=None, valid=False, reason="point_not_on_object")
    target = scene.object_model.parts[scene.part_by_body[body]]
    if gripper_contacts(scene):
        return label(part=target, valid=False, reason="start_pose_in_collision")

    X_WP0 = scene.X_WB(target.link_name)
    p_P = X_WP0.inverse() @ action.p_W
    path = time_polyline(waypoints=waypoints.q, limits=config.primitive.limits)
    scene.set_gripper_trajectory(path.to_piecewise_polynomial(dt=scene.physics.time_step,
                                                              row_order=scene.gripper_row_order))
    stroke = {}  # what the stroke left where a follow-through may run: its contacts, its cosine and the summary
    after_stroke = None if follow_through is None else functools.partial(
        _follow_if_engaged, stroke=stroke, scene=scene, target=target, p_P=p_P, X_WP0=X_WP0, action=action,
        q_before=q_before, q_cmd=waypoints.q[-1], config=config, follow_through=follow_through, until=until,
        follow_if=follow_if)
    monitor, t_end, ok = _simulate(scene=scene, duration=path.duration, target=target, config=config,
                                   recorder=recorder, after_stroke=after_stroke)
    follow_summary = stroke.get("follow_through")
    label = functools.partial(label, follow_through=follow_summary)
    if not ok:  # solver failure: a label, not a crash
        return label(part=target, valid=False, reason="simulation_failed", contacts=None, sim_time=t_end)

    x = scene.plant.GetPositionsAndVelocities(scene.plant_context)
    contacts = monitor.summary()
    stroke.setdefault("contacts", contacts)
    if not np.all(np.isfinite(x)):
        return label(part=target, valid=False, reason="non_finite_state", contacts=contacts, sim_time=t_end)

    dq_all, cos, disp = _motion(scene=scene, target=target, p_P=p_P, action=action, q_before=q_before)
    cos = stroke.get("cos", cos)  # the stroke's, where a follow-through ran
    moved = dict(dq_all=dq_all, cos=cos, disp=disp, contacts=contacts, sim_time=t_end)

    strict_violation = (config.strict_push and action.primitive.startswith("pushing")
                        and stroke["contacts"].unexpected)
    if strict_violation:
        return label(part=target, valid=False, reason="unexpected_contact", **moved)
    dq = dq_all.get(target.joint_name, 0.0) if target.movable else 0.0
    return label(part=target, valid=True, reason="ok", success=_succeeded(target=target, dq=dq, cos=cos,
                                                                          action=action, config=config),
                 dq=dq, **moved)


def _follow_if_engaged(monitor: _ContactMonitor, *, stroke: dict, scene: Scene, target: PartInfo, p_P: np.ndarray,
                       X_WP0: RigidTransform, action: Action, q_before: dict, q_cmd: np.ndarray,
                       config: RolloutConfig, follow_through: FollowThroughConfig, until, follow_if) -> None:
    """At the stroke's end: keep its contacts in `stroke` and, where the stroke engaged its part (it
    moved as the success rule asks) and follow_if(part, dq) holds (None: always), follow through;
    its summary goes in `stroke` too."""
    stroke["contacts"] = monitor.summary()
    dq_all, cos, _ = _motion(scene=scene, target=target, p_P=p_P, action=action, q_before=q_before)
    dq = dq_all.get(target.joint_name, 0.0) if target.movable else 0.0
    engaged = _succeeded(target=target, dq=dq, cos=cos, action=action, config=config)
    if not engaged or (follow_if is not None and not follow_if(target, dq)):
        return  # the trial goes on as a single stroke
    stroke["cos"] = cos
    stroke["follow_through"] = follow(
        scene=scene, target=target, p_B=p_P, X_WB_start=X_WP0, q_cmd=q_cmd, monitor=monitor, config=follow_through,
        limits=config.primitive.limits, until=until, dq_stroke=dq)


def _motion(*, scene: Scene, target: PartInfo, p_P: np.ndarray, action: Action,
            q_before: dict) -> tuple[dict, float | None, np.ndarray]:
    """What the trial has moved so far: every joint's change, the cosine of the touched point's
    displacement (p_P on the target part) to the stroke direction (None where it barely moved),
    and that displacement (3,) in W."""
    q_after = scene.object_q()
    disp = scene.X_WB(target.link_name) @ p_P - action.p_W
    norm = float(np.linalg.norm(disp))
    cos = float(disp @ action.stroke_direction_W / norm) if norm > 1e-6 else None
    return {k: q_after[k] - q_before[k] for k in q_before}, cos, disp


def _simulate(*, scene: Scene, duration: float, target: PartInfo, config: RolloutConfig,
              recorder, after_stroke: Callable[[_ContactMonitor], None] | None) -> tuple[_ContactMonitor, float, bool]:
    """Run the scene's gripper trajectory (`duration` s), call after_stroke(monitor) where given
    (which may simulate on: a follow-through), settle, and keep going in 50 ms chunks while the
    object moves; (contact monitor, simulated time, whether the solver succeeded)."""
    every = max(1, int(round(config.contact_check_period / scene.physics.time_step)))
    monitor = _ContactMonitor(scene, target.part_id, every)
    sim = scene.simulator
    if recorder is None:
        sim.set_monitor(monitor)
    else:
        def record_and_monitor(root_context):
            recorder.on_step(root_context.get_time())
            return monitor(root_context)

        sim.set_monitor(record_and_monitor)
    try:
        sim.Initialize()
        t_end = duration + config.primitive.settle_time
        if after_stroke is not None:  # (an extra stop would shift the monitor's contact checks)
            sim.AdvanceTo(duration)
            after_stroke(monitor)
            t_end = sim.get_context().get_time() + config.primitive.settle_time
        sim.AdvanceTo(t_end)
        t_limit = t_end + config.max_extra_settle
        while t_end < t_limit - 1e-9 and scene.object_speed() > config.rest_speed:
            t_end = min(t_end + 0.05, t_limit)
            sim.AdvanceTo(t_end)
    except RuntimeError:
        sim.clear_monitor()
        return monitor, sim.get_context().get_time(), False
    sim.clear_monitor()
    return monitor, t_end, True


def _succeeded(*, target: PartInfo, dq: float, cos: float | None, action: Action, config: RolloutConfig) -> bool:
    """The success rule: the touched part's joint moved enough and, for directed primitives, the
    touched point moved along the stroke."""
    moved = False
    if target.movable:
        joint_range = target.upper - target.lower
        moved = abs(dq) > config.success_dq or (joint_range > 0 and abs(dq) / joint_range > config.success_range_fraction)
    directed_ok = action.primitive not in DIRECTED or (cos is not None and cos > config.direction_cos)
    return bool(moved and directed_ok)


def _outcome(*, action: Action, part: PartInfo | None, distance: float, q_before: dict, t_wall: float, valid: bool,
             reason: str, success: bool = False, dq: float = 0.0, dq_all: dict | None = None,
             cos: float | None = None, disp=None, contacts: ContactSummary | None = None,
             sim_time: float = 0.0, follow_through: FollowThroughSummary | None = None) -> Outcome:
    """The Outcome of a trial on `part` (None: the point is on no part)."""
    return Outcome(
        valid=valid,
        reason=reason,
        success=success,
        primitive=action.primitive,
        target_part_id=part.part_id if part else None,
        target_link=part.link_name if part else None,
        target_joint=part.joint_name if part else None,
        target_kind=part.kind if part else None,
        distance_to_surface=float(distance),
        dq=float(dq),
        dq_all=dq_all or {k: 0.0 for k in q_before},
        motion_cos=cos,
        point_displacement_W=list(map(float, disp)) if disp is not None else [0.0, 0.0, 0.0],
        contacts=contacts,
        sim_time=sim_time,
        wall_time=time.perf_counter() - t_wall,
        follow_through=follow_through,
    )
