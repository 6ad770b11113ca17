"""The training config: TrainConfig (one field per option, checked in its __post_init__), the
stages it names, and the model architecture its model_config sets."""

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Union

import torch

from eqv_planner.config import Removed, drop_removed, load_config
from eqv_planner.data.loader import check_flip_fraction
from eqv_planner.learning.checkpoint import MODELS, build_model
from eqv_planner.types import PRIMITIVES
from eqv_planner.validation import is_real

# The policy's stages (train.steps), then the part-kind head's (train.part_kind_steps).
POLICY_STAGES = ("critic", "actor", "affordance", "joint")
STAGES = POLICY_STAGES + ("part_kind", "handle")
LR_SCHEDULES = ("constant", "cosine")
# Options that were tried and not adopted; an older train_config.json or recipe may still name them.
REMOVED_FIELDS = {name: Removed(neutral=neutral, why="tried, not adopted: docs/FINDINGS.md")
                  for name, neutral in (("affordance_top_points", 0), ("affordance_outcome_weight", 0.0),
                                        ("affordance_teacher", ""))}


def stage_lr(config: "TrainConfig", i: int, n: int) -> float:
    """The learning rate of a stage's step i (0-based) of n, by config.lr_schedule: a function of
    the step alone, so a resumed run takes the rates it would have taken."""
    if config.lr_schedule == "cosine":
        return config.lr * 0.5 * (1.0 + math.cos(math.pi * i / max(n, 1)))
    return config.lr


@dataclass
class TrainConfig:
    """`eqv-planner train`'s options (its YAML config, read by load_train_config); each field
    is documented beside it and checked in __post_init__, errors naming it train.<field>."""

    model: str = "eqvafford"  # eqvafford | where2act
    data: str = ""  # dataset directory (adaptive rounds append to it)
    primitives: List[str] = field(default_factory=lambda: ["pushing", "pulling"])
    steps: List[int] = field(default_factory=lambda: [2000, 500, 500, 0])  # per stage: critic actor affordance joint
    batch_size: int = 256  # interactions per step
    clouds_per_batch: int = 8  # ... over this many clouds (each encoded once per step)
    n_points: int = 1024  # clouds are subsampled to this many points for training (0: all)
    lr: float = 1e-3
    # The learning rate within each stage: constant, or cosine from lr down to 0 at the stage's
    # last step (a stage that ends while its loss still falls ends with the noise of its steps).
    lr_schedule: str = "constant"
    weight_decay: float = 1e-5
    proposals: int = 16  # K for the actor loss and the affordance target
    affordance_target: str = "mean"  # mean | topk (VAT-Mart's top-k mean, k = topk)
    topk: int = 5
    # Random points of each batch cloud (a primitive drawn for each) added to the affordance
    # targets, besides the batch's interaction points (0: those only, as Where2Act). The policy
    # takes its top point over the whole cloud, most of which no trial ever touched.
    affordance_points: int = 0
    flip_negatives: bool = True
    # Share of a batch cloud's negative draws that are flipped positives (the rest: its real
    # trials). Flips teach the critic which side to approach from; at 0.5 they crowd out the
    # cloud's real failures (a push at a closed door, at the carcass), which are what ranks pushes.
    flip_fraction: float = 0.5
    # Invalid trials (start pose in collision, strict-push contact errors, ...) as critic negatives,
    # as Where2Act keeps contact errors: the executed best action must not be one that collides.
    invalid_as_negative: bool = False
    val_every: int = 200  # steps
    val_batches: int = 8
    checkpoint_every_s: float = 300.0
    adaptive_rounds: int = 0  # online adaptive collection rounds during stage 1
    adaptive_observations: int = 20  # units per round
    # Round r of primitive k collects with seed adaptive_seed + 97 r + k. A training that goes on
    # from another one's checkpoint on the same data needs another base: a round whose exact
    # config the dataset already holds is not collected again (that is how a resume skips it).
    adaptive_seed: int = 10_000
    # A checkpoint of the same model kind whose weights this run starts from (warm start: e.g. a
    # release trained further on more data); empty: fresh weights. Optimizer state starts fresh.
    init_from: str = ""
    # Fields of the model's config that differ from its defaults, by dotted name as in a
    # checkpoint's config (e.g. {backbone.point_input: none}), so a recipe keeps building the
    # architecture it was made with when a default changes. Empty with init_from: a warm start
    # keeps its own.
    # (The list comes first in the Union: Drake's typed loader reads an untagged sequence as the
    # Union's first type, and every scalar as its own type.)
    model_config: Dict[str, Union[List[Union[bool, int, float, str]], bool, int, float, str]] = field(default_factory=dict)
    # Steps of the last stage: a part-kind head (P(fixed, door, drawer) per point, with an encoder
    # of its own copied from the model's when the stage starts) learns the observations' labels,
    # clouds_per_batch whole clouds of n_points a step, drawn uniformly; nothing else changes.
    # Policy's kind prior reads it (eqvafford only; 0: no head).
    part_kind_steps: int = 0
    # Per-kind weights of its loss: (each kind's share of the training clouds' points)^-this
    # (learning/part_kind.py kind_weights). 0: plain cross-entropy; 1: the kinds weigh alike.
    part_kind_balance: float = 0.0
    # Steps of a stage after it: the part-kind head's handle output, P(handle) per point, learns
    # handle labels (sim/part_geometry.handle_points) from the head's frozen features, handle and
    # other points weighing alike; P(kind) stays bit for bit. Needs a part-kind head (this run's
    # or init_from's). 0: no handle output.
    handle_steps: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        if self.model not in ("eqvafford", "where2act"):
            raise ValueError(f"train.model={self.model!r}: allowed ['eqvafford', 'where2act']")
        bad = [p for p in self.primitives if p not in PRIMITIVES]
        if bad or not self.primitives:
            raise ValueError(f"train.primitives={self.primitives}: each one of {list(PRIMITIVES)}")
        if len(self.steps) != len(POLICY_STAGES) or any(s < 0 for s in self.steps):
            raise ValueError(f"train.steps={self.steps}: {len(POLICY_STAGES)} non-negative counts "
                             f"({', '.join(POLICY_STAGES)})")
        if not (type(self.part_kind_steps) is int and self.part_kind_steps >= 0):
            raise ValueError(f"train.part_kind_steps={self.part_kind_steps!r}: must be an integer >= 0")
        if not (type(self.handle_steps) is int and self.handle_steps >= 0):
            raise ValueError(f"train.handle_steps={self.handle_steps!r}: must be an integer >= 0")
        b = self.part_kind_balance
        if not (is_real(b) and 0 <= b <= 2):
            raise ValueError(f"train.part_kind_balance={b!r}: must be a number in [0, 2]")
        if self.lr_schedule not in LR_SCHEDULES:
            raise ValueError(f"train.lr_schedule={self.lr_schedule!r}: allowed {list(LR_SCHEDULES)}")
        if self.part_kind_steps and self.model != "eqvafford":
            raise ValueError(f"train.part_kind_steps={self.part_kind_steps}: a part-kind head is built for "
                             f"train.model='eqvafford' only, not {self.model!r}")
        if self.handle_steps and self.model != "eqvafford":
            raise ValueError(f"train.handle_steps={self.handle_steps}: a handle output is built for "
                             f"train.model='eqvafford' only, not {self.model!r}")
        if self.affordance_target not in ("mean", "topk"):
            raise ValueError(f"train.affordance_target={self.affordance_target!r}: allowed ['mean', 'topk']")
        if not (type(self.affordance_points) is int and self.affordance_points >= 0):
            raise ValueError(f"train.affordance_points={self.affordance_points!r}: must be an integer >= 0")
        check_flip_fraction(self.flip_fraction, clouds_per_batch=self.clouds_per_batch, prefix="train.")
        if not isinstance(self.model_config, dict):
            raise ValueError(f"train.model_config={self.model_config!r}: must be a mapping of model config fields")
        if self.model_config:
            if self.init_from:
                raise ValueError(f"train.model_config={self.model_config!r}: a warm start (train.init_from="
                                 f"{self.init_from!r}) keeps its checkpoint's architecture; leave model_config empty")
            model_config_dict(self)  # unknown fields and bad values fail here, before anything runs
        if self.batch_size < 2 or self.proposals < 1:
            raise ValueError(f"train.batch_size={self.batch_size}, proposals={self.proposals}: must be >= 2 and >= 1")


def load_train_config(*, path: str | Path | None, overrides: dict | None = None) -> TrainConfig:
    """A TrainConfig from a YAML file (or the defaults where `path` is None), with `overrides`
    (field -> value) merged over it; checked once, whole. A file from before an option was removed
    loads at the option's neutral value and is refused at any other (REMOVED_FIELDS)."""
    return load_config(schema=TrainConfig, path=path, overrides=overrides, prefix="train.", removed=REMOVED_FIELDS)


def _nested(v) -> bool:
    """A list of lists or of groups: model_config sets only flat lists (e.g. encoder.widths)."""
    return isinstance(v, list) and any(isinstance(x, (list, dict)) for x in v)


def _settable(base: dict, prefix: str = "") -> list[str]:
    """The dotted names of the fields under `base` that model_config can set: values and flat lists."""
    out = []
    for k, v in base.items():
        if isinstance(v, dict):
            out += _settable(v, f"{prefix}{k}.")
        elif not _nested(v):
            out.append(prefix + k)
    return sorted(out)


def _typed(old, value, where: str):
    """`value` as the type of the default `old` (a bool, int, float or str), or a ValueError."""
    kinds = {bool: (bool,), int: (int,), float: (int, float), str: (str,)}[type(old)]
    if not isinstance(value, kinds) or (isinstance(value, bool) and type(old) is not bool):
        raise ValueError(f"{where}={value!r}: must be of type {type(old).__name__}, like its default {old!r} "
                         "(YAML reads yes/no/on/off as booleans: quote strings)")
    return type(old)(value)


def _overlay(base: dict, key: str, value, full: str) -> dict:
    """`base` with the field at dotted `key` set to `value`, of the type the field has."""
    head, _, rest = key.partition(".")
    where = f"train.model_config[{full!r}]"
    if head not in base:
        raise ValueError(f"{where}: no field {head!r}; allowed {sorted(base)}")
    if rest:
        if not isinstance(base[head], dict):
            raise ValueError(f"{where}: {head!r} has no fields")
        return {**base, head: _overlay(base[head], rest, value, full)}
    old = base[head]
    if isinstance(old, dict):
        raise ValueError(f"{where}: {head!r} is a group of fields; settable: {_settable(old, full + '.')}")
    if _nested(old):
        parent = full[: -len(head)]
        raise ValueError(f"{where}: {head!r} is a list of lists, which model_config cannot set; "
                         f"settable: {_settable(base, parent)}")
    if isinstance(old, list):  # a whole flat list, each item of the default items' type (its length may differ)
        if not isinstance(value, list) or not value:
            raise ValueError(f"{where}={value!r}: must be a non-empty list, like its default {old!r}")
        return {**base, head: [_typed(old[0], v, where) if old else v for v in value]}
    return {**base, head: _typed(old, value, where)}


def model_config_dict(config: TrainConfig) -> dict:
    """The model's full config: its defaults with `config.model_config` laid over them. Leaves
    torch's random state as it was (a seeded training builds its model after this)."""
    kind = config.model
    merged = MODELS[kind][1]().to_dict()
    for key, value in config.model_config.items():
        if not isinstance(key, str):
            raise ValueError(f"train.model_config: key {key!r} is not a dotted field name; settable: {_settable(merged)}")
        merged = _overlay(merged, key, value, key)
    try:
        with torch.random.fork_rng(devices=[]):
            build_model(kind=kind, config=merged)
    except Exception as err:  # noqa: BLE001 - a model's own checks raise ValueError; bad sizes raise from torch
        raise ValueError(f"train.model_config={config.model_config!r}: does not build a {kind!r} model: "
                         f"{type(err).__name__}: {err}") from None
    return merged


def check_stored_config(*, path: Path, config: TrainConfig) -> None:
    """Raise ValueError unless the train_config.json at `path` (a run's own, written when it
    started) holds `config`. Fields added since the run started take their defaults (which it ran
    with); a run from before model_config is judged by the architecture its checkpoint holds."""
    given = dataclasses.asdict(config)
    try:
        stored = drop_removed(json.loads(Path(path).read_text()), removed=REMOVED_FIELDS, prefix="train.")
    except ValueError as err:
        raise ValueError(f"resume: {path}: {err}") from None
    saved = {**dataclasses.asdict(TrainConfig()), "model_config": given["model_config"], **stored}
    if saved != given:
        diff = {k: (saved.get(k), v) for k, v in given.items() if saved.get(k) != v}
        raise ValueError(f"resume: {Path(path).parent} was trained with another configuration (train_config.json); "
                         f"differing fields (saved, given): {diff}")
