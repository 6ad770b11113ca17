"""The benchmark split file and the z / so3 settings."""

import json

import numpy as np
import pytest

from eqv_planner.data.split import (
    TEST_CATEGORIES,
    TRAIN_CATEGORIES,
    load_split,
    make_split,
    sample_object_pose,
    split_path,
    split_text,
)
from eqv_planner.sim.objects import FAMILIES, build_object


def test_committed_split_is_the_generated_one():
    assert split_path().read_text() == split_text(make_split())


def test_split_is_disjoint_and_shaped_like_where2act():
    split = load_split()
    keys = {name: {(s.family, s.seed) for s in split.specs(name)} for name in split.splits}
    assert not keys["train"] & keys["test_shapes"]
    assert not (keys["train"] | keys["test_shapes"]) & keys["test_cats"]
    assert {f for f, _ in keys["train"]} == {f for f, _ in keys["test_shapes"]} == set(TRAIN_CATEGORIES)
    assert {f for f, _ in keys["test_cats"]} == set(TEST_CATEGORIES)
    assert len(TRAIN_CATEGORIES) + len(TEST_CATEGORIES) == len(FAMILIES)
    counts = {name: len(v) for name, v in keys.items()}
    assert counts["train"] >= 500 and counts["test_shapes"] >= 150 and counts["test_cats"] >= 150
    assert all(len(v) == len(split.specs(k)) for k, v in keys.items())  # no duplicates


def test_every_listed_spec_builds():
    split = load_split()
    for name in split.splits:
        for spec in split.specs(name):
            model = build_object(spec=spec)
            assert model.movable_parts, spec


def test_bad_split_requests(tmp_path):
    split = load_split()
    with pytest.raises(ValueError, match="split='val'"):
        split.specs("val")
    with pytest.raises(ValueError, match="index=9999"):
        split.spec("train", 9999)
    bad = tmp_path / "s.json"
    bad.write_text(json.dumps({"version": 99, "splits": {}}))
    with pytest.raises(ValueError, match="version 99"):
        load_split(path=bad)


def test_settings():
    rng = np.random.default_rng(0)
    z_axes, tilts = [], []
    for _ in range(200):
        Xz = sample_object_pose(setting="z", rng=rng)
        z_axes.append(Xz.rotation().matrix()[:, 2])
        Xs = sample_object_pose(setting="so3", rng=rng)
        tilts.append(Xs.rotation().matrix()[2, 2])
        assert np.all(np.abs(Xs.translation()) <= 1.0)
    np.testing.assert_allclose(z_axes, np.tile([0, 0, 1.0], (200, 1)), atol=1e-12)
    # Uniform SO(3): the body z axis' world-z component is uniform on [-1, 1].
    assert abs(np.mean(tilts)) < 0.1 and 0.25 < np.var(tilts) < 0.42
    with pytest.raises(ValueError, match="setting='xy'"):
        sample_object_pose(setting="xy", rng=rng)
