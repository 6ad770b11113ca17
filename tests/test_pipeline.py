"""pipeline.run: the scenario data flow, deterministic for a seed."""

import textwrap

import numpy as np

from eqv_planner.pipeline import rotation_from_approach, run
from eqv_planner.scenario import load_scenario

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
    from eqv_planner.objects import ObjectSpec, build_object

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
