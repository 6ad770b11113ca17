import numpy as np
import pytest

from eqv_planner.sim.primitives import PrimitiveConfig, primitive_waypoints
from eqv_planner.sim.timing import MotionLimits, time_polyline
from eqv_planner.types import PRIMITIVES

LIMITS = MotionLimits(
    max_velocity=np.array([0.25] * 3 + [1.0] * 3 + [0.2] * 2),
    max_acceleration=np.array([2.0] * 3 + [8.0] * 3 + [2.0] * 2),
    max_jerk=np.array([40.0] * 3 + [100.0] * 3 + [40.0] * 2),
)


def _dense(path, dt=2e-4):
    t = np.arange(0.0, path.duration + dt, dt)
    q, v, a = (np.array(x) for x in zip(*[path.sample(ti) for ti in t]))
    return t, q, v, a


@pytest.mark.parametrize("seed", range(5))
def test_random_polyline_respects_limits_and_reaches_waypoints(seed):
    rng = np.random.default_rng(seed)
    waypoints = np.cumsum(rng.normal(scale=[0.1] * 3 + [0.3] * 3 + [0.01] * 2, size=(5, 8)), axis=0)
    path = time_polyline(waypoints=waypoints, limits=LIMITS)
    t, q, v, a = _dense(path)
    assert np.all(np.abs(v) <= LIMITS.max_velocity * (1 + 1e-6) + 1e-9)
    assert np.all(np.abs(a) <= LIMITS.max_acceleration * (1 + 1e-6) + 1e-9)
    jerk = np.diff(a, axis=0) / np.diff(t)[:, None]
    assert np.all(np.abs(jerk) <= LIMITS.max_jerk * (1 + 1e-3))
    for k, t_end in enumerate(path.segment_end_times):
        q_end, v_end, _ = path.sample(t_end)
        np.testing.assert_allclose(q_end, waypoints[k + 1], atol=1e-9)
        np.testing.assert_allclose(v_end, 0.0, atol=1e-9)


def test_segments_stay_on_the_straight_line():
    waypoints = np.array([[0, 0, 0, 0, 0, 0, 0, 0], [0.1, -0.05, 0.2, 0.3, -0.1, 0.2, 0.01, 0.02]], dtype=float)
    path = time_polyline(waypoints=waypoints, limits=LIMITS)
    _, q, _, _ = _dense(path)
    d = waypoints[1] - waypoints[0]
    s = (q - waypoints[0]) @ d / (d @ d)
    off_line = q - waypoints[0] - s[:, None] * d
    assert np.abs(off_line).max() < 1e-9
    assert np.all(np.diff(s) >= -1e-12)  # monotone along the line


def test_drake_trajectory_matches_ruckig_samples():
    wp = primitive_waypoints(primitive="pulling", config=PrimitiveConfig())
    path = time_polyline(waypoints=wp.q, limits=LIMITS)
    traj = path.to_piecewise_polynomial(dt=0.005)
    for t in np.linspace(0, path.duration, 37):
        np.testing.assert_allclose(traj.value(t).ravel(), path.sample(t)[0], atol=2e-6)
    order = np.array([7, 0, 1, 2, 3, 4, 5, 6])
    permuted = path.to_piecewise_polynomial(dt=0.005, row_order=order)
    np.testing.assert_allclose(permuted.value(0.3).ravel(), traj.value(0.3).ravel()[order])


@pytest.mark.parametrize("primitive", PRIMITIVES)
def test_primitive_waypoints(primitive):
    cfg = PrimitiveConfig()
    wp = primitive_waypoints(primitive=primitive, config=cfg)
    np.testing.assert_allclose(wp.start[:6], [0, 0, -cfg.start_offset, 0, 0, 0])
    pull = primitive.startswith("pulling")
    assert wp.labels == (("approach", "close_fingers", "stroke") if pull else ("approach", "stroke"))
    stroke = wp.q[-1, :3] - wp.q[-2, :3]
    assert np.isclose(np.linalg.norm(stroke), cfg.stroke)
    expected_axis = {"pushing": 2, "pulling": 2, "pushing-left": 0, "pulling-left": 0, "pushing-up": 1, "pulling-up": 1}
    assert np.argmax(np.abs(stroke)) == expected_axis[primitive]
    assert (stroke[2] < 0) if primitive == "pulling" else (stroke.sum() > 0)
    assert np.all(wp.q[:, 3:6] == 0)  # orientation fixed through a primitive
    assert np.all(wp.q[-1, 6:] == 0)  # fingers closed for the stroke


def test_bad_limits_and_waypoints_raise():
    with pytest.raises(ValueError, match="limits.max_jerk"):
        MotionLimits(max_velocity=1.0, max_acceleration=1.0, max_jerk=[1.0, -2.0])
    with pytest.raises(ValueError, match="non-finite"):
        time_polyline(waypoints=np.array([[0.0, np.nan], [1.0, 1.0]]), limits=LIMITS)
    with pytest.raises(ValueError, match="8 joints|entries"):
        time_polyline(waypoints=np.zeros((2, 3)) + [[0, 0, 0], [1, 1, 1]], limits=LIMITS)
    with pytest.raises(ValueError, match="primitive.stroke"):
        PrimitiveConfig(stroke=0.0)
    with pytest.raises(ValueError, match="action.primitive"):
        primitive_waypoints(primitive="poking", config=PrimitiveConfig())
