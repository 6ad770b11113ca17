"""The scene's physics settings (friction on every gripper and object surface) and its per-trial
flight frame."""

import pytest

from eqv_planner.sim.scene import PhysicsConfig, Scene


def _frictions(scene):
    """[(geometry name, (static, dynamic, point stiffness))] of every proximity geometry in the scene,
    in SceneGraph's stable order (stiffness None where the file sets none; names may repeat)."""
    from pydrake.geometry import Role

    inspector = scene.scene_graph.model_inspector()
    out = []
    for gid in inspector.GetAllGeometryIds(Role.kProximity):
        props = inspector.GetProximityProperties(gid)
        mu = props.GetProperty("material", "coulomb_friction")
        stiffness = (props.GetProperty("material", "point_contact_stiffness")
                     if props.HasProperty("material", "point_contact_stiffness") else None)
        out.append((inspector.GetName(gid), (mu.static_friction(), mu.dynamic_friction(), stiffness)))
    return out


@pytest.mark.parametrize("bad", [True, "4", float("nan"), float("inf"), 0.0, -1.0, 0.01, 20.0])
def test_friction_must_be_a_number_in_range(bad):
    expected = r"physics\.friction=.*must be null \(the models' own\) or a number in \[0\.05, 10\.0\]"
    with pytest.raises(ValueError, match=expected):
        PhysicsConfig(friction=bad)


@pytest.mark.parametrize("good", [None, 0.05, 4, 4.0, 10.0])
def test_friction_takes_null_and_the_range_ends(good):
    assert PhysicsConfig(friction=good).friction == good


def test_friction_reaches_every_gripper_and_object_surface(drawer_model):
    """None keeps the files' own (the gripper SDF's 1.0, the object's surface_mu 1.0); a number
    replaces static and dynamic friction on every proximity geometry of both, and nothing else."""
    own = _frictions(Scene(object_model=drawer_model))
    high = _frictions(Scene(object_model=drawer_model, physics=PhysicsConfig(friction=4)))
    assert [name for name, _ in own] == [name for name, _ in high] and len(own) > 10  # object boxes, palm, fingers
    gripper = [mu for name, mu in own if name.startswith("eqv_gripper::")]
    assert len(gripper) == 3
    assert {mu[:2] for _, mu in own} == {(1.0, 1.0)}
    assert {mu[:2] for _, mu in high} == {(4.0, 4.0)}
    assert [mu[2] for _, mu in own] == [mu[2] for _, mu in high]  # stiffness kept
    assert {mu[2] for mu in gripper} == {20000.0}  # the SDF's


WORLD_LINK_URDF = """<?xml version="1.0"?>
<robot name="cab">
  <link name="world"><collision><origin xyz="0 0 -0.5"/><geometry><box size="1 1 0.1"/></geometry></collision></link>
  <link name="base">
    <inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.4 0.4 0.4"/></geometry></collision>
  </link>
  <joint name="fix" type="fixed"><parent link="world"/><child link="base"/></joint>
  <link name="door">
    <inertial><mass value="0.5"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0.25 0 0"/><geometry><box size="0.02 0.4 0.4"/></geometry></collision>
  </link>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="door"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="1.5" effort="1" velocity="1"/></joint>
</robot>
"""


def test_friction_reaches_a_model_files_world_link_too(tmp_path):
    """A URDF may put collision geometry on its world link, which Drake registers on the world body,
    outside the object's model instance: it gets the friction as well."""
    from eqv_planner.sim.objects import ObjectSpec, build_object

    path = tmp_path / "cab.urdf"
    path.write_text(WORLD_LINK_URDF)
    model = build_object(spec=ObjectSpec(family="file", params={"path": str(path)}))
    high = _frictions(Scene(object_model=model, physics=PhysicsConfig(friction=4)))
    assert len(high) == 3 + 3  # world box, base, door; palm and two fingers
    assert {mu[:2] for _, mu in high} == {(4.0, 4.0)}


@pytest.mark.parametrize("seed", [0, 1])
def test_moving_the_flight_frame_keeps_the_hand_where_it_is_and_as_it_moves(drawer_scene, seed):
    """Scene.rebase_flight_frame mid-trial: the hand's pose and spatial velocity are unchanged, its
    flight joints re-expressed in the new frame (turn angles zero with F at the hand's orientation)."""
    import numpy as np
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RigidTransform, RotationMatrix

    from eqv_planner.sim.gripper import FLIGHT_JOINTS
    from eqv_planner.types import ObjectState

    rng = np.random.default_rng(seed)
    plant, ctx = drawer_scene.plant, drawer_scene.plant_context
    wxyz = rng.normal(size=4)
    X_WF = RigidTransform(RotationMatrix(Quaternion(wxyz / np.linalg.norm(wxyz))), rng.normal(size=3))
    q = np.concatenate([rng.normal(scale=0.2, size=3), rng.uniform(-1.0, 1.0, size=3), [0.02, 0.03]])
    drawer_scene.reset(state=ObjectState(), X_WF=X_WF, q_gripper=q)
    v = plant.GetVelocities(ctx)
    for name in FLIGHT_JOINTS:
        v[plant.GetJointByName(name).velocity_start()] = rng.normal()
    plant.SetVelocities(ctx, v)
    hand = plant.GetBodyByName("hand")
    X_WG, V_WG = drawer_scene.X_WG(), plant.EvalBodySpatialVelocityInWorld(ctx, hand).get_coeffs()
    X_WF_new = RigidTransform(X_WG.rotation(), rng.normal(size=3))
    drawer_scene.rebase_flight_frame(X_WF=X_WF_new)
    assert drawer_scene.X_WF.IsExactlyEqualTo(X_WF_new)
    assert np.abs(drawer_scene.X_WG().GetAsMatrix4() - X_WG.GetAsMatrix4()).max() < 1e-12
    assert np.abs(plant.EvalBodySpatialVelocityInWorld(ctx, hand).get_coeffs() - V_WG).max() < 1e-12
    turn = [plant.GetJointByName(n).GetOnePosition(ctx) for n in ("flight_rx", "flight_ry", "flight_rz")]
    assert np.abs(turn).max() < 1e-12
    with pytest.raises(ValueError, match="X_WF"):
        drawer_scene.rebase_flight_frame(X_WF=RigidTransform([np.nan, 0.0, 0.0]))
