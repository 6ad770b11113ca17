import numpy as np
import pytest
from part_kind_runs import SHIPPED, TINY

from eqv_planner.data.collect import CollectConfig
from eqv_planner.data.run import collect
from eqv_planner.sim.objects import ObjectSpec, build_object
from eqv_planner.sim.scene import Scene
from eqv_planner.training.config import TrainConfig
from eqv_planner.training.loop import train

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


# The part-kind head and its handle output, trained once on a tiny real dataset (tests/part_kind_runs.py).

@pytest.fixture(scope="session")
def part_kind_dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("part_kind") / "ds"
    collect(config=CollectConfig(observations=8, interactions=8, seed=5), out=out, executor="serial", progress=False)
    return out


@pytest.fixture(scope="session")
def head_run(part_kind_dataset, tmp_path_factory):
    """The shipped release, warm-started, with 20 part-kind steps and no policy step."""
    out = tmp_path_factory.mktemp("part_kind_run") / "run"
    cfg = TrainConfig(data=str(part_kind_dataset), init_from=str(SHIPPED), steps=[0, 0, 0, 0], part_kind_steps=20,
                      checkpoint_every_s=0.0, lr=3e-3, **TINY)
    train(config=cfg, out=out, progress=False)
    return out, cfg


@pytest.fixture(scope="session")
def handle_run(part_kind_dataset, head_run, tmp_path_factory):
    """head_run's checkpoint with 20 handle steps on whole clouds (handles are 0.7 % of the points)."""
    out = tmp_path_factory.mktemp("handle_run") / "run"
    cfg = TrainConfig(data=str(part_kind_dataset), init_from=str(head_run[0] / "checkpoint.pt"), steps=[0, 0, 0, 0],
                      handle_steps=20, checkpoint_every_s=0.0, lr=1e-2, **{**TINY, "n_points": 0})
    train(config=cfg, out=out, progress=False)
    return out, cfg
