"""Balanced batches, flipped negatives, and the online adaptive collection API."""

import shutil

import numpy as np
import pytest
from dataset_helpers import SMALL

from eqv_planner.data.adaptive import collect_adaptive, propose_adaptive
from eqv_planner.data.collect import CollectConfig
from eqv_planner.data.dataset import Dataset
from eqv_planner.data.loader import FLIP_G, BalancedLoader
from eqv_planner.data.records import SOURCES
from eqv_planner.types import PRIMITIVES


def test_batches_are_balanced_and_consistent(serial_dataset):
    loader = BalancedLoader(serial_dataset, batch_size=32, seed=0)
    observations = [serial_dataset.load(e).observation for e in serial_dataset.entries]
    assert len({o.X_WC.tobytes() for o in observations}) == len(observations)
    labels = []
    for _ in range(5):
        b = loader.batch()
        U = b.points.shape[0]
        assert b.points.shape == (U, 2048, 3) and b.points.dtype == np.float32
        assert b.cloud_index.max() < U and len(b.label) == 32
        labels.append(b.label)
        # Each interaction's point is the stored point of its own cloud.
        np.testing.assert_allclose(b.points[b.cloud_index, b.point_index], b.p_W, atol=1e-6)
        for c in range(U):  # each cloud comes with its own camera
            obs = next(o for o in observations if np.array_equal(o.p_W.astype(np.float32), b.points[c]))
            np.testing.assert_array_equal(b.X_WC[c], obs.X_WC)
    assert np.mean(np.concatenate(labels)) == pytest.approx(0.5)
    # Only the shards the batches needed were read.
    assert len(loader.dataset._cache) <= len(serial_dataset)


def test_flipped_negatives_reverse_the_approach(serial_dataset):
    b = BalancedLoader(serial_dataset, batch_size=16, flip_negatives=True, seed=1).batch()
    assert b.flipped.sum() == 8 and np.all(b.label[b.flipped] == 0)
    pos = np.flatnonzero(~b.flipped & (b.label == 1))
    flip = np.flatnonzero(b.flipped)
    np.testing.assert_allclose(b.R_WG[flip], b.R_WG[pos[: len(flip)]] @ FLIP_G)
    np.testing.assert_allclose(b.R_WG[flip][:, :, 2], -b.R_WG[pos[: len(flip)]][:, :, 2])
    assert np.allclose(np.linalg.det(b.R_WG[flip]), 1.0)


def test_primitive_filter_and_errors(serial_dataset):
    loader = BalancedLoader(serial_dataset, batch_size=8, primitives=["pushing", "pushing-left"],
                            invalid_as_negative=True)
    b = loader.batch()
    assert set(PRIMITIVES[p] for p in b.primitive) <= {"pushing", "pushing-left"}
    with pytest.raises(ValueError, match="primitives="):
        BalancedLoader(serial_dataset, primitives=["poke"])
    with pytest.raises(ValueError, match="positive_fraction"):
        BalancedLoader(serial_dataset, positive_fraction=1.0)


def test_adaptive_proposals_follow_the_score(serial_dataset):
    unit = serial_dataset.load(serial_dataset.entries[0])
    obs = unit.observation
    target = int(np.unique(obs.part_id[obs.movable])[0])

    def score(o, idx, R, primitive):  # likes one part, approached against the normal
        facing = np.einsum("ij,ij->i", o.n_W[idx], R[:, :, 2]) < 0
        return np.where((o.part_id[idx] == target) & facing, 1.0, 0.0)

    actions = propose_adaptive(observation=obs, score_fn=score, primitive="pulling", n=20,
                               rng=np.random.default_rng(0))
    assert len(actions) == 20
    for k, action, source in actions:
        assert obs.part_id[k] == target and source == "adaptive" and action.primitive == "pulling"
        assert action.R_WG[:, 2] @ obs.n_W[k] < 0
    with pytest.raises(ValueError, match="score_fn returned"):
        propose_adaptive(observation=obs, score_fn=lambda o, i, R, p: np.zeros(3), primitive="pulling", n=2,
                         rng=np.random.default_rng(0))


def test_collect_adaptive_appends_a_run(serial_dataset, tmp_path):
    root = tmp_path / "ds"
    shutil.copytree(serial_dataset.root, root)

    def score(o, idx, R, primitive):
        return np.clip(-np.einsum("ij,ij->i", o.n_W[idx], R[:, :, 2]), 0.0, 1.0)

    summary = collect_adaptive(out=root, config=CollectConfig(observations=2, interactions=6, seed=11),
                               score_fn=score, primitive="pushing")
    assert summary.units_written == 2 and summary.interactions == 12
    ds = Dataset(root)
    ds.check()
    assert ds.meta["runs"][-1]["kind"] == "adaptive" and len(ds) == SMALL["observations"] + 2
    new = [e for e in ds.entries if e.run == summary.run]
    for e in new:
        inter = ds.load(e).interactions
        assert set(inter["source"]) == {SOURCES.index("adaptive")}
        assert set(inter["primitive"]) == {PRIMITIVES.index("pushing")}


def test_cloud_batches_with_subsampled_points(serial_dataset):
    loader = BalancedLoader(serial_dataset, batch_size=24, clouds_per_batch=2, n_points=512, flip_negatives=True,
                            seed=3)
    b = loader.batch()
    assert b.points.shape[1] == 512 and b.points.shape[0] <= 2
    assert len(b.label) == 24 and b.label.mean() == pytest.approx(0.5)
    np.testing.assert_allclose(b.points[b.cloud_index, b.point_index], b.p_W, atol=1e-6)
    for c in range(b.points.shape[0]):  # positives and negatives share their cloud
        assert set(b.label[b.cloud_index == c]) == {0.0, 1.0}


def test_flip_fraction_sets_the_share_of_flipped_negatives_in_cloud_batches(serial_dataset):
    def flipped_share(fraction, seed=0):
        loader = BalancedLoader(serial_dataset, batch_size=64, clouds_per_batch=2, flip_negatives=True, seed=seed,
                                invalid_as_negative=True, flip_fraction=fraction)
        batches = [loader.batch() for _ in range(30)]
        negatives = sum(int((b.label == 0).sum()) for b in batches)
        return sum(int(b.flipped.sum()) for b in batches) / negatives

    # Clouds without real negatives fall back to flips, so the share is at least the fraction.
    low, default, high = flipped_share(0.1), flipped_share(0.5), flipped_share(1.0)
    assert 0.05 < low < 0.25 and 0.4 < default < 0.65 and high == 1.0
    for bad, message in ((0.0, r"flip_fraction=0.0: must be a number in \(0, 1\]"), (True, "flip_fraction=True"),
                         (1.5, "flip_fraction=1.5")):
        with pytest.raises(ValueError, match=message):
            BalancedLoader(serial_dataset, batch_size=64, clouds_per_batch=2, flip_fraction=bad)
    with pytest.raises(ValueError, match="applies to cloud batches"):
        BalancedLoader(serial_dataset, batch_size=64, flip_fraction=0.2)
