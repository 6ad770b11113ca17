"""The one typed config loader (eqv_planner.config), the shipped configs loading with their schemas,
and the two-leg release recipe hanging together."""

from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar, List, Optional

import pytest
from pydrake.common.yaml import yaml_load_typed

from eqv_planner.config import load_config
from eqv_planner.data.collect import CollectConfig, load_collect_config
from eqv_planner.training.config import load_train_config

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
SHIPPED = CONFIGS.parent / "models" / "eqvafford_pushpull_z" / "checkpoint.pt"


@pytest.mark.parametrize("path", sorted(CONFIGS.glob("*.yaml")), ids=lambda p: p.name)
def test_config_loads(path):
    if path.name.startswith("train_"):
        config = load_train_config(path=path)  # as `eqv-planner train --config` reads it, checks included
        # Release 2's recipes name no dataset: scripts/release2.sh gives theirs, in the cache (--data).
        assert config.data.startswith("data/") or (path.name.startswith("train_v2_") and config.data == "")
        assert config.steps[0] > 0 or config.part_kind_steps > 0 or config.handle_steps > 0
    else:
        # A policy checkpoint is made by an earlier step (runs/ is not in the repo): the shipped
        # one stands in for it, so the rest of the config is still checked.
        yaml = path.read_text()
        overrides = {"policy": str(SHIPPED)} if "\npolicy:" in yaml else None
        assert isinstance(load_collect_config(path=str(path), overrides=overrides), CollectConfig)


def test_the_onpolicy_leg_is_chosen_by_the_model_it_goes_on_from():
    collect = yaml_load_typed(schema=CollectConfig, filename=str(CONFIGS / "collect_onpolicy_z.yaml"))
    train = load_train_config(path=CONFIGS / "train_eqvafford_pushpull_z_op.yaml")
    seeds = {yaml_load_typed(schema=CollectConfig, filename=str(CONFIGS / f"collect_{n}.yaml")).seed
             for n in ("pushpull_z", "pull_z_extra")}
    # scripts/release.sh trains the first leg into runs/eqvafford_z; its own choices are the leg's trials.
    assert collect.policy == train.init_from == "runs/eqvafford_z/checkpoint.pt"
    assert collect.seed not in seeds and collect.primitives == train.primitives
    script = (CONFIGS.parent / "scripts" / "onpolicy_leg.sh").read_text()
    assert "config=configs/collect_onpolicy_z.yaml; suffix=_op;" in script


def test_the_first_baseline_leg_builds_the_architecture_it_was_trained_with():
    from eqv_planner.learning.checkpoint import load_checkpoint
    from eqv_planner.training.config import model_config_dict

    leg1 = load_train_config(path=CONFIGS / "train_where2act_pushpull_z.yaml")
    v2 = load_train_config(path=CONFIGS / "train_where2act_pushpull_z_v2.yaml")
    shipped, _ = load_checkpoint(path=CONFIGS.parent / "models" / "where2act_pushpull_z" / "checkpoint.pt")
    # The shipped baseline is v2's; the first leg ran before point_input existed (built as "none")
    # and is otherwise the same architecture.
    assert model_config_dict(v2) == shipped.config.to_dict()
    assert model_config_dict(leg1) == {**shipped.config.to_dict(),
                                       "backbone": {**shipped.config.to_dict()["backbone"], "point_input": "none"}}


@pytest.mark.parametrize("model", ["eqvafford", "where2act"])
def test_second_leg_goes_on_from_the_first(model):
    leg1 = load_train_config(path=CONFIGS / f"train_{model}_pushpull_z.yaml")
    leg2 = load_train_config(path=CONFIGS / f"train_{model}_pushpull_z_r3.yaml")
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


def test_the_part_kind_recipe_trains_only_the_head_of_the_shipped_policy_on_its_own_clouds():
    train = load_train_config(path=CONFIGS / "train_eqvafford_part_kind.yaml")
    collect = yaml_load_typed(schema=CollectConfig, filename=str(CONFIGS / "collect_part_kind_z.yaml"))
    assert train.init_from == "models/eqvafford_pushpull_z/checkpoint.pt" and (CONFIGS.parent / train.init_from).is_file()
    assert train.steps == [0, 0, 0, 0] and train.part_kind_steps > 0 and train.data == "data/part_kind_z"
    # Clouds of the policy's own training split and setting, drawn with a seed of their own.
    policy_data = yaml_load_typed(schema=CollectConfig, filename=str(CONFIGS / "collect_pushpull_z.yaml"))
    assert (collect.split, collect.settings) == (policy_data.split, policy_data.settings) == ("train", ["z"])
    assert collect.seed != policy_data.seed


def test_the_balanced_head_goes_on_from_the_first_heads_run_which_part_kind_sh_makes_first():
    first = load_train_config(path=CONFIGS / "train_eqvafford_part_kind.yaml")
    second = load_train_config(path=CONFIGS / "train_eqvafford_part_kind_balanced.yaml")
    assert second.init_from == "runs/eqvafford_z_part_kind/checkpoint.pt"
    assert second.steps == [0, 0, 0, 0] and second.part_kind_steps > 0 and second.data == first.data
    assert second.part_kind_balance > 0 and second.lr_schedule == "cosine"
    assert (first.part_kind_balance, first.lr_schedule) == (0.0, "constant")  # the first head's own recipe
    script = (CONFIGS.parent / "scripts/part_kind.sh").read_text()
    i = script.index("train_head configs/train_eqvafford_part_kind.yaml _part_kind\n")
    assert i < script.index("train_head configs/train_eqvafford_part_kind_balanced.yaml _part_kind_balanced\n")
    assert 'run="runs/eqvafford_z$2"' in script  # _part_kind -> runs/eqvafford_z_part_kind, the init_from


def test_the_handle_output_goes_on_from_the_balanced_heads_run_on_whole_clouds():
    second = load_train_config(path=CONFIGS / "train_eqvafford_part_kind_balanced.yaml")
    third = load_train_config(path=CONFIGS / "train_eqvafford_part_kind_handle.yaml")
    assert third.init_from == "runs/eqvafford_z_part_kind_balanced/checkpoint.pt"
    assert third.steps == [0, 0, 0, 0] and third.part_kind_steps == 0 and third.handle_steps > 0
    assert third.data == second.data and third.n_points == 0  # the 2048 points the head sees in episodes
    script = (CONFIGS.parent / "scripts/part_kind.sh").read_text()
    i = script.index("train_head configs/train_eqvafford_part_kind_balanced.yaml _part_kind_balanced\n")
    assert i < script.index("train_head configs/train_eqvafford_part_kind_handle.yaml _part_kind_handle\n")
    assert "run=runs/eqvafford_z_part_kind_handle\n" in script  # the run the cells and models/ come from


@dataclass
class Inner:
    n: int = 1
    checked: ClassVar[list] = []  # the n of every Inner whose __post_init__ ran

    def __post_init__(self) -> None:
        Inner.checked.append(self.n)
        if self.n < 0:
            raise ValueError(f"inner.n={self.n}: must be >= 0")


@dataclass
class Outer:
    inner: Inner = field(default_factory=Inner)
    names: List[str] = field(default_factory=lambda: ["a"])
    maybe: Optional[Inner] = None


def test_the_loader_merges_file_then_overrides_and_checks_the_merged_configs_once(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("inner: {n: 3}\nnames: [b, c]\nmaybe: {n: 4}\n")
    Inner.checked.clear()
    config = load_config(schema=Outer, path=path, overrides={"inner": {"n": 5}}, prefix="outer.")
    # Drake's loader fills default-built objects (n=1), skipping the checks of the values it sets:
    # each config is checked once on its merged values, the file's inner n=3 never on its own.
    assert [n for n in Inner.checked if n != 1] == [5, 4]
    assert config == Outer(inner=Inner(n=5), names=["b", "c"], maybe=Inner(n=4))
    with pytest.raises(ValueError, match="inner.n=-1: must be >= 0"):
        load_config(schema=Outer, path=path, overrides={"inner": {"n": -1}})


def test_the_loader_names_an_unknown_key_by_its_dotted_path_and_the_allowed_keys(tmp_path):
    path = tmp_path / "c.yaml"
    for text, message in (("inner: {m: 1}", "outer.inner.m: unknown field; allowed ['n']"),
                          ("maybe: {m: 1}", "outer.maybe.m: unknown field; allowed ['n']"),
                          ("nmaes: [x]", "outer.nmaes: unknown field; allowed ['inner', 'maybe', 'names']"),
                          ("[1, 2]", "expected a mapping of Outer fields, got list"),
                          ("inner: {n: [1]}", "outer.inner.n=[1]: expected an integer"),
                          ("inner: {n: 1.5}", "outer.inner.n=1.5: expected an integer"),
                          ("inner: {n: true}", "outer.inner.n=True: expected an integer"),
                          ("names: [b, 3]", "outer.names[1]=3: expected a string")):
        path.write_text(text + "\n")
        with pytest.raises(ValueError) as err:
            load_config(schema=Outer, path=path, prefix="outer.")
        assert message in str(err.value)
    # A collection config's nested keys, through its own loader, which names the file.
    path.write_text("camera: {widht: 320}\n")
    with pytest.raises(ValueError, match=rf"{path}: collect.camera.widht: unknown field; allowed \[.*'width'"):
        load_collect_config(path=str(path))


def test_release2_trains_both_models_with_one_recipe():
    """The baseline gets EqvAfford's data, steps, batches, proposals and adaptive rounds: their
    recipes differ in the model alone."""
    import dataclasses

    eqv, base = (dataclasses.asdict(load_train_config(path=CONFIGS / f"train_v2_{m}.yaml"))
                 for m in ("eqvafford", "where2act"))
    assert (eqv.pop("model"), base.pop("model")) == ("eqvafford", "where2act")
    assert eqv == base and eqv["steps"][1:3] == [0, 0] and eqv["steps"][3] > 0 and eqv["proposals"] == 100
