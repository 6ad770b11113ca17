import numpy as np
import pytest

from eqv_planner.objects import ObjectSpec, build_object
from eqv_planner.scene import Scene

# One drawer with a horizontal bar handle; one side-hinged door with a vertical bar handle.
DRAWER_SPEC = ObjectSpec(family="drawer_chest", seed=0, params={"rows": 1, "cols": 1, "handle": "bar_h"})


@pytest.fixture(scope="session")
def drawer_model():
    return build_object(spec=DRAWER_SPEC)


@pytest.fixture(scope="session")
def drawer_scene(drawer_model):
    return Scene(object_model=drawer_model)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
