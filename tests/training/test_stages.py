"""The stage runners: the policy stages' batches and affordance points, and adaptive rounds."""

import dataclasses
import json
import shutil

import numpy as np
import pytest
import torch

import eqv_planner.training.stages as stages
from eqv_planner.training.config import TrainConfig
from eqv_planner.training.loop import train


def test_affordance_points_cover_the_whole_cloud():
    config = TrainConfig(primitives=["pushing", "pulling"], affordance_points=5)
    b = {"points": torch.zeros(3, 40, 3), "cloud": torch.tensor([0, 2]), "point": torch.tensor([7, 9]),
         "primitive": torch.tensor([0, 3])}
    torch.manual_seed(0)
    cloud, point, primitive = stages._affordance_points(b, config)
    # The batch's trial points first, then 5 random points of every cloud, each with a configured primitive.
    assert cloud.tolist()[:2] == [0, 2] and point.tolist()[:2] == [7, 9] and primitive.tolist()[:2] == [0, 3]
    assert cloud.tolist()[2:] == [0] * 5 + [1] * 5 + [2] * 5
    assert ((point >= 0) & (point < 40)).all() and len(set(point[2:].tolist())) > 5
    assert set(primitive[2:].tolist()) == {0, 3}  # PRIMITIVES indices of pushing, pulling
    assert stages._affordance_points(b, TrainConfig()) is None
    with pytest.raises(ValueError, match=r"train\.affordance_points=-1"):
        TrainConfig(affordance_points=-1)


def test_adaptive_rounds_append_model_chosen_interactions(dataset, tmp_path, tiny):
    from eqv_planner.data.dataset import Dataset

    data = tmp_path / "ds"
    shutil.copytree(dataset, data)
    cfg = TrainConfig(data=str(data), **{**tiny, "primitives": ["pushing", "pulling"], "steps": [4, 0, 0, 0]},
                      adaptive_rounds=1, adaptive_observations=1)
    train(config=cfg, out=tmp_path / "run", progress=False)
    ds = Dataset(data)
    kinds = [r["kind"] for r in ds.meta["runs"]]
    assert kinds == ["random", "adaptive", "adaptive"]  # one round, one run per primitive
    assert len(ds) == 6 + 2
    # A resumed training knows the round is done, and a repeated round collects nothing twice.
    assert torch.load(tmp_path / "run/train_state.pt", weights_only=True)["adaptive_done"] == 1
    from eqv_planner.data.adaptive import collect_adaptive
    from eqv_planner.data.collect import CollectConfig

    again = collect_adaptive(out=data, config=CollectConfig(observations=1, seed=10_000), primitive="pushing",
                             score_fn=lambda obs, idx, R, primitive: np.ones(len(idx)))
    assert again.units_written == 0 and again.units_skipped == 1 and again.run == 1
    assert len(Dataset(data)) == 8 and len(Dataset(data).meta["runs"]) == 3
    # A training that goes on from this one (warm start) with its own adaptive seed adds new rounds.
    cont = TrainConfig(**{**dataclasses.asdict(cfg), "init_from": str(tmp_path / "run/checkpoint.pt"),
                          "adaptive_seed": 20_000})
    train(config=cont, out=tmp_path / "run2", progress=False)
    ds = Dataset(data)
    assert [r["kind"] for r in ds.meta["runs"]] == ["random"] + ["adaptive"] * 4 and len(ds) == 10
    assert [r["config"]["seed"] for r in ds.meta["runs"][3:]] == [20_000, 20_001]


def test_an_adaptive_round_collects_under_its_datas_physics(dataset, tmp_path, monkeypatch, tiny):
    """The trials an adaptive round appends are labelled under the physics the data's runs were
    collected with (here friction 4), not the defaults."""
    from types import SimpleNamespace

    import eqv_planner.data.adaptive as adaptive
    from eqv_planner.sim.scene import PhysicsConfig

    data = tmp_path / "ds"
    shutil.copytree(dataset, data)
    meta = json.loads((data / "dataset.json").read_text())
    for run in meta["runs"]:
        run["config"]["physics"]["friction"] = 4.0
    (data / "dataset.json").write_text(json.dumps(meta))
    configs = []
    monkeypatch.setattr(adaptive, "collect_adaptive",
                        lambda **kw: configs.append(kw["config"]) or SimpleNamespace(units_skipped=0))
    cfg = TrainConfig(data=str(data), **{**tiny, "primitives": ["pushing", "pulling"]}, adaptive_observations=1)
    stages.adaptive_round(model=None, config=cfg, round_index=0, device="cpu")
    assert [c.physics for c in configs] == [PhysicsConfig(friction=4.0)] * 2


def test_invalid_trials_are_critic_negatives_only_when_asked(dataset, tmp_path, monkeypatch, tiny):
    """Training batches take invalid trials as negatives with invalid_as_negative; validation
    never does (its F1 stays comparable between runs)."""
    from eqv_planner.data.loader import BalancedLoader

    made = []

    class Recording(BalancedLoader):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append((kwargs["invalid_as_negative"], len(self.negatives)))

    monkeypatch.setattr(stages, "BalancedLoader", Recording)
    negatives = {}
    for flag in (False, True):
        made.clear()
        train(config=TrainConfig(data=str(dataset), **{**tiny, "steps": [2, 0, 0, 0]}, invalid_as_negative=flag),
              out=tmp_path / f"run_{flag}", progress=False)
        (val_flag, _), (train_flag, negatives[flag]) = made[0], made[1]
        assert val_flag is False and train_flag is flag
    assert negatives[True] > negatives[False]  # the invalid trials joined the negatives


def test_the_training_loader_takes_the_configs_flip_fraction(dataset, tmp_path, monkeypatch, tiny):

    seen = []

    class Recording(stages.BalancedLoader):
        def __init__(self, *args, **kwargs):
            seen.append(kwargs.get("flip_fraction"))
            super().__init__(*args, **kwargs)

    monkeypatch.setattr(stages, "BalancedLoader", Recording)
    train(config=TrainConfig(data=str(dataset), flip_fraction=0.2, **{**tiny, "steps": [1, 0, 0, 0]}),
          out=tmp_path / "a", progress=False)
    assert seen and set(seen) == {0.2}
