"""The flying gripper holds and moves in any orientation equally well (no gimbal-lock mode)."""

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from eqv_planner.sim.gripper import (
    FINGER_OPEN,
    flight_q_from_pose,
    pose_from_flight_q,
    rotation_from_rpy_xyz,
    rpy_xyz_from_rotation,
)
from eqv_planner.sim.primitives import PrimitiveConfig
from eqv_planner.sim.sampling import random_rotation
from eqv_planner.sim.timing import time_polyline
from eqv_planner.types import ObjectState


def test_rpy_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(100):
        a = rng.uniform([-np.pi, -1.4, -np.pi], [np.pi, 1.4, np.pi])
        np.testing.assert_allclose(rpy_xyz_from_rotation(rotation_from_rpy_xyz(a)), a, atol=1e-12)


def test_pose_joint_round_trip():
    rng = np.random.default_rng(1)
    X_WF = RigidTransform(RotationMatrix(random_rotation(rng)), rng.normal(size=3))
    X_WG = X_WF @ RigidTransform(RotationMatrix(rotation_from_rpy_xyz([0.1, -0.2, 0.3])), [0.01, 0.02, -0.03])
    q = flight_q_from_pose(X_WF=X_WF, X_WG=X_WG)
    assert np.allclose(pose_from_flight_q(X_WF=X_WF, q=q).GetAsMatrix4(), X_WG.GetAsMatrix4(), atol=1e-12)


def _tracking_errors(scene, R_WG, p_W, move_G):
    """Fly a 10 cm move along move_G (in G) at orientation R_WG, far from the object."""
    X_WF = RigidTransform(RotationMatrix(R_WG), p_W)
    start = np.array([0, 0, 0, 0, 0, 0, FINGER_OPEN, FINGER_OPEN])
    goal = start.copy()
    goal[:3] = 0.1 * np.asarray(move_G)
    scene.reset(state=ObjectState(), X_WF=X_WF, q_gripper=start)
    path = time_polyline(waypoints=np.array([start, goal]), limits=PrimitiveConfig().limits)
    scene.set_gripper_trajectory(path.to_piecewise_polynomial(dt=0.005, row_order=scene.gripper_row_order))
    worst_p, worst_R = 0.0, 0.0
    scene.simulator.Initialize()
    for t in np.linspace(0.05, path.duration + 0.2, 12):
        scene.simulator.AdvanceTo(t)
        X_cmd = pose_from_flight_q(X_WF=X_WF, q=path.sample(t)[0][:6])
        X_act = scene.X_WG()
        worst_p = max(worst_p, np.linalg.norm(X_act.translation() - X_cmd.translation()))
        dR = X_cmd.rotation().inverse() @ X_act.rotation()
        worst_R = max(worst_R, abs(dR.ToAngleAxis().angle()))
    final = np.linalg.norm(scene.X_WG().translation() - (X_WF @ goal[:3]))
    return worst_p, worst_R, final


def test_any_orientation_tracks_equally_well(drawer_scene):
    rng = np.random.default_rng(2)
    # Random orientations plus those that lock a world-based x-y-z gimbal (pitch = ±90°).
    rotations = [random_rotation(rng) for _ in range(12)]
    rotations += [rotation_from_rpy_xyz([0.3, np.pi / 2, -0.4]), rotation_from_rpy_xyz([0.0, -np.pi / 2, 1.0])]
    errors = []
    for R in rotations:
        move = rng.normal(size=3)
        errors.append(_tracking_errors(drawer_scene, R, np.array([3.0, 0.0, 1.0]), move / np.linalg.norm(move)))
    errors = np.array(errors)
    assert errors[:, 0].max() < 2e-3, errors  # [m] during the move
    assert errors[:, 1].max() < np.deg2rad(0.5), errors  # [rad]
    assert errors[:, 2].max() < 1e-4, errors  # [m] at rest at the goal
    # "Equally well": the worst orientation is not much worse than the typical one.
    assert errors[:, 0].max() < 3 * np.median(errors[:, 0]) + 1e-4
