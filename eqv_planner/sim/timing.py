"""Jerk-limited time scaling of a waypoint polyline with ruckig (free version).

The free ruckig cannot pass through intermediate waypoints, and primitives have corners anyway,
so a polyline is timed as chained rest-to-rest segments. Phase synchronisation keeps every
segment on the straight line between its waypoints in joint space (time sync strays, see
drake-notes.md); for the gripper's re-based flight joints a straight joint-space line is a
straight tool-frame line.
"""


from dataclasses import dataclass

import numpy as np
import ruckig
from pydrake.trajectories import PiecewisePolynomial


@dataclass
class MotionLimits:
    """Per-joint limits, each an array of the joint count (or a scalar for all joints).

    Units follow the joints: m, m/s, m/s², m/s³ for prismatic; rad... for revolute.
    """

    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    max_jerk: np.ndarray

    def __post_init__(self) -> None:
        for name in ("max_velocity", "max_acceleration", "max_jerk"):
            value = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if not (np.all(np.isfinite(value)) and np.all(value > 0)):
                raise ValueError(f"limits.{name}={value.tolist()}: every entry must be finite and > 0")
            setattr(self, name, value)

    def for_dofs(self, dofs: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        out = []
        for name in ("max_velocity", "max_acceleration", "max_jerk"):
            value = getattr(self, name)
            if value.size == 1:
                value = np.full(dofs, value[0])
            elif value.size != dofs:
                raise ValueError(f"limits.{name} has {value.size} entries; the path has {dofs} joints")
            out.append(value)
        return tuple(out)


@dataclass(frozen=True)
class TimedPath:
    """A polyline timed segment by segment.

    segment_end_times: (S,) time at which each rest-to-rest segment arrives at its waypoint [s].
    """

    waypoints: np.ndarray  # (S+1, dofs)
    segment_end_times: np.ndarray  # (S,)
    _segments: tuple  # ruckig.Trajectory per segment (None for a zero-length segment)
    _segment_durations: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.segment_end_times[-1]) if len(self.segment_end_times) else 0.0

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, v, a) at time t, each (dofs,); clamped to the ends."""
        t = float(np.clip(t, 0.0, self.duration))
        k = int(np.searchsorted(self.segment_end_times, t, side="left"))
        k = min(k, len(self._segments) - 1)
        t0 = self.segment_end_times[k] - self._segment_durations[k]
        traj = self._segments[k]
        if traj is None:
            z = np.zeros(self.waypoints.shape[1])
            return self.waypoints[k + 1].copy(), z, z.copy()
        q, v, a = traj.at_time(t - t0)
        return np.asarray(q), np.asarray(v), np.asarray(a)

    def to_piecewise_polynomial(self, *, dt: float, row_order: np.ndarray | None = None) -> PiecewisePolynomial:
        """Cubic Hermite through (q, v) samples every dt (and at each segment end) for Drake.

        row_order: (dofs,) output row r is dof row_order[r] (e.g. Drake's actuator order).
        """
        times = np.sort(np.concatenate([np.arange(0.0, self.duration, dt), self.segment_end_times]))
        times = times[np.concatenate([[True], np.diff(times) > 1e-6])]  # segment ends hit the grid
        if times.size < 2:
            times = np.array([0.0, dt])
        qs, vs = (np.array(x).T for x in zip(*[self.sample(t)[:2] for t in times]))
        if row_order is not None:
            qs, vs = qs[row_order], vs[row_order]
        return PiecewisePolynomial.CubicHermite(times, qs, vs)


def time_polyline(*, waypoints: np.ndarray, limits: MotionLimits) -> TimedPath:
    """Time a polyline (S+1, dofs) as S rest-to-rest, phase-synchronised ruckig segments."""
    waypoints = np.asarray(waypoints, dtype=float)
    if waypoints.ndim != 2 or waypoints.shape[0] < 2:
        raise ValueError(f"waypoints has shape {waypoints.shape}; expected (S+1, dofs) with S >= 1")
    if not np.all(np.isfinite(waypoints)):
        raise ValueError("waypoints contain non-finite values")
    dofs = waypoints.shape[1]
    v_max, a_max, j_max = limits.for_dofs(dofs)
    otg = ruckig.Ruckig(dofs)
    segments, durations = [], []
    for q0, q1 in zip(waypoints[:-1], waypoints[1:]):
        if np.allclose(q0, q1, atol=1e-12, rtol=0):
            segments.append(None)
            durations.append(0.0)
            continue
        inp = ruckig.InputParameter(dofs)
        inp.current_position, inp.target_position = q0.tolist(), q1.tolist()
        inp.current_velocity = inp.target_velocity = [0.0] * dofs
        inp.current_acceleration = inp.target_acceleration = [0.0] * dofs
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = v_max.tolist(), a_max.tolist(), j_max.tolist()
        inp.synchronization = ruckig.Synchronization.Phase
        traj = ruckig.Trajectory(dofs)
        result = otg.calculate(inp, traj)
        if result not in (ruckig.Result.Working, ruckig.Result.Finished):
            raise RuntimeError(f"ruckig failed ({result}) for segment {q0.tolist()} -> {q1.tolist()}")
        segments.append(traj)
        durations.append(traj.duration)
    durations = np.asarray(durations)
    return TimedPath(
        waypoints=waypoints,
        segment_end_times=np.cumsum(durations),
        _segments=tuple(segments),
        _segment_durations=durations,
    )
