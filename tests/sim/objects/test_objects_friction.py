"""Dry joint friction as a p = 0 PD actuator: Coulomb-like when the desired state is zero."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from eqv_planner.sim.objects import ObjectSpec, build_object


def _coast(model, *, v0: float, duration: float, feed_zero_state: bool = True):
    """Velocity history of the single movable joint, started at v0, nothing pushing."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.005, discrete_contact_approximation="lagged"), builder)
    (inst,) = Parser(plant).AddModelsFromString(model.sdf, "sdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(model.base_link, inst))
    plant.set_gravity_enabled(inst, False)
    plant.Finalize()
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    if plant.num_actuators() and feed_zero_state:
        plant.get_desired_state_input_port(inst).FixValue(ctx, np.zeros(2))
    plant.SetVelocities(ctx, [v0])
    out = []
    for t in np.arange(0.01, duration + 1e-9, 0.01):
        sim.AdvanceTo(t)
        out.append(plant.GetVelocities(ctx)[0])
    return np.array(out), plant, inst


def test_friction_stops_a_drawer_like_coulomb_friction():
    params = {"rows": 1, "cols": 1, "drawer_damping": 0.0, "drawer_friction": 4.0}
    model = build_object(spec=ObjectSpec("drawer_chest", 2, params))
    v, plant, inst = _coast(model, v0=0.2, duration=0.4)
    mass = plant.GetBodyByName(model.movable_parts[0].link_name, inst).default_mass()
    t_stop = 0.2 * mass / 4.0  # constant deceleration friction / mass
    assert abs(v[-1]) < 1e-3  # stopped and held (no creep)
    k = int(round(0.5 * t_stop / 0.01)) - 1  # halfway through: velocity halved, not exp decay
    assert abs(v[k] - 0.1) < 0.03, (v[k], t_stop)


def test_no_friction_no_actuator_and_damping_alone_decays():
    params = {"rows": 1, "cols": 1, "drawer_damping": 2.0, "drawer_friction": 0.0}
    model = build_object(spec=ObjectSpec("drawer_chest", 2, params))
    v, plant, inst = _coast(model, v0=0.2, duration=0.3)
    assert plant.num_actuators() == 0
    mass = plant.GetBodyByName(model.movable_parts[0].link_name, inst).default_mass()
    np.testing.assert_allclose(v[-1], 0.2 * np.exp(-2.0 / mass * 0.3), rtol=0.05)


def test_door_friction_brakes_the_door():
    spec = ObjectSpec("storage_cabinet", 0, {"rows": 1, "cols": 1, "part_kinds": "doors",
                                             "flaps": False, "door_damping": 0.0,
                                             "door_friction": 2.0})
    model = build_object(spec=spec)
    (door,) = model.movable_parts
    free, _, _ = _coast(model, v0=0.5, duration=0.2, feed_zero_state=False)
    braked, plant, inst = _coast(model, v0=0.5, duration=0.2)
    assert abs(free[-1] - 0.5) < 1e-3  # desired state left unconnected: Drake disarms the servo
    body = plant.GetBodyByName(door.link_name, inst)
    # The body frame sits on the hinge axis, aligned with O: inertia about its origin is it.
    inertia = body.default_rotational_inertia().CopyToFullMatrix3()
    i_axis = door.axis_O @ inertia @ door.axis_O
    # Constant deceleration friction / inertia until it stops.
    expected = np.maximum(0.5 - 2.0 / i_axis * np.arange(0.01, 0.2 + 1e-9, 0.01), 0.0)
    np.testing.assert_allclose(braked, expected, atol=0.02)
