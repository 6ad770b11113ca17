import pytest
from dataset_helpers import SMALL

from eqv_planner.data.collect import CollectConfig
from eqv_planner.data.dataset import Dataset
from eqv_planner.data.run import collect


@pytest.fixture(scope="session")
def serial_dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial") / "ds"
    collect(config=CollectConfig(**SMALL), out=out, executor="serial", progress=False)
    return Dataset(out)
