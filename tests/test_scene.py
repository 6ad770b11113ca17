"""The scene's physics settings: friction on every gripper and object surface."""

import pytest

from eqv_planner.scene import PhysicsConfig, Scene


def _frictions(scene):
    """{(instance name, geometry name): (static, dynamic, point stiffness)} of every proximity geometry
    of the object and the gripper (stiffness None where the file sets none)."""
    from pydrake.geometry import Role

    plant, inspector = scene.plant, scene.scene_graph.model_inspector()
    out = {}
    for instance in (scene.object_instance, scene.gripper.instance):
        for body in plant.GetBodyIndices(instance):
            frame_id = plant.GetBodyFrameIdIfExists(body)
            for gid in [] if frame_id is None else inspector.GetGeometries(frame_id, Role.kProximity):
                props = inspector.GetProximityProperties(gid)
                mu = props.GetProperty("material", "coulomb_friction")
                stiffness = (props.GetProperty("material", "point_contact_stiffness")
                             if props.HasProperty("material", "point_contact_stiffness") else None)
                out[(plant.GetModelInstanceName(instance), inspector.GetName(gid))] = (
                    mu.static_friction(), mu.dynamic_friction(), stiffness)
    return out


@pytest.mark.parametrize("bad", [True, "4", float("nan"), float("inf"), 0.0, -1.0, 0.01, 20.0])
def test_friction_must_be_a_number_in_range(bad):
    with pytest.raises(ValueError, match=r"physics\.friction=.*must be null \(the models' own\) or a number in \[0\.05, 10\.0\]"):
        PhysicsConfig(friction=bad)


def test_friction_reaches_every_gripper_and_object_surface(drawer_model):
    """None keeps the files' own (the gripper SDF's 1.0, the object's surface_mu 1.0); a number
    replaces static and dynamic friction on every proximity geometry of both, and nothing else."""
    own = _frictions(Scene(object_model=drawer_model))
    high = _frictions(Scene(object_model=drawer_model, physics=PhysicsConfig(friction=4)))
    assert own.keys() == high.keys()
    instances = {instance for instance, _ in own}
    assert len(instances) == 2 and len(own) > 10  # the object's boxes and the palm and both fingers
    assert {mu[:2] for mu in own.values()} == {(1.0, 1.0)}
    assert {mu[:2] for mu in high.values()} == {(4.0, 4.0)}
    assert [mu[2] for mu in own.values()] == [mu[2] for mu in high.values()]  # stiffness kept
    assert {mu[2] for (instance, _), mu in own.items() if instance == "eqv_gripper"} == {20000.0}  # the SDF's
