"""Labelled rollouts with real Drake simulation."""

import numpy as np
import pytest
from actions import drawer_link, handle_action
from pydrake.math import RigidTransform, RotationMatrix

from eqv_planner.apps.pipeline import rotation_from_approach
from eqv_planner.sim.rollout import execute
from eqv_planner.sim.sampling import random_rotation
from eqv_planner.types import Action, ObjectState


def test_pull_drawer_handle_opens_it(drawer_scene):
    part = drawer_link(drawer_scene.object_model)
    state = ObjectState()
    out = execute(scene=drawer_scene, action=handle_action(drawer_scene, state, part.link_name, "pulling"), state=state)
    assert out.valid and out.reason == "ok", out
    assert out.success
    assert out.target_link == part.link_name and out.target_kind == "drawer"
    assert 0.03 < out.dq < 0.06  # the 5 cm stroke, less the grip's slip and tracking lag
    assert out.motion_cos > 0.95
    assert out.contacts.target_contact and not out.contacts.unexpected


def test_push_open_drawer_closes_it(drawer_scene):
    part = drawer_link(drawer_scene.object_model)
    state = ObjectState(q={part.joint_name: 0.6 * part.upper})
    out = execute(
        scene=drawer_scene, action=handle_action(drawer_scene, state, part.link_name, "pushing", at="center"), state=state
    )
    assert out.valid and out.success, out
    assert out.dq < -0.03


def test_push_closed_drawer_fails(drawer_scene):
    part = drawer_link(drawer_scene.object_model)
    state = ObjectState()
    out = execute(
        scene=drawer_scene, action=handle_action(drawer_scene, state, part.link_name, "pushing", at="center"), state=state
    )
    assert out.valid and not out.success
    assert abs(out.dq) < 1e-3


@pytest.mark.parametrize("primitive", ["pulling", "pushing"])
def test_same_primitive_on_the_carcass_fails(drawer_scene, primitive):
    model = drawer_scene.object_model
    # The carcass's top face, approached from above.
    p_O = np.array([0.0, 0.0, model.size_O[2]])
    R = rotation_from_approach(approach=np.array([0.0, 0.0, -1.0]), closing=np.array([0.0, 1.0, 0.0]))
    out = execute(scene=drawer_scene, action=Action(p_W=p_O, R_WG=R, primitive=primitive), state=ObjectState())
    assert out.valid, out
    assert out.target_kind == "fixed" and out.target_part_id == 0
    assert not out.success
    assert all(abs(v) < 1e-3 for v in out.dq_all.values())


def test_physics_is_se3_equivariant(drawer_scene):
    """The same action in the object frame gives the same Δq wherever the object is."""
    part = drawer_link(drawer_scene.object_model)
    rng = np.random.default_rng(7)
    poses = [RigidTransform()]
    poses += [RigidTransform(RotationMatrix(random_rotation(rng)), rng.uniform(-2, 2, 3)) for _ in range(4)]
    poses.append(RigidTransform(RotationMatrix.MakeZRotation(2.0), [1.0, -1.0, 0.3]))
    dqs, coss = [], []
    for X_WO in poses:
        state = ObjectState(X_WO=X_WO, q={part.joint_name: 0.02})
        out = execute(scene=drawer_scene, action=handle_action(drawer_scene, state, part.link_name, "pulling"),
                      state=state)
        assert out.valid and out.success, (X_WO, out)
        dqs.append(out.dq)
        coss.append(out.motion_cos)
    # Stated tolerance: 20 µm on a ~50 mm opening (measured spread ~1 µm: solver tolerances and
    # round-off differ with the pose).
    assert np.ptp(dqs) < 2e-5, dqs
    assert np.ptp(coss) < 1e-4, coss


def test_point_off_the_surface_is_invalid_not_an_error(drawer_scene):
    part = drawer_link(drawer_scene.object_model)
    state = ObjectState()
    a = handle_action(drawer_scene, state, part.link_name, "pulling")
    off = Action(p_W=a.p_W - 0.03 * a.R_WG[:, 2], R_WG=a.R_WG, primitive="pulling")
    out = execute(scene=drawer_scene, action=off, state=state)
    assert not out.valid and out.reason == "point_not_on_object" and not out.success
    assert 0.02 < out.distance_to_surface < 0.04


def test_start_pose_in_collision_is_invalid(drawer_scene):
    part = drawer_link(drawer_scene.object_model)
    state = ObjectState()
    # Approach the drawer front's centre along the front face: at the start pose the fingers
    # (2 cm wide across the face) already sit half inside the front panel.
    a = handle_action(drawer_scene, state, part.link_name, "pushing", at="center", approach_O=(0.0, -1.0, 0.0))
    out = execute(scene=drawer_scene, action=a, state=state)
    assert not out.valid and out.reason == "start_pose_in_collision"


def test_simulation_failure_is_an_invalid_outcome(drawer_scene, monkeypatch):
    part = drawer_link(drawer_scene.object_model)
    state = ObjectState()
    action = handle_action(drawer_scene, state, part.link_name, "pulling")

    def boom(t):
        raise RuntimeError("solver did not converge")

    monkeypatch.setattr(drawer_scene, "simulator", _Wrapped(drawer_scene.simulator, boom))
    out = execute(scene=drawer_scene, action=action, state=state)
    assert not out.valid and out.reason == "simulation_failed"


class _Wrapped:
    def __init__(self, sim, advance):
        self._sim, self.AdvanceTo = sim, advance

    def __getattr__(self, name):
        return getattr(self._sim, name)


def test_bad_actions_raise_clear_errors(drawer_scene):
    R = np.eye(3)
    with pytest.raises(ValueError, match=r"action.p_W"):
        Action(p_W=[np.nan, 0, 0], R_WG=R, primitive="pulling")
    with pytest.raises(ValueError, match=r"action.R_WG is not a rotation"):
        Action(p_W=[0, 0, 0], R_WG=np.diag([1.0, 1.0, -1.0]), primitive="pulling")
    with pytest.raises(ValueError, match=r"action.R_WG is not a rotation"):
        Action(p_W=[0, 0, 0], R_WG=2 * R, primitive="pulling")
    with pytest.raises(ValueError, match=r"action.primitive='poke'.*pulling-left"):
        Action(p_W=[0, 0, 0], R_WG=R, primitive="poke")
    with pytest.raises(ValueError, match=r"far_distance"):
        execute(scene=drawer_scene, action=Action(p_W=[5.0, 5.0, 5.0], R_WG=R, primitive="pulling"))
    with pytest.raises(ValueError, match=r"not a joint of"):
        drawer_scene.reset(state=ObjectState(q={"nope": 0.1}), X_WF=RigidTransform(), q_gripper=np.zeros(8))


def test_bad_object_pose_raises(drawer_scene):
    part = drawer_link(drawer_scene.object_model)
    action = handle_action(drawer_scene, ObjectState(), part.link_name, "pulling")
    with pytest.raises(ValueError, match=r"state.X_WO has a non-finite translation"):
        execute(scene=drawer_scene, action=action, state=ObjectState(X_WO=RigidTransform([np.nan, 0.0, 0.0])))


def test_pull_door_handle_opens_it_in_the_stroke_direction():
    from eqv_planner.sim.objects import ObjectSpec, build_object
    from eqv_planner.sim.scene import Scene

    scene = Scene(object_model=build_object(spec=ObjectSpec(family="microwave", seed=0, params={"handle": "bar_v"})))
    (door,) = scene.object_model.movable_parts
    assert door.kind == "door"
    state = ObjectState(X_WO=RigidTransform(RotationMatrix(random_rotation(np.random.default_rng(3))), [0.3, 0.2, 1.0]))
    out = execute(scene=scene, action=handle_action(scene, state, door.link_name, "pulling"), state=state)
    assert out.valid and out.success, out
    assert out.dq > 0.05 and out.motion_cos > 0.8
    # Pulling on the door panel away from the handle: the fingers close on nothing.
    out = execute(scene=scene, action=handle_action(scene, state, door.link_name, "pulling", at="center"), state=state)
    assert out.valid and not out.success and abs(out.dq) < 0.01


def test_non_finite_state_is_an_invalid_outcome(drawer_scene, monkeypatch):
    part = drawer_link(drawer_scene.object_model)
    state = ObjectState()
    action = handle_action(drawer_scene, state, part.link_name, "pulling")
    plant = drawer_scene.plant

    class NanPlant:
        def __getattr__(self, name):
            return getattr(plant, name)

        def GetPositionsAndVelocities(self, context):
            x = plant.GetPositionsAndVelocities(context)
            x[0] = np.nan
            return x

    monkeypatch.setattr(drawer_scene, "plant", NanPlant())
    out = execute(scene=drawer_scene, action=action, state=state)
    assert not out.valid and out.reason == "non_finite_state" and not out.success


def test_friction_decides_whether_a_pinched_bar_holds(drawer_model):
    """The same pull on a drawer's bar handle, PhysicsConfig.friction set: at 0.1 the fingers slide
    off the bar and the drawer hardly moves; at the benchmark's 1.0 and Where2Act's 4 it opens by the
    stroke. So the setting reaches the contact computation, not only the geometry's properties."""
    from eqv_planner.sim.scene import PhysicsConfig, Scene

    part = drawer_link(drawer_model)
    dq = {}
    for mu in (0.1, None, 4.0):
        scene = Scene(object_model=drawer_model, physics=PhysicsConfig(friction=mu))
        state = ObjectState()
        out = execute(scene=scene, action=handle_action(scene, state, part.link_name, "pulling"), state=state)
        assert out.valid and out.contacts.target_contact, (mu, out)
        dq[mu] = out.dq
    assert dq[0.1] < 0.005 and dq[None] > 0.04 and dq[4.0] > 0.04, dq
