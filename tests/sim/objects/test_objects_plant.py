"""Generated SDF in a Drake plant: it parses, and its joints are what ObjectModel.parts says."""

from __future__ import annotations

import numpy as np
import pytest
from objects_drake import SEEDS, load_plant
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint

from eqv_planner.sim.objects import FAMILIES, FRICTION_SERVO_D, ObjectSpec, build_object

FAMILY_NAMES = sorted(FAMILIES)


def _com_O(plant, context, body, base):
    """The body's centre of mass in the base (object) frame."""
    X_OB = plant.CalcRelativeTransform(context, base.body_frame(), body.body_frame())
    return X_OB @ body.CalcCenterOfMassInBodyFrame(context)


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_joints_in_plant_match_parts(family):
    for seed in SEEDS:
        model = build_object(spec=ObjectSpec(family, seed))
        plant, inst = load_plant(model)
        ctx = plant.CreateDefaultContext()
        assert plant.num_positions() == len(model.movable_parts)
        for p in model.movable_parts:
            j = plant.GetJointByName(p.joint_name, inst)
            assert j.parent_body().name() == model.base_link
            assert j.child_body().name() == p.link_name
            X_OF = j.frame_on_parent().CalcPoseInBodyFrame(ctx)
            if p.joint_kind == "revolute":
                assert isinstance(j, RevoluteJoint)
                axis_F = j.revolute_axis()
            else:
                assert isinstance(j, PrismaticJoint)
                axis_F = j.translation_axis()
            axis_O = X_OF.rotation() @ axis_F
            np.testing.assert_allclose(axis_O, p.axis_O, atol=1e-9, err_msg=p.joint_name)
            # The joint frame's origin lies on the axis line PartInfo gives.
            off = X_OF.translation() - p.p_OAxis
            np.testing.assert_allclose(np.cross(off, p.axis_O), 0.0, atol=1e-9)
            np.testing.assert_allclose(j.position_lower_limits(), [p.lower], atol=1e-9)
            np.testing.assert_allclose(j.position_upper_limits(), [p.upper], atol=1e-9)
            np.testing.assert_allclose(j.default_damping(), p.damping, atol=1e-9)
            _check_friction_actuator(plant, j, p)


def _check_friction_actuator(plant, joint, part):
    actuators = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()
                 if plant.get_joint_actuator(i).joint().index() == joint.index()]
    if part.friction == 0:
        assert actuators == []
        return
    (a,) = actuators
    assert a.effort_limit() == pytest.approx(part.friction)
    assert a.has_controller()
    gains = a.get_controller_gains()
    assert gains.p == 0.0 and gains.d == FRICTION_SERVO_D


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_parses_at_an_arbitrary_pose_and_opens_outward(family):
    rng = np.random.default_rng(7)
    for seed in SEEDS:
        model = build_object(spec=ObjectSpec(family, seed))
        X_WO = RigidTransform(RollPitchYaw(rng.uniform(-np.pi, np.pi, 3)), rng.uniform(-2, 2, 3))
        plant, inst = load_plant(model, X_WO=X_WO)
        ctx = plant.CreateDefaultContext()
        base = plant.GetBodyByName(model.base_link, inst)
        np.testing.assert_allclose(
            plant.EvalBodyPoseInWorld(ctx, base).GetAsMatrix4(), X_WO.GetAsMatrix4(), atol=1e-12)
        for p in model.movable_parts:
            body = plant.GetBodyByName(p.link_name, inst)
            j = plant.GetJointByName(p.joint_name, inst)
            closed = _com_O(plant, ctx, body, base)
            q = np.zeros(plant.num_positions())
            q[j.position_start()] = 0.5 * p.upper
            plant.SetPositions(ctx, q)
            half = _com_O(plant, ctx, body, base)
            plant.SetPositions(ctx, np.zeros(plant.num_positions()))
            moved = half - closed
            label = f"{family} seed {seed} {p.link_name}"
            if p.kind == "drawer":
                np.testing.assert_allclose(moved, [0.5 * p.upper, 0, 0], atol=1e-9, err_msg=label)
            else:
                # The door's mass lies toward its free edge, so it swings out along +x_O, about
                # the axis (its distance from the axis is kept).
                assert moved[0] > 0.02 * p.upper, label
                r0 = np.cross(closed - p.p_OAxis, p.axis_O)
                r1 = np.cross(half - p.p_OAxis, p.axis_O)
                assert np.linalg.norm(r0) == pytest.approx(np.linalg.norm(r1), abs=1e-9)


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_masses_are_sensible(family):
    for seed in range(5):
        model = build_object(spec=ObjectSpec(family, seed))
        plant, inst = load_plant(model)
        ctx = plant.CreateDefaultContext()
        for p in model.movable_parts:
            m = plant.GetBodyByName(p.link_name, inst).get_mass(ctx)
            if family == "safe":
                assert 5.0 <= m <= 40.0
            else:
                assert 0.5 <= m <= 5.0, (p.link_name, m)
