"""Cloud batches of labelled clouds: part kinds and handle labels, whole clouds."""

import numpy as np
import pytest

from eqv_planner.data.dataset import Dataset
from eqv_planner.data.loader import CloudLoader


def test_cloud_loader_draws_whole_labelled_clouds(part_kind_dataset):
    ds = Dataset(part_kind_dataset)
    batch = CloudLoader(ds, clouds=3, n_points=300, seed=0).batch()
    assert batch.points.shape == batch.normals.shape == (3, 300, 3) and batch.part_kind.shape == (3, 300)
    assert batch.points.dtype == np.float32 and batch.part_kind.dtype == np.int64
    # Each point keeps its own label: look every batch point up in the clouds it may come from.
    clouds = [ds.load(e).observation for e in ds.entries]
    for points, kinds in zip(batch.points, batch.part_kind):
        o = next(o for o in clouds if np.isin(points[:5, 0], o.p_W[:, 0].astype(np.float32)).all())
        lookup = {tuple(p): k for p, k in zip(o.p_W.astype(np.float32), o.part_kind)}
        assert [lookup[tuple(p)] for p in points] == kinds.tolist()
    assert CloudLoader(ds, clouds=100, n_points=0, seed=0).batch().points.shape[0] == len(ds)
    with pytest.raises(ValueError, match="clouds=0: must be an integer >= 1"):
        CloudLoader(ds, clouds=0, n_points=10, seed=0)


def test_cloud_batches_carry_the_handle_labels_of_their_whole_clouds(part_kind_dataset):
    from eqv_planner.sim.part_geometry import handle_points

    ds = Dataset(part_kind_dataset)
    clouds = [ds.load(e).observation for e in ds.entries]
    labels = [handle_points(o.p_W, o.n_W, o.part_id) for o in clouds]
    assert sum(int(h.sum()) for h in labels) > 0  # the tiny set shows handles
    batch = CloudLoader(ds, clouds=4, n_points=300, seed=1).batch()
    assert batch.handle.shape == (4, 300) and batch.handle.dtype == bool
    for points, handle in zip(batch.points, batch.handle):
        k = next(k for k, o in enumerate(clouds) if np.isin(points[:5, 0], o.p_W[:, 0].astype(np.float32)).all())
        lookup = {tuple(p): h for p, h in zip(clouds[k].p_W.astype(np.float32), labels[k])}
        assert [lookup[tuple(p)] for p in points] == handle.tolist()
