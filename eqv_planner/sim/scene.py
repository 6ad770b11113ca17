"""The Drake diagram of one object and the flying gripper, built once and reset per trial.

Per-trial state lives in the Context, not the diagram: the object pose X_WO is the parameter of
the FixedOffsetFrame the carcass is welded to, the gripper's flight base F is another frame
parameter, joint damping is a Context parameter. So one Scene serves any number of trials
(poses, joint states, actions) without rebuilding (a rebuild costs 15–20 ms, a trial ~40 ms).
"""


from dataclasses import dataclass

import numpy as np
from pydrake.geometry import MakeRenderEngineVtk, ProximityProperties, RenderEngineVtkParams, Role, RoleAssign
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
from pydrake.multibody.tree import FixedOffsetFrame, JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from eqv_planner.sim.gripper import (
    FINGER_JOINTS,
    FLIGHT_JOINTS,
    TOOL_BODY,
    GripperHandles,
    add_gripper,
    finalize_gripper,
    flight_q_from_pose,
    pose_from_flight_q,
)
from eqv_planner.sim.objects.loading import add_object_to_plant, part_of_body
from eqv_planner.sim.objects.types import LIMIT_TOLERANCE, ObjectModel
from eqv_planner.types import ObjectState
from eqv_planner.validation import check_pose, is_real

RENDERER = "vtk"
_CONTACT_MODELS = ("point", "hydroelastic_with_fallback")
_APPROXIMATIONS = ("lagged", "sap", "similar")
# PhysicsConfig.friction's allowed values: wider than the families' surface_mu schema (0.1-4, what
# furniture surfaces plausibly have), since a diagnostic may ask what a slippery or a sticky world does.
FRICTION_RANGE = (0.05, 10.0)


@dataclass
class PhysicsConfig:
    """Simulation settings; the defaults are the data collection's. time_step, contact_model and
    discrete_contact_approximation are Drake's MultibodyPlantConfig fields of the same names and
    values, which the Scene passes through."""

    time_step: float = 0.005  # [s] discrete plant step; validation uses 0.001
    contact_model: str = "point"  # point contact: boxes only, ~2x faster than hydroelastic
    discrete_contact_approximation: str = "lagged"  # tamsi ignores PD actuators; never use it
    # Coulomb friction (static = dynamic) of every gripper and object surface; None keeps the files'
    # own (the gripper SDF's 1.0, each object's surface_mu, 1.0 unless overridden). Where2Act's SAPIEN
    # scenes use 4 on both: a way to ask how much of a success rate is the benchmark's physics.
    friction: float | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.time_step) and 1e-4 <= self.time_step <= 0.02):
            raise ValueError(f"physics.time_step={self.time_step!r}: must be in [1e-4, 0.02] s")
        if self.contact_model not in _CONTACT_MODELS:
            raise ValueError(f"physics.contact_model={self.contact_model!r}: allowed {list(_CONTACT_MODELS)}")
        if self.discrete_contact_approximation not in _APPROXIMATIONS:
            raise ValueError(
                f"physics.discrete_contact_approximation={self.discrete_contact_approximation!r}: "
                f"allowed {list(_APPROXIMATIONS)}"
            )
        low, high = FRICTION_RANGE
        if self.friction is not None and not (is_real(self.friction) and low <= self.friction <= high):
            raise ValueError(f"physics.friction={self.friction!r}: must be null (the models' own) or a number in "
                             f"[{low}, {high}]")


def set_friction(*, plant, scene_graph, mu: float) -> int:
    """Gives every proximity geometry the plant registered (the object's, the gripper's, and any a
    model file put on the world body) the Coulomb friction mu, static and dynamic, keeping their
    other contact properties. Before the context is made: the plant reads friction from the
    geometries' properties when it computes contact. Returns how many geometries changed."""
    inspector = scene_graph.model_inspector()
    ids = inspector.GetAllGeometryIds(Role.kProximity)
    for gid in ids:
        props = ProximityProperties(inspector.GetProximityProperties(gid))
        props.UpdateProperty("material", "coulomb_friction", CoulombFriction(mu, mu))
        scene_graph.AssignRole(plant.get_source_id(), gid, props, RoleAssign.kReplace)
    return len(ids)


def _hide_from_cameras(*, plant, scene_graph, instance) -> None:
    """Removes the perception role from every geometry of `instance`'s bodies."""
    inspector = scene_graph.model_inspector()
    for body in plant.GetBodyIndices(instance):
        frame_id = plant.GetBodyFrameIdIfExists(body)
        if frame_id is None:
            continue
        for gid in inspector.GetGeometries(frame_id, Role.kPerception):
            scene_graph.RemoveRole(plant.get_source_id(), gid, Role.kPerception)


class Scene:
    """Plant + SceneGraph + gripper trajectory source + a reusable Simulator.

    Build with `Scene(object_model=..., physics=...)`; `rollout.execute` drives it.
    """

    def __init__(
        self, *, object_model: ObjectModel, physics: PhysicsConfig | None = None, render: bool = False,
        visualizer=None,
    ) -> None:
        """render: add a VTK render engine (headless) so `observation.observe` can take pictures.

        visualizer: called as visualizer(builder=, scene_graph=) before the diagram is built, to add a
        view of the scene (e.g. eqv_planner.viz.recording.scene_visualizer(meshcat)); what it returns is
        kept as `self.visualizer`. The simulation does not know what draws it; None adds nothing to the
        diagram, so it costs nothing."""
        self.object_model = object_model
        self.physics = physics or PhysicsConfig()
        builder = DiagramBuilder()
        self.plant, self.scene_graph = AddMultibodyPlant(
            MultibodyPlantConfig(
                time_step=self.physics.time_step,
                contact_model=self.physics.contact_model,
                discrete_contact_approximation=self.physics.discrete_contact_approximation,
            ),
            builder,
        )
        plant = self.plant
        self.renderer_name = RENDERER if render else None
        if render:
            self.scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(RenderEngineVtkParams()))
        self.frame_O = plant.AddFrame(FixedOffsetFrame("object_pose", plant.world_frame(), RigidTransform()))
        self.object_instance = add_object_to_plant(
            plant=plant, scene_graph=self.scene_graph, model=object_model, frame_O=self.frame_O
        )
        plant.set_gravity_enabled(self.object_instance, False)  # physics stays SE(3) equivariant
        gripper = add_gripper(plant=plant)
        if render:  # the camera sees the object only: the gripper is not in the picture
            _hide_from_cameras(plant=plant, scene_graph=self.scene_graph, instance=gripper.instance)
        if self.physics.friction is not None:
            set_friction(plant=plant, scene_graph=self.scene_graph, mu=self.physics.friction)
        plant.Finalize()
        self.gripper: GripperHandles = finalize_gripper(plant=plant, handles=gripper)
        self._connect_inputs(builder)
        self.visualizer = None if visualizer is None else visualizer(builder=builder, scene_graph=self.scene_graph)
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        self.context = self.simulator.get_mutable_context()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.sg_context = self.scene_graph.GetMyContextFromRoot(self.context)
        self._index_bodies_and_joints()

    def _connect_inputs(self, builder: DiagramBuilder) -> None:
        """The gripper's desired state from a trajectory source; the object's actuators, where it
        has any, from zero sources."""
        plant = self.plant
        n = self.gripper.num_actuated
        self._traj_source = builder.AddSystem(
            TrajectorySource(PiecewisePolynomial(np.zeros((n, 1))), output_derivative_order=1)
        )
        builder.Connect(
            self._traj_source.get_output_port(), plant.get_desired_state_input_port(self.gripper.instance)
        )
        # Object joints with dry friction are velocity servos (p=0) toward v=0: desired state 0.
        actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices(self.object_instance)]
        if actuators:  # a model file's own (non-PD) actuators get zero effort: the object is passive
            zero_u = builder.AddSystem(ConstantVectorSource(np.zeros(len(actuators))))
            builder.Connect(zero_u.get_output_port(), plant.get_actuation_input_port(self.object_instance))
        if actuators and all(a.has_controller() for a in actuators):
            zero = builder.AddSystem(ConstantVectorSource(np.zeros(2 * len(actuators))))
            builder.Connect(zero.get_output_port(), plant.get_desired_state_input_port(self.object_instance))

    def _index_bodies_and_joints(self) -> None:
        """Lookups of the finalised plant: parts by body, gripper bodies, object joints, and the
        gripper's joint order in the desired state and in the positions."""
        plant, object_model = self.plant, self.object_model
        # body index -> part_id; a model file's part may span several welded bodies
        self.part_by_body: dict[int, int] = part_of_body(plant=plant, instance=self.object_instance, model=object_model)
        # Label images carry body indices: body index -> part id (-1: not the object).
        self.part_lookup = np.full(plant.num_bodies(), -1, dtype=np.int64)
        for body_index, part_id in self.part_by_body.items():
            self.part_lookup[body_index] = part_id
        self.cache: dict = {}  # derived, per-scene values (camera models, closed-object boxes)
        self.gripper_bodies = {
            int(plant.GetBodyByName(name, self.gripper.instance).index()): name for name in self.gripper.body_names
        }
        self.joints = {
            p.joint_name: plant.GetJointByName(p.joint_name, self.object_instance)
            for p in object_model.movable_parts
        }
        self._X_WF = RigidTransform()
        self._q_closed = plant.GetPositions(plant.CreateDefaultContext())  # object joints at default (closed)
        # Desired-state row r drives joint (FLIGHT_JOINTS + FINGER_JOINTS)[gripper_row_order[r]].
        names = FLIGHT_JOINTS + FINGER_JOINTS
        by_row = {row: names.index(name) for name, row in self.gripper.desired_index.items()}
        self.gripper_row_order = np.array([by_row[r] for r in range(len(names))])
        self._gripper_q_index = np.array(
            [plant.GetJointByName(n, self.gripper.instance).position_start() for n in names]
        )
        self._flight_v_index = np.array(
            [plant.GetJointByName(n, self.gripper.instance).velocity_start() for n in FLIGHT_JOINTS]
        )

    # ----- per-trial state -------------------------------------------------------------------
    @property
    def X_WF(self) -> RigidTransform:
        return self._X_WF

    def reset(self, *, state: ObjectState, X_WF: RigidTransform, q_gripper: np.ndarray) -> None:
        """Time 0, object at state.X_WO with joints state.q at rest, gripper at rest at q_gripper.

        q_gripper: (8,) [flight x y z rx ry rz, finger_left, finger_right] in joint-name order.
        """
        check_pose(state.X_WO, field_name="state.X_WO")
        check_pose(X_WF, field_name="X_WF")
        q_gripper = np.asarray(q_gripper, dtype=float)
        if q_gripper.shape != (len(self._gripper_q_index),) or not np.all(np.isfinite(q_gripper)):
            raise ValueError(f"q_gripper={q_gripper.tolist()}: expected {len(self._gripper_q_index)} finite values")
        ctx = self.plant_context
        self.context.SetTime(0.0)
        self.frame_O.SetPoseInParentFrame(ctx, state.X_WO)
        self.gripper.frame_F.SetPoseInParentFrame(ctx, X_WF)
        self._X_WF = X_WF
        q = self._q_closed.copy()  # joints not named in state.q are closed
        for name, value in state.q.items():
            if name not in self.joints:
                raise ValueError(
                    f"initial joint {name!r} is not a joint of {self.object_model.model_name}; "
                    f"valid names are {sorted(self.joints)}"
                )
            joint = self.joints[name]
            lo, hi = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
            if not (np.isfinite(value) and lo - LIMIT_TOLERANCE <= value <= hi + LIMIT_TOLERANCE):
                raise ValueError(f"state.q[{name!r}]={value!r}: outside the joint's limits [{lo}, {hi}]")
            q[joint.position_start()] = min(max(value, lo), hi)
        q[self._gripper_q_index] = q_gripper
        self.plant.SetPositions(ctx, q)
        self.plant.SetVelocities(ctx, np.zeros(self.plant.num_velocities()))

    def rebase_flight_frame(self, *, X_WF: RigidTransform) -> None:
        """Move the flight frame F to X_WF mid-trial with the hand where it is and moving as it
        moves: its flight joints' positions and rates re-expressed in the new F. A hand that turns
        far (the follow-through, with a door) stays clear of the Rx Ry Rz angles' gimbal lock this
        way; the caller re-expresses its own commands (gripper.flight_q_from_pose)."""
        check_pose(X_WF, field_name="X_WF")
        plant, ctx = self.plant, self.plant_context
        hand = plant.GetBodyByName(TOOL_BODY, self.gripper.instance)
        V_WH = plant.EvalBodySpatialVelocityInWorld(ctx, hand).get_coeffs()
        q, flight = plant.GetPositions(ctx), self._gripper_q_index[:len(FLIGHT_JOINTS)]
        X_WG = pose_from_flight_q(X_WF=self._X_WF, q=q[flight])
        self.gripper.frame_F.SetPoseInParentFrame(ctx, X_WF)
        self._X_WF = X_WF
        q[flight] = flight_q_from_pose(X_WF=X_WF, X_WG=X_WG)
        plant.SetPositions(ctx, q)
        # The flight joints' rates that give the hand its spatial velocity again (the fingers'
        # joints do not move the hand body: their columns are zero).
        J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, hand.body_frame(), np.zeros(3),
                                              plant.world_frame(), plant.world_frame())
        v, cols = plant.GetVelocities(ctx), self._flight_v_index
        v[cols] = np.linalg.solve(J[:, cols], V_WH)
        plant.SetVelocities(ctx, v)

    def set_gripper_positions(self, *, q_gripper: np.ndarray) -> None:
        """Place the gripper kinematically (at rest); q_gripper (8,) in joint-name order."""
        q = self.plant.GetPositions(self.plant_context)
        q[self._gripper_q_index] = q_gripper
        self.plant.SetPositions(self.plant_context, q)

    def set_gripper_trajectory(self, traj: PiecewisePolynomial) -> None:
        """traj: rows in desired-state (actuator) order, see GripperHandles.desired_index."""
        self._traj_source.UpdateTrajectory(traj)

    def object_q(self) -> dict[str, float]:
        return {name: float(j.GetOnePosition(self.plant_context)) for name, j in self.joints.items()}

    def object_speed(self) -> float:
        """Largest |v| over the object's joints [m/s] or [rad/s]."""
        v = self.plant.GetVelocities(self.plant_context, self.object_instance)
        return float(np.abs(v).max()) if v.size else 0.0

    def X_WB(self, link_name: str) -> RigidTransform:
        body = self.plant.GetBodyByName(link_name, self.object_instance)
        return self.plant.EvalBodyPoseInWorld(self.plant_context, body)

    def X_WG(self) -> RigidTransform:
        body = self.plant.GetBodyByName("hand", self.gripper.instance)
        return self.plant.EvalBodyPoseInWorld(self.plant_context, body)
