"""Where2Act's initial joint state: all closed half the time, else each joint closed or uniform."""

from __future__ import annotations

import numpy as np
import pytest

from eqv_planner.sim.objects import ObjectSpec, build_object, sample_initial_q


@pytest.fixture(scope="module")
def chest():
    model = build_object(spec=ObjectSpec("drawer_chest", 1, {"rows": 4, "cols": 1}))
    assert len(model.movable_parts) == 4
    return model


def test_statistics(chest):
    rng = np.random.default_rng(0)
    n = 4000
    draws = [sample_initial_q(model=chest, rng=rng) for _ in range(n)]
    parts = chest.movable_parts
    assert all(set(q) == {p.joint_name for p in parts} for q in draws)
    for p in parts:
        values = np.array([q[p.joint_name] for q in draws])
        assert np.all((values >= p.lower) & (values <= p.upper))
        opened = values[values > 0]
        # Open only outside the all-closed branch, then half the time: 1/4 overall.
        assert abs(len(opened) / n - 0.25) < 4 * np.sqrt(0.25 * 0.75 / n)
        # ... and then uniform over the range.
        assert abs(opened.mean() - p.upper / 2) < 0.05 * p.upper
        assert abs(np.mean(opened < p.upper / 4) - 0.25) < 0.05
    all_closed = np.mean([all(v == 0.0 for v in q.values()) for q in draws])
    expected = 0.5 + 0.5 * 0.5 ** len(parts)  # the all-closed branch, or every joint closed
    assert abs(all_closed - expected) < 4 * np.sqrt(expected * (1 - expected) / n)


def test_reproducible_and_bounds(chest):
    a = [sample_initial_q(model=chest, rng=np.random.default_rng(3)) for _ in range(2)]
    assert a[0] == a[1]
    rng = np.random.default_rng(1)
    assert all(v == 0 for v in sample_initial_q(model=chest, rng=rng, all_closed_prob=1.0).values())
    with pytest.raises(ValueError, match="all_closed_prob=1.5"):
        sample_initial_q(model=chest, rng=rng, all_closed_prob=1.5)
