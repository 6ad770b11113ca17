"""Parts never interpenetrate, the self-collision filter works, and outside bodies still touch."""

from __future__ import annotations

import numpy as np
import pytest
from objects_drake import SEEDS, joint_configurations, load_scene

from eqv_planner.sim.objects import FAMILIES, ObjectSpec, build_object

FAMILY_NAMES = sorted(FAMILIES)


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_no_interpenetration_without_the_filter(family):
    for seed in SEEDS:
        model = build_object(spec=ObjectSpec(family, seed), self_collision_filter=False)
        assert "collision_filter_group" not in model.sdf
        scene = load_scene(model)
        for label, q in joint_configurations(model, seed=seed):
            scene.set_q(q)
            # Closed, parts are separated by gaps: no contact at all, not even touching.
            tol = 0.0 if label == "closed" else 1e-6
            pens = scene.penetrations(tol=tol)
            assert not pens, f"{family} seed {seed} at {label}: {pens[:3]}"
            if label == "closed":
                assert scene.min_distance(within=0.002) >= 1e-3, f"{family} seed {seed}"


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_the_check_sees_parts_pushed_into_the_carcass(family):
    """Guards the test above against a query that can see nothing: closing a part past q = 0
    drives it into the carcass, which must be reported, unless the model's filter is on.
    (Overlay fronts, because an inset door may swing inward into an empty cavity freely.)"""
    spec = ObjectSpec(family, 1, {"front_style": "overlay"})
    unfiltered = build_object(spec=spec, self_collision_filter=False)
    filtered = build_object(spec=spec)
    inward = {p.joint_name: (-0.05 if p.kind == "drawer" else -0.3)
              for p in unfiltered.movable_parts}
    scene = load_scene(unfiltered)
    for p in unfiltered.movable_parts:
        scene.set_q({**{j: 0.0 for j in inward}, p.joint_name: inward[p.joint_name]})
        assert any(p.link_name in a + b for a, b, _ in scene.penetrations(tol=1e-6)), p.link_name
    scene.set_q(inward)
    scene = load_scene(filtered)
    scene.set_q(inward)
    assert scene.penetrations(tol=0.0) == []


PROBE = """<?xml version="1.0"?>
<sdf version="1.9" xmlns:drake="http://drake.mit.edu">
  <model name="probe">
    <link name="probe">
      <pose>{x} {y} {z} 0 0 0</pose>
      <collision name="c"><geometry><box><size>0.04 0.04 0.04</size></box></geometry></collision>
    </link>
    <joint name="weld" type="fixed"><parent>world</parent><child>probe</child></joint>
  </model>
</sdf>"""


def test_filter_leaves_contact_with_other_models():
    """A gripper-like body overlapping the drawer front is in contact with it."""
    model = build_object(spec=ObjectSpec("drawer_chest", 3, {"rows": 1, "cols": 1}))
    p = model.movable_parts[0]
    x, y, z = p.p_OAxis + np.array([0.01, 0.0, 0.0])
    scene = load_scene(model, extra_sdf=PROBE.format(x=x, y=y, z=z))
    pens = scene.penetrations(tol=1e-6)
    assert any(p.link_name in a + b and "probe" in a + b for a, b, _ in pens), pens


def _random_overrides(schema: dict, rng: np.random.Generator) -> dict:
    from eqv_planner.sim.objects.params import Choice
    out = {}
    for name in rng.permutation(sorted(schema))[: int(rng.integers(1, 6))]:
        d = schema[name]
        if isinstance(d, Choice):
            out[str(name)] = d.options[int(rng.integers(len(d.options)))]
        elif d.integer:
            out[str(name)] = int(rng.integers(d.lo, d.hi + 1))
        else:
            out[str(name)] = float(rng.uniform(d.lo, d.hi))
    return out


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_no_interpenetration_with_random_overrides(family):
    """Overrides reach corners sampling rarely does (inset + flaps, extreme sizes, ...)."""
    rng = np.random.default_rng(sum(map(ord, family)))
    built = 0
    for seed in range(15):
        params = _random_overrides(FAMILIES[family].schema, rng)
        try:
            model = build_object(spec=ObjectSpec(family, seed, params),
                                 self_collision_filter=False)
        except ValueError as e:  # two overrides can conflict; that must be said, not hidden
            assert "not possible here" in str(e)
            continue
        built += 1
        scene = load_scene(model)
        for label, q in joint_configurations(model, seed=seed, n_random=3):
            scene.set_q(q)
            pens = scene.penetrations(tol=0.0 if label == "closed" else 1e-6)
            assert not pens, f"{family} {seed} {params} at {label}: {pens[:3]}"
    assert built >= 10
