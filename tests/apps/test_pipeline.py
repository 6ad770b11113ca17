"""pipeline.run: the scenario data flow, deterministic for a seed."""

import textwrap

import numpy as np

from eqv_planner.apps.pipeline import rotation_from_approach, run
from eqv_planner.apps.scenario import load_scenario

TEXT = """
w2a:
  object: {family: storage_cabinet, seed: 4}
  pose: {translation: [0.1, 0.2, 0.3], rotation: !Uniform {}}
  initial_state: {mode: where2act}
  action: {primitive: pulling, part: %s, at: handle}
  seed: %d
"""


def _load(tmp_path, part, seed):
    path = tmp_path / f"s{seed}.yaml"
    path.write_text(textwrap.dedent(TEXT % (part, seed)))
    return load_scenario(filename=path)[1]


def test_same_seed_same_result_and_where2act_state(tmp_path):
    from eqv_planner.sim.objects import ObjectSpec, build_object

    model = build_object(spec=ObjectSpec(family="storage_cabinet", seed=4))
    part = model.movable_parts[0]
    a = run(scenario=_load(tmp_path, part.link_name, 1))
    b = run(scenario=_load(tmp_path, part.link_name, 1))
    assert a.initial_q == b.initial_q and a.X_WO == b.X_WO
    assert a.outcome["dq"] == b.outcome["dq"] and a.status == b.status
    limits = {p.joint_name: (p.lower, p.upper) for p in model.movable_parts}
    seen_open = False
    for seed in range(2, 8):
        r = run(scenario=_load(tmp_path, part.link_name, seed))
        assert set(r.initial_q) == set(limits)
        for name, q in r.initial_q.items():
            assert limits[name][0] <= q <= limits[name][1]
        seen_open |= any(q > 0 for q in r.initial_q.values())
        assert r.X_WO != a.X_WO  # the !Uniform rotation is drawn from the seed
    assert seen_open


def test_rotation_from_approach_is_a_rotation_with_the_asked_axes():
    rng = np.random.default_rng(0)
    for _ in range(20):
        approach, closing = rng.normal(size=3), rng.normal(size=3)
        R = rotation_from_approach(approach=approach, closing=closing)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.isclose(np.linalg.det(R), 1.0)
        np.testing.assert_allclose(R[:, 2], approach / np.linalg.norm(approach), atol=1e-12)
        assert abs(R[:, 1] @ R[:, 2]) < 1e-12
        assert R[:, 1] @ closing > 0


def test_world_frame_point_equals_object_frame_point(tmp_path):
    from pydrake.common import RandomGenerator

    text = """
    obj:
      object: {family: drawer_chest, seed: 0, params: {rows: 1, cols: 1, handle: bar_h}}
      pose: {translation: [0.4, -0.2, 0.7], rotation: !Rpy {deg: [30, -60, 10]}}
      initial_state: {mode: closed}
      action: {primitive: pulling, frame: object, point: %s, approach: [-1, 0, 0], closing: [0, 0, 1]}
    """
    from eqv_planner.sim.objects import ObjectSpec, build_object
    from eqv_planner.sim.part_geometry import part_target
    from eqv_planner.sim.scene import Scene

    scene = Scene(object_model=build_object(spec=ObjectSpec("drawer_chest", 0, {"rows": 1, "cols": 1, "handle": "bar_h"})))
    target = part_target(scene=scene, link_name="drawer_1", at="handle")
    p_O = target.X_OB_closed @ target.p_B
    path = tmp_path / "o.yaml"
    path.write_text(textwrap.dedent(text % p_O.tolist()))
    _, s_obj = load_scenario(filename=path)
    X_WO = s_obj.pose.Sample(RandomGenerator(0))
    R_WO = X_WO.rotation().matrix()
    world = textwrap.dedent(text % (X_WO @ p_O).tolist()).replace("frame: object", "frame: world")
    world = world.replace("approach: [-1, 0, 0], closing: [0, 0, 1]",
                          f"approach: {(R_WO @ [-1.0, 0, 0]).tolist()}, closing: {(R_WO @ [0, 0, 1.0]).tolist()}")
    path.write_text(world)
    _, s_world = load_scenario(filename=path)
    a, b = run(scenario=s_obj), run(scenario=s_world)
    np.testing.assert_allclose(a.action["p_W"], b.action["p_W"], atol=1e-12)
    np.testing.assert_allclose(a.action["R_WG"], b.action["R_WG"], atol=1e-12)
    assert a.success and b.success and abs(a.outcome["dq"] - b.outcome["dq"]) < 1e-9
