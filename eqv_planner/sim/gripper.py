"""The flying gripper: adding it to a plant, and tool pose X_WG <-> flight joint values.

Flight chain: world -> F (per-trial FixedOffsetFrame) -> x, y, z prismatic -> x, y, z revolute
-> hand (= tool frame G). The joints meet at G's origin, so p_FG = q_xyz and
R_FG = Rx(q_rx) Ry(q_ry) Rz(q_rz). Before each trial the scene sets R_WF to the commanded hand
orientation, which keeps the revolute angles near zero: no gimbal lock for any R_WG in SO(3);
a hand that turns far within a trial (a follow-through with a door) moves F with it
(Scene.rebase_flight_frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    ModelInstanceIndex,
    PdControllerGains,
    PrismaticJoint,
)

from eqv_planner.assets import gripper_sdf_path

FLIGHT_JOINTS = ("flight_x", "flight_y", "flight_z", "flight_rx", "flight_ry", "flight_rz")
FINGER_JOINTS = ("finger_left_joint", "finger_right_joint")
FINGER_OPEN = 0.04  # [m] per finger; the SDF's joint upper limit
TOOL_BODY = "hand"
# flight_x is added here (its parent is the per-trial frame F); same gains as flight_y/z in the SDF.
_FLIGHT_X_GAINS = PdControllerGains(p=3000.0, d=300.0)
_FLIGHT_X_EFFORT = 400.0


@dataclass(frozen=True)
class GripperHandles:
    """What the scene needs to drive the gripper.

    desired_index: joint name -> slot in the instance's desired-state vector (actuator order,
    which is not state order: flight_x is added after parsing, so it comes last).
    """

    instance: ModelInstanceIndex
    frame_F: FixedOffsetFrame
    desired_index: dict[str, int]
    num_actuated: int
    body_names: tuple[str, ...]


def add_gripper(*, plant: MultibodyPlant) -> GripperHandles:
    """Parse the gripper SDFormat into `plant` (before Finalize) and add the re-based flight joint."""
    (instance,) = Parser(plant).AddModels(str(gripper_sdf_path()))
    frame_F = plant.AddFrame(FixedOffsetFrame("gripper_flight_base", plant.world_frame(), RigidTransform()))
    joint_x = plant.AddJoint(
        PrismaticJoint(
            "flight_x",
            frame_F,
            plant.GetBodyByName("slider_x", instance).body_frame(),
            [1.0, 0.0, 0.0],
        )
    )
    actuator = plant.AddJointActuator("flight_x", joint_x, _FLIGHT_X_EFFORT)
    actuator.set_controller_gains(_FLIGHT_X_GAINS)
    plant.set_gravity_enabled(instance, False)
    return GripperHandles(
        instance=instance,
        frame_F=frame_F,
        desired_index={},  # filled by finalize_gripper()
        num_actuated=0,
        body_names=("hand", "finger_left", "finger_right"),
    )


def finalize_gripper(*, plant: MultibodyPlant, handles: GripperHandles) -> GripperHandles:
    """After Finalize: the desired-state slot of every actuated gripper joint."""
    indices = plant.GetJointActuatorIndices(handles.instance)
    desired_index = {plant.get_joint_actuator(i).joint().name(): k for k, i in enumerate(indices)}
    missing = set(FLIGHT_JOINTS + FINGER_JOINTS) - set(desired_index)
    if missing:
        raise RuntimeError(f"gripper SDFormat lacks actuated joints {sorted(missing)}")
    return GripperHandles(
        instance=handles.instance,
        frame_F=handles.frame_F,
        desired_index=desired_index,
        num_actuated=len(indices),
        body_names=handles.body_names,
    )


def rpy_xyz_from_rotation(R: np.ndarray) -> np.ndarray:
    """Angles (a, b, c) with R = Rx(a) Ry(b) Rz(c); exact away from |b| = pi/2 (never near it here)."""
    b = np.arcsin(np.clip(R[0, 2], -1.0, 1.0))
    a = np.arctan2(-R[1, 2], R[2, 2])
    c = np.arctan2(-R[0, 1], R[0, 0])
    return np.array([a, b, c])


def rotation_from_rpy_xyz(angles: np.ndarray) -> np.ndarray:
    a, b, c = angles
    Rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    Ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    Rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return Rx @ Ry @ Rz


def flight_q_from_pose(*, X_WF: RigidTransform, X_WG: RigidTransform) -> np.ndarray:
    """(6,) flight joint values [x, y, z, rx, ry, rz] that put the tool frame at X_WG."""
    X_FG = X_WF.inverse() @ X_WG
    return np.concatenate([X_FG.translation(), rpy_xyz_from_rotation(X_FG.rotation().matrix())])


def pose_from_flight_q(*, X_WF: RigidTransform, q: np.ndarray) -> RigidTransform:
    X_FG = RigidTransform(RotationMatrix(rotation_from_rpy_xyz(q[3:6])), q[:3])
    return X_WF @ X_FG
