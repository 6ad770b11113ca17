"""ObjectSpec -> ObjectModel: determinism, overrides, errors, and the labels' structure."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys

import numpy as np
import pytest
from objects_drake import SEEDS

from eqv_planner.sim.objects import FAMILIES, ObjectSpec, build_object
from eqv_planner.sim.objects.params import Choice

FAMILY_NAMES = sorted(FAMILIES)
HINGE_AXES = {"left": (0, 0, -1), "right": (0, 0, 1), "bottom": (0, 1, 0), "top": (0, -1, 0)}


def _same_model(a, b):
    assert a.sdf == b.sdf
    assert a.model_name == b.model_name and a.params == b.params
    np.testing.assert_array_equal(a.size_O, b.size_O)
    assert len(a.parts) == len(b.parts)
    for p, q in zip(a.parts, b.parts):
        for f in ("part_id", "link_name", "kind", "joint_name", "joint_kind", "lower", "upper",
                  "damping", "friction", "hinge_side", "handle"):
            assert getattr(p, f) == getattr(q, f), f
        for f in ("axis_O", "p_OAxis"):
            np.testing.assert_array_equal(getattr(p, f), getattr(q, f))


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_same_spec_same_object_and_seeds_differ(family):
    sdfs = set()
    for seed in range(10):
        a = build_object(spec=ObjectSpec(family, seed))
        _same_model(a, build_object(spec=ObjectSpec(family, seed)))
        sdfs.add(a.sdf)
    assert len(sdfs) == 10


def test_same_sdf_in_a_fresh_process_with_another_hash_seed():
    specs = [ObjectSpec(f, 4, {}) for f in FAMILY_NAMES]
    here = [hashlib.sha256(build_object(spec=s).sdf.encode()).hexdigest() for s in specs]
    code = ("import hashlib; from eqv_planner.sim.objects import build_object, ObjectSpec;"
            f"print(' '.join(hashlib.sha256(build_object(spec=ObjectSpec(f, 4)).sdf.encode())"
            f".hexdigest() for f in {FAMILY_NAMES!r}))")
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == here


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_resolved_params_reproduce_the_object(family):
    for seed in range(5):
        a = build_object(spec=ObjectSpec(family, seed))
        b = build_object(spec=ObjectSpec(family, seed, dict(a.params)))
        assert b.sdf.replace(b.model_name, a.model_name) == a.sdf


def test_an_override_leaves_the_other_sampled_values_alone():
    for family in FAMILY_NAMES:
        name = "handle" if "handle" in FAMILIES[family].schema else "gap"
        base = build_object(spec=ObjectSpec(family, 2))
        choice = FAMILIES[family].schema[name]
        value = (choice.options[-1] if isinstance(choice, Choice) else 0.005)
        other = build_object(spec=ObjectSpec(family, 2, {name: value}))
        assert other.params[name] == value
        assert {k: v for k, v in other.params.items() if k != name} == {
            k: v for k, v in base.params.items() if k != name}


@pytest.mark.parametrize("family", FAMILY_NAMES)
def test_structure_of_parts(family):
    for seed in SEEDS:
        m = build_object(spec=ObjectSpec(family, seed))
        assert m.model_name == f"{family}_{seed}"
        assert m.parts[0].kind == "fixed" and m.parts[0].part_id == 0
        assert m.parts[0].link_name == m.base_link
        assert [p.part_id for p in m.parts] == list(range(len(m.parts)))
        assert len({p.link_name for p in m.parts}) == len(m.parts)
        assert len({p.joint_name for p in m.movable_parts}) == len(m.movable_parts)
        assert m.movable_parts, f"{family} seed {seed} has no movable part"
        assert m.sdf.count("<collision") <= 64, "keep contact queries fast"
        assert "<drake:ignored_collision_filter_group>" in m.sdf
        assert 'type="fixed"' not in m.sdf  # the scene welds the base link
        for p in m.movable_parts:
            assert p.handle in ("bar_h", "bar_v", "knob", "none")
            assert np.linalg.norm(p.axis_O) == pytest.approx(1.0)
            assert p.lower == 0.0 and p.damping >= 0 and p.friction >= 0
            if p.kind == "drawer":
                assert p.joint_kind == "prismatic" and p.hinge_side is None
                np.testing.assert_array_equal(p.axis_O, [1, 0, 0])
                assert 0.05 < p.upper <= 0.9 * m.params["depth"]
            else:
                assert p.kind == "door" and p.joint_kind == "revolute"
                np.testing.assert_array_equal(p.axis_O, HINGE_AXES[p.hinge_side])
                assert 1.4 <= p.upper <= 2.0
        assert np.all(m.size_O > 0.1)
        assert m.size_O[0] >= m.params["depth"] - 1e-9
        assert m.size_O[1] >= m.params["width"] - 1e-9


def test_families_and_their_documented_parameters():
    assert set(FAMILIES) >= {
        "storage_cabinet", "drawer_chest", "wardrobe", "refrigerator", "microwave", "safe",
        "oven", "dishwasher", "table_with_drawers", "washing_machine"}
    for name, fam in FAMILIES.items():
        for param in fam.schema:
            assert param in fam.doc, f"{name} does not document {param}"


def test_family_specifics():
    for seed in SEEDS:
        assert {p.hinge_side for p in build_object(
            spec=ObjectSpec("oven", seed)).movable_parts if p.kind == "door"} == {"bottom"}
        (door,) = build_object(spec=ObjectSpec("dishwasher", seed)).movable_parts
        assert door.hinge_side == "bottom"
        (door,) = build_object(spec=ObjectSpec("microwave", seed)).movable_parts
        assert door.hinge_side in ("left", "right")
        (door,) = build_object(spec=ObjectSpec("safe", seed)).movable_parts
        assert door.handle == "knob" and door.damping >= 2.0 and door.friction >= 2.0
        kinds = [p.kind for p in build_object(spec=ObjectSpec("table_with_drawers", seed)).parts]
        assert set(kinds[1:]) == {"drawer"}
        kinds = [p.kind for p in build_object(spec=ObjectSpec("washing_machine", seed)).parts]
        assert sorted(kinds[1:]) == ["door", "drawer"]
    mixed = [build_object(spec=ObjectSpec("storage_cabinet", s, {"part_kinds": "mixed"}))
             for s in range(40)]
    assert any({p.kind for p in m.movable_parts} == {"door", "drawer"} for m in mixed)
    flaps = [build_object(spec=ObjectSpec("storage_cabinet", s, {"flaps": True, "rows": 1,
                                                                "cols": 3})) for s in range(20)]
    assert {"top", "bottom"} & {p.hinge_side for m in flaps for p in m.movable_parts}


def test_single_drawer_and_single_door_specs():
    for seed in SEEDS:
        (drawer,) = build_object(spec=ObjectSpec(
            "drawer_chest", seed, {"rows": 1, "cols": 1, "handle": "bar_h"})).movable_parts
        assert drawer.kind == "drawer" and drawer.handle == "bar_h"
        for hinge in ("left", "right"):  # storage_cabinet's docstring: exactly one side-hinged door
            (door,) = build_object(spec=ObjectSpec("storage_cabinet", seed, {
                "rows": 1, "cols": 1, "part_kinds": "doors", "flaps": False, "handle": "bar_v",
                "hinge": hinge})).movable_parts
            assert door.kind == "door" and door.hinge_side == hinge and door.handle == "bar_v"
        for spec in (ObjectSpec("wardrobe", seed, {"cols": 1, "drawer_rows": 0}),
                     ObjectSpec("refrigerator", seed, {"layout": "single"}),
                     ObjectSpec("safe", seed, {"handle": "bar_v"})):
            (door,) = build_object(spec=spec).movable_parts
            assert door.hinge_side in ("left", "right")
        (door,) = build_object(spec=ObjectSpec("oven", seed, {"drawer": False})).movable_parts
        assert door.hinge_side == "bottom"


def test_overrides_are_applied():
    m = build_object(spec=ObjectSpec("drawer_chest", 5, {"rows": 3, "cols": 2, "width": 0.9,
                                                         "drawer_friction": 0.0}))
    assert len(m.movable_parts) == 6 and m.params["width"] == 0.9
    assert all(p.friction == 0.0 for p in m.movable_parts)
    assert "<drake:controller_gains" not in m.sdf and "<effort>0</effort>" in m.sdf
    m = build_object(spec=ObjectSpec("storage_cabinet", 5, {"rows": 2, "cols": 2,
                                                            "part_kinds": "drawers"}))
    assert [p.kind for p in m.movable_parts] == ["drawer"] * 4
    m = build_object(spec=ObjectSpec("wardrobe", 3, {"cols": 2, "door_upper": 1.5}))
    assert sorted(p.hinge_side for p in m.movable_parts if p.kind == "door") == ["left", "right"]
    assert all(p.upper == 1.5 for p in m.movable_parts if p.kind == "door")


@pytest.mark.parametrize("spec, words", [
    (ObjectSpec("cupboard", 0), ["cupboard", "valid families", "drawer_chest"]),
    (ObjectSpec("drawer_chest", 0, {"colour": "red"}), ["colour", "valid parameters", "rows"]),
    (ObjectSpec("drawer_chest", 0, {"rows": 9}), ["rows=9", "integer in [1, 6]"]),
    (ObjectSpec("drawer_chest", 0, {"rows": 2.0}), ["rows=2.0", "integer"]),
    (ObjectSpec("drawer_chest", 0, {"rows": True}), ["rows=True", "integer"]),
    (ObjectSpec("drawer_chest", 0, {"handle": "hook"}), ["handle='hook'", "bar_h", "knob"]),
    (ObjectSpec("drawer_chest", 0, {"graduated": 1}), ["graduated=1", "False", "True"]),
    (ObjectSpec("drawer_chest", 0, {"width": float("nan")}), ["width=nan", "[0.4, 1.2]"]),
    (ObjectSpec("safe", 0, {"gap": 0.02}), ["gap=0.02", "[0.002, 0.006]"]),
    (ObjectSpec("drawer_chest", 0, {"cols": 3, "width": 0.45}), ["cols=3", "width"]),
    (ObjectSpec("refrigerator", 0, {"layout": "side_by_side", "width": 0.6}),
     ["layout='side_by_side'", "width"]),
    (ObjectSpec("drawer_chest", -1), ["seed=-1", "non-negative"]),
    (ObjectSpec("drawer_chest", 0, [("rows", 1)]), ["params", "dict"]),
])
def test_bad_input_raises_naming_field_and_allowed_values(spec, words):
    with pytest.raises(ValueError) as err:
        build_object(spec=spec)
    for w in words:
        assert w in str(err.value), (w, str(err.value))


def test_overrides_never_fail_for_some_seeds_only():
    """One override plus sampled values always works (constraints bend the sampled side)."""
    for family, params in [("drawer_chest", {"cols": 3}), ("drawer_chest", {"width": 0.4}),
                           ("drawer_chest", {"rows": 6}), ("storage_cabinet", {"cols": 3}),
                           ("storage_cabinet", {"rows": 4}), ("storage_cabinet", {"height": 0.4}),
                           ("refrigerator", {"layout": "side_by_side"}),
                           ("refrigerator", {"width": 0.55}), ("oven", {"drawer": True}),
                           ("table_with_drawers", {"cols": 3}),
                           ("washing_machine", {"door_size": 0.37})]:
        for seed in range(15):
            m = build_object(spec=ObjectSpec(family, seed, params))
            for k, v in params.items():
                assert m.params[k] == v
