"""Follow-through: once a stroke has engaged its part, keep moving along the part's own motion.

Where2Act's primitive is one straight 5 cm stroke. A goal ("open the drawer 15 cm", "open the
door 60°") needs more: after the stroke, the hand goes on in short segments, each re-aimed from
the part's measured motion, with no model of the part (no joint axis, no range):

- the tracked point is the action's point on the part. Its measured displacement over the last
  segment (the first: over the stroke) and the part's measured rotation over it are the part's
  last increment of motion: a drawer's line, a door's arc;
- the next segment moves the tracked point one `segment` on along that motion (less where that
  would turn the part more than MAX_SEGMENT_TURN: a point near a hinge), the increment scaled to
  that length and aimed ahead by the turn it measured (the next chord of an arc turns as far
  again), and the hand keeps its pose relative to the part: a handle held in the
  fingers is not twisted out of them, and a pushing fingertip stays square to a door it closes.

The part's motion is what a robot's perception would track (in simulation it is read from the
plant); the hand is the PD-driven flight joints, compliant (3000 N/m, 400 N at most), so a grasp
absorbs the lag of one segment's prediction.

Each segment is timed by ruckig (rest to rest, the primitive's limits). The hand stops when the
caller's goal holds, the part stops (the tracked point moved less than `stall_fraction` of a
segment), the fingers have not touched the part for `lost_segments` segments, a contact force
passes `max_force`, the part is at the end of its range, or the travel or turn limits are
reached. Where the hand would turn more than REBASE from its flight frame F, F moves to the hand
first (Scene.rebase_flight_frame): the flight joints' Rx·Ry·Rz angles stay clear of gimbal lock
(|ry| = 90°) however far, and about whatever axis, the hand turns with a door.
"""

from dataclasses import dataclass
from typing import Callable

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

from eqv_planner.sim.gripper import flight_q_from_pose, pose_from_flight_q
from eqv_planner.sim.objects.types import PartInfo
from eqv_planner.sim.timing import MotionLimits, time_polyline
from eqv_planner.validation import is_real

STOPS = ("goal_reached", "part_at_limit", "part_stopped", "contact_lost", "force_limit", "max_travel", "max_turn")
MIN_TURN = np.deg2rad(0.5)  # [rad] a part that turned less than this over a segment moved straight
SEGMENT_HOLD = 0.05  # [s] at rest after each segment before the hand measures where it is
REBASE = np.deg2rad(45.0)  # [rad] the hand's commanded turn from F beyond which F moves to the hand
MAX_SEGMENT_TURN = np.deg2rad(15.0)  # [rad] the most a segment turns the hand


@dataclass
class FollowThroughConfig:
    segment: float = 0.02  # [m] how far each re-aimed move takes the tracked point
    # [m] of the tracked point's path after the stroke: a tall fridge's door handle, 0.75 m from
    # the hinge, travels 1.3 m to 100°.
    max_travel: float = 2.0
    # The hand turns with a door no further than this from the stroke's end (180: no limit; the
    # turn is measured as one rotation, at most a half turn).
    max_turn_deg: float = 180.0
    stall_fraction: float = 0.3  # a segment that moved the tracked point less than this share of `segment`: stopped
    max_force: float = 300.0  # [N] a contact force above this stops the hand (a jam, a part at its stop)
    # The fingers may leave the part for this many segments in a row before the hand stops: a
    # pushed drawer slides on ahead of the hand, which catches up with it.
    lost_segments: int = 3

    def __post_init__(self) -> None:
        checks = (("segment", 0.002, 0.1, "m"), ("max_travel", 0.0, 5.0, "m"), ("max_turn_deg", 0.0, 180.0, "degrees"),
                  ("stall_fraction", 0.0, 1.0, ""), ("max_force", 1.0, 1e4, "N"))
        for name, lo, hi, unit in checks:
            value = getattr(self, name)
            if not (is_real(value) and lo < value <= hi):
                raise ValueError(f"follow_through.{name}={value!r}: must be a number in ({lo}, {hi}] {unit}".rstrip())
        if not (isinstance(self.lost_segments, int) and 1 <= self.lost_segments <= 20):
            raise ValueError(f"follow_through.lost_segments={self.lost_segments!r}: must be an integer in [1, 20]")


@dataclass(frozen=True)
class FollowThroughSummary:
    """What the follow-through did: segments run, the tracked point's path length [m] and the
    part's turn [deg] after the stroke, the target joint's change during the stroke alone
    (dq_stroke, [m] or [rad]), and why it stopped (one of STOPS)."""

    segments: int
    travel: float
    turn_deg: float
    dq_stroke: float
    stop: str


def _scaled_rotation(R: np.ndarray, scale: float) -> np.ndarray:
    """(3, 3) the rotation about R's axis by `scale` times R's angle (Drake's angle-axis, which
    finds the axis near a half turn too)."""
    turn = RotationMatrix(R).ToAngleAxis()
    if turn.angle() < MIN_TURN:
        return np.eye(3)
    return RotationMatrix(AngleAxis(scale * turn.angle(), turn.axis())).matrix()


def follow(*, scene, target: PartInfo, p_B: np.ndarray, X_WB_start, q_cmd: np.ndarray, monitor,
           config: FollowThroughConfig, limits: MotionLimits, until: Callable[[dict], bool] | None,
           dq_stroke: float) -> FollowThroughSummary:
    """Run the follow-through from the simulator's current time, after a stroke that began with
    the part at X_WB_start and left the hand commanded at q_cmd (8,) in the flight frame F
    (joint-name order). p_B (3,): the tracked point, the action's point on the part, in B.
    monitor: the trial's contact monitor (target_checks, window_force). until(q): the caller's
    goal on the object's joint values (None: none)."""
    sim, X_WF = scene.simulator, scene.X_WF
    q_cmd = np.asarray(q_cmd, dtype=float).copy()
    X_WB_prev, X_WB = X_WB_start, scene.X_WB(target.link_name)
    X_BG = X_WB.inverse() @ pose_from_flight_q(X_WF=X_WF, q=q_cmd)  # the hand held where it is on the part
    R_WB0 = X_WB_start.rotation().matrix()
    travel, k, lost, stop = 0.0, 0, 0, "max_travel"
    while travel < config.max_travel:
        # The part's last increment, scaled to move the tracked point one segment on.
        p_prev, p_now = X_WB_prev @ p_B, X_WB @ p_B
        chord = p_now - p_prev
        length = float(np.linalg.norm(chord))
        R_inc = X_WB.rotation().matrix() @ X_WB_prev.rotation().matrix().T
        # A point near the hinge moves little for a large turn: the turn ahead is capped, so one
        # segment never takes the hand toward gimbal lock from a frame just re-based.
        scale = min(config.segment / max(length, 1e-9), MAX_SEGMENT_TURN / max(_angle(R_inc), 1e-9))
        R_ahead = _scaled_rotation(R_inc, scale)
        R_WB_next = R_ahead @ X_WB.rotation().matrix()
        if _angle(R_WB_next @ R_WB0.T) > np.deg2rad(config.max_turn_deg):
            stop = "max_turn"
            break
        # The next chord points (1 + scale)/2 increments further round than the last one.
        direction = _scaled_rotation(R_inc, (1.0 + scale) / 2.0) @ (chord / length)
        X_WB_next = RigidTransform(RotationMatrix(R_WB_next), p_now + scale * length * direction - R_WB_next @ p_B)
        X_WG_next = X_WB_next @ X_BG
        if _angle(X_WF.rotation().matrix().T @ X_WG_next.rotation().matrix()) > REBASE:
            X_WG_cmd = pose_from_flight_q(X_WF=X_WF, q=q_cmd)
            X_WF = RigidTransform(X_WG_cmd.rotation(), X_WF.translation())
            scene.rebase_flight_frame(X_WF=X_WF)
            q_cmd[:6] = flight_q_from_pose(X_WF=X_WF, X_WG=X_WG_cmd)
        q_next = q_cmd.copy()
        q_next[:6] = flight_q_from_pose(X_WF=X_WF, X_WG=X_WG_next)
        touches, monitor.window_force = monitor.target_checks, 0.0
        path = time_polyline(waypoints=np.stack([q_cmd, q_next]), limits=limits)
        traj = path.to_piecewise_polynomial(dt=scene.physics.time_step, row_order=scene.gripper_row_order)
        t0 = sim.get_context().get_time()
        traj.shiftRight(t0)
        scene.set_gripper_trajectory(traj)
        sim.AdvanceTo(t0 + path.duration + SEGMENT_HOLD)
        q_cmd, k = q_next, k + 1
        X_WB_prev, X_WB = X_WB, scene.X_WB(target.link_name)
        step = float(np.linalg.norm(X_WB @ p_B - p_now))
        travel += step
        lost = 0 if monitor.target_checks > touches else lost + 1
        stop = _stop_after_segment(scene=scene, target=target, step=step, lost=lost, force=monitor.window_force,
                                   config=config, until=until)
        if stop:
            break
    else:
        stop = "max_travel"
    turned = X_WB.rotation().matrix() @ R_WB0.T
    return FollowThroughSummary(segments=k, travel=travel, turn_deg=float(np.rad2deg(_angle(turned))),
                                dq_stroke=float(dq_stroke), stop=stop)


def _angle(R: np.ndarray) -> float:
    """The rotation angle of R [rad]."""
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def _stop_after_segment(*, scene, target: PartInfo, step: float, lost: int, force: float,
                        config: FollowThroughConfig, until) -> str:
    """Why the hand stops after a segment ("" to go on), checked in the order of STOPS."""
    q = scene.object_q()
    if until is not None and until(q):
        return "goal_reached"
    # A part at its limit also stalls (and may push the force past max_force): the limit is
    # named first, as the cause.
    opened = target.opened_by(q[target.joint_name])
    if opened <= 1e-3 or opened >= target.upper - target.lower - 1e-3:
        return "part_at_limit"
    if step < config.stall_fraction * config.segment:
        return "part_stopped"
    if lost >= config.lost_segments:
        return "contact_lost"
    if force > config.max_force:
        return "force_limit"
    return ""
