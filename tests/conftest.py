import numpy as np
import pytest

from eqv_planner.sim.objects import ObjectSpec, build_object
from eqv_planner.sim.scene import Scene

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


@pytest.fixture
def task_success_calls():
    """evaluation.protocol.task_success with 4 proposals (fast), each call's keyword arguments
    recorded (config: the EvalConfig the CLI's flags filled). Its own patch, so a test's
    monkeypatch.undo() leaves it in place."""
    import eqv_planner.evaluation.protocol as protocol

    calls = []
    real = protocol.task_success
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(protocol, "task_success", lambda **kw: calls.append(kw) or real(**{**kw, "proposals": 4}))
        yield calls
