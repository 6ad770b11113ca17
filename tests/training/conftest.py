import pytest

from eqv_planner.data.collect import CollectConfig
from eqv_planner.data.run import collect


@pytest.fixture(scope="session")
def dataset(tmp_path_factory):
    """A tiny real dataset: 6 observations of 16 trials each."""
    out = tmp_path_factory.mktemp("train") / "ds"
    collect(config=CollectConfig(observations=6, interactions=16, seed=3), out=out, executor="serial", progress=False)
    return out


@pytest.fixture
def tiny():
    """A TrainConfig's fields for a run of a few steps on `dataset`: every stage in a few seconds."""
    return dict(steps=[4, 2, 2, 1], batch_size=16, clouds_per_batch=2, n_points=256, val_every=2, val_batches=1,
                proposals=4, primitives=["pushing", "pulling", "pushing-left", "pushing-up", "pulling-up",
                                         "pulling-left"])
