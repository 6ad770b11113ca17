"""The shipped configs load with their schemas, and the two-leg release recipe hangs together."""

from pathlib import Path

import pytest
from pydrake.common.yaml import yaml_load_typed

from eqv_planner.data.collect import CollectConfig, load_collect_config
from eqv_planner.train import TrainConfig

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
SHIPPED = CONFIGS.parent / "models" / "eqvafford_pushpull_z" / "checkpoint.pt"


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.yaml")), ids=lambda p: p.name)
def test_config_loads(path):
    if path.name.startswith("train_"):
        config = yaml_load_typed(schema=TrainConfig, filename=str(path))
        assert config.data.startswith("data/") and config.steps[0] > 0
    else:
        # A policy checkpoint is made by an earlier step (runs/ is not in the repo): the shipped
        # one stands in for it, so the rest of the config is still checked.
        yaml = path.read_text()
        overrides = {"policy": str(SHIPPED)} if "\npolicy:" in yaml else None
        assert isinstance(load_collect_config(path=str(path), overrides=overrides), CollectConfig)


def test_the_onpolicy_leg_is_chosen_by_the_first_leg():
    collect = yaml_load_typed(schema=CollectConfig, filename=str(CONFIGS / "collect_onpolicy_z.yaml"))
    train = yaml_load_typed(schema=TrainConfig, filename=str(CONFIGS / "train_eqvafford_pushpull_z_op.yaml"))
    seeds = {load_collect_config(path=str(CONFIGS / f"collect_{n}.yaml")).seed for n in ("pushpull_z", "pull_z_extra")}
    # scripts/release.sh trains the first leg into runs/eqvafford_z; it picks the trials and the
    # on-policy leg goes on from it.
    assert collect.policy == train.init_from == "runs/eqvafford_z/checkpoint.pt"
    assert collect.seed not in seeds and collect.primitives == train.primitives


@pytest.mark.parametrize("model", ["eqvafford", "where2act"])
def test_second_leg_goes_on_from_the_first(model):
    leg1 = yaml_load_typed(schema=TrainConfig, filename=str(CONFIGS / f"train_{model}_pushpull_z.yaml"))
    leg2 = yaml_load_typed(schema=TrainConfig, filename=str(CONFIGS / f"train_{model}_pushpull_z_r3.yaml"))
    assert leg1.model == leg2.model == model and not leg1.init_from
    # scripts/release.sh trains leg 1 into runs/<model>_z; scripts/pull_leg.sh starts leg 2 from it.
    assert leg2.init_from == f"runs/{model}_z/checkpoint.pt"
    # Its adaptive rounds must not have leg 1's seeds, or they would be taken as already collected.
    seeds = lambda c: {c.adaptive_seed + 97 * r + k for r in range(c.adaptive_rounds) for k in range(len(c.primitives))}  # noqa: E731
    assert leg2.adaptive_rounds > 0 and not seeds(leg1) & seeds(leg2)


def test_the_extra_pulls_are_new_units():
    base = load_collect_config(path=str(CONFIGS / "collect_pushpull_z.yaml"))
    extra = load_collect_config(path=str(CONFIGS / "collect_pull_z_extra.yaml"))
    # Units are seeded by (seed, index): another seed, other units.
    assert extra.seed != base.seed and extra.primitives == ["pulling"] and extra.split == base.split == "train"
