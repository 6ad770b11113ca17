"""`eqv-planner train`: the paper's staged training on collected interactions.

Stage 1 critic (BCE on balanced batches, encoder trained with it), stage 2 actor (min over K
proposals of the geodesic distance on positives), stage 3 affordance (L2 to the mean or top-k
critic score of K proposals), optional joint fine-tuning; encoder frozen after stage 1 so the
critic the later stages learn from stays fixed. Online adaptive collection can be interleaved
in stage 1 (the current critic picks new rollouts). One encoded cloud serves many interactions.
Optional last stages train a part-kind head (learning/part_kind.py) on the clouds' labels, then
its handle output on their handle points.
Progress bar, metrics.jsonl, PNG curves, checkpoints every few minutes, --resume, fixed seeds;
the GPU when present.
"""

import dataclasses
import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Union

import numpy as np
import torch
from tqdm import tqdm

from eqv_planner.data.dataset import Dataset
from eqv_planner.data.loader import BalancedLoader, CloudBatch, CloudLoader, InteractionBatch, check_flip_fraction
from eqv_planner.config import Removed, drop_removed
from eqv_planner.jsonio import file_sha256, write_bytes_atomic
from eqv_planner.learning.checkpoint import MODELS, build_model, load_checkpoint, save_checkpoint
from eqv_planner.learning.common import losses
from eqv_planner.learning.part_kind import (
    confusion,
    handle_loss,
    handle_precision_recall,
    kind_weights,
    part_kind_loss,
    recall,
)
from eqv_planner.sim.part_geometry import handle_points
from eqv_planner.types import PART_KINDS, PRIMITIVES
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
    model_config: Dict[str, Union[bool, int, float, str, List[Union[bool, int, float, str]]]] = field(default_factory=dict)
    # Steps of the last stage: a part-kind head (P(fixed, door, drawer) per point, with an encoder
    # of its own copied from the model's when the stage starts) learns the observations' labels,
    # clouds_per_batch whole clouds of n_points a step, drawn uniformly; nothing else changes.
    # Policy's kind prior reads it (eqvafford only; 0: no head).
    part_kind_steps: int = 0
    # Per-kind weights of its loss: (each kind's share of the training clouds' points)^-this
    # (learning/part_kind.py kind_weights). 0: plain cross-entropy; 1: the kinds weigh alike.
    part_kind_balance: float = 0.0
    # Steps of a stage after it: the part-kind head's handle output, P(handle) per point, learns
    # handle labels (learning/part_kind.handle_points) from the head's frozen features, handle and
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


def load_config(filename) -> TrainConfig:
    """A TrainConfig from a YAML file. Drake's typed loader cannot read a list inside the
    model_config mapping's Union (it takes an untagged sequence for the Union's first type), so
    that mapping is read untyped and checked by TrainConfig itself (_overlay: each field's type)."""
    from pydrake.common.yaml import yaml_dump, yaml_load, yaml_load_typed

    raw = yaml_load(filename=str(filename)) or {}
    if not isinstance(raw, dict):
        raise ValueError(f"{filename}: a train config is a mapping of TrainConfig fields, not {type(raw).__name__}")
    raw = drop_removed(raw, removed=REMOVED_FIELDS, prefix="train.")
    model_config = raw.pop("model_config", {})
    config = yaml_load_typed(schema=TrainConfig, data=yaml_dump(raw)) if raw else TrainConfig()
    return dataclasses.replace(config, model_config=model_config if model_config is not None else {})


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


def _is_val(entry) -> bool:
    """A fixed tenth of the units (by key) is held out for validation F1."""
    return (entry.run * 1_000_003 + entry.unit * 7919) % 10 == 0


def to_tensors(batch: InteractionBatch, device) -> dict:
    t = lambda a, dtype: torch.as_tensor(a, dtype=dtype, device=device)  # noqa: E731
    return dict(points=t(batch.points, torch.float32), normals=t(batch.normals, torch.float32), cloud=t(batch.cloud_index, torch.long),
                point=t(batch.point_index, torch.long), R_WG=t(batch.R_WG, torch.float32),
                primitive=t(batch.primitive, torch.long), label=t(batch.label, torch.float32),
                flipped=t(batch.flipped, torch.bool))


def f1_score(pred: np.ndarray, label: np.ndarray) -> float:
    tp = float(np.sum(pred & label))
    fp, fn = float(np.sum(pred & ~label)), float(np.sum(~pred & label))
    return 2 * tp / max(2 * tp + fp + fn, 1e-9)


@torch.no_grad()
def critic_f1(model, batches: list[dict]) -> float:
    model.eval()
    preds, labels = [], []
    for b in batches:
        enc = model.encode(b["points"], b["normals"])
        s = model.score(enc, b["cloud"], b["point"], b["R_WG"], b["primitive"])
        preds.append((s > 0.5).cpu().numpy())
        labels.append((b["label"] > 0.5).cpu().numpy())
    model.train()
    return f1_score(np.concatenate(preds), np.concatenate(labels))


@torch.no_grad()
def feature_spread(model, batch: dict) -> float:
    """How much the encoder's first per-point features vary over points, relative to their size:
    the mean over channels of their std over points over their mean magnitude. Near zero, every
    point looks alike to the heads (a collapsed encoder; the critic can then only read the
    action, and the affordance map is flat)."""
    model.eval()
    f = model.encode(batch["points"], batch["normals"]).per_point[0].flatten(2)
    model.train()
    return float(f.std(1).mean() / (f.abs().mean() + 1e-12))


# feature_spread below this is reported as a collapse. Measured on 4 held-out clouds: fresh models
# 0.03 (baseline) and 0.53 (EqvAfford), the released EqvAfford 1.4, the released baseline 1.8e-5.
COLLAPSED = 1e-3


def _plot(out: Path, rows: list[dict]) -> None:
    from eqv_planner.plots import training_curves

    training_curves(rows=rows, path=out / "curves.png")


@dataclass
class TrainSummary:
    out: str
    steps: int
    final_val_f1: float
    wall_time: float
    part_kind_recall: dict | None = None  # the part-kind head's last validation recall per kind
    handle: dict | None = None  # the handle output's last validation precision and recall


def train(*, config: TrainConfig, out: str | Path, resume: bool = False, progress: bool = True) -> TrainSummary:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    device = torch.device("cuda" if torch.cuda.is_available() else "cpu")
    torch.manual_seed(config.seed)
    # Gradients decay into subnormal floats after a few hundred steps; on the CPU those made the
    # baseline's backward pass 4-6x slower (2 s instead of 0.4-0.6 s a step). Flushing them to
    # zero changes nothing a float32 model can resolve.
    torch.set_flush_denormal(True)
    state_path, ckpt_path, metrics_path = out / "train_state.pt", out / "checkpoint.pt", out / "metrics.jsonl"
    # Which weights a warm start began from, recorded in every checkpoint (its path may not travel).
    init_sha = file_sha256(config.init_from) if config.init_from and Path(config.init_from).is_file() else ""
    cfg_dict = dataclasses.asdict(config)
    architecture = model_config_dict(config) if config.model_config else None  # None: the model's defaults
    if resume:
        if not (state_path.is_file() and ckpt_path.is_file()):
            raise ValueError(f"--resume: {out} has no train_state.pt/checkpoint.pt to resume from")
        # Fields added since the run started take their defaults (which it ran with); a run from
        # before model_config is judged by the architecture its checkpoint holds (below).
        stored = out / "train_config.json"
        try:
            saved = drop_removed(json.loads(stored.read_text()), removed=REMOVED_FIELDS, prefix="train.")
        except ValueError as err:
            raise ValueError(f"--resume: {stored}: {err}") from None
        saved_cfg = {**dataclasses.asdict(TrainConfig()), "model_config": cfg_dict["model_config"], **saved}
        if saved_cfg != cfg_dict:
            diff = {k: (saved_cfg.get(k), v) for k, v in cfg_dict.items() if saved_cfg.get(k) != v}
            raise ValueError(f"--resume: {out} was trained with another configuration (train_config.json); "
                             f"differing fields (saved, given): {diff}")
        model, meta = load_checkpoint(path=ckpt_path)
        # The part-kind stage adds its head to the architecture it began with.
        built = lambda d: {k: v for k, v in d.items() if k not in ("part_kind", "part_kind_handle")}  # noqa: E731
        if architecture is not None and built(model.config.to_dict()) != built(architecture):
            raise ValueError(f"--resume: {out} holds a {model.kind!r} model built as {model.config.to_dict()}; "
                             f"train.model_config={config.model_config!r} builds {architecture}")
        state = torch.load(state_path, weights_only=True)
        # The weights the run began from, not whatever the path holds now (moved, or overwritten).
        init_sha = meta.get("init_from_sha256", init_sha)
    else:
        if ckpt_path.exists():
            raise ValueError(f"{out} already holds a run; use --resume or another --out")
        model, state = build_model(kind=config.model, config=architecture), None
        if config.init_from:
            try:
                model, _ = load_checkpoint(path=config.init_from)
            except ValueError as err:
                raise ValueError(f"train.init_from={config.init_from!r}: {err}") from None
            if model.kind != config.model:
                raise ValueError(f"train.init_from={config.init_from!r}: a {model.kind!r} checkpoint; "
                                 f"train.model is {config.model!r}")
        (out / "train_config.json").write_text(json.dumps(cfg_dict, indent=1))
    if config.handle_steps and not (model.has_part_kind() or config.part_kind_steps):
        raise ValueError(f"train.handle_steps={config.handle_steps}: the handle output reads a part-kind head's "
                         "features, and there is none: set train.part_kind_steps > 0 or init_from a checkpoint "
                         "with one")
    model.to(device).train()
    dataset = Dataset(config.data)
    train_set, val_set = dataset.select(lambda e: not _is_val(e)), dataset.select(_is_val)

    def loader(ds, seed, invalid_as_negative=False):
        return BalancedLoader(ds, batch_size=config.batch_size, primitives=config.primitives,
                              flip_negatives=config.flip_negatives, seed=seed, clouds_per_batch=config.clouds_per_batch,
                              n_points=config.n_points, invalid_as_negative=invalid_as_negative,
                              flip_fraction=config.flip_fraction)

    step, stage_index = (int(state["step"]), int(state["stage"])) if state else (0, 0)
    # A part-kind stage alone reads the clouds' labels, not their trials: no interaction batches
    # (and no critic F1: the critic does not change).
    batches, val_batches = None, []
    if any(config.steps):
        # Validation F1 on valid trials only, whatever the training negatives: comparable across runs.
        try:
            val_loader = loader(val_set, config.seed + 1)
        except ValueError:  # too small a dataset to hold out both labels: validate on training units
            val_loader = loader(train_set, config.seed + 1)
        val_batches = [to_tensors(val_loader.batch(), device) for _ in range(config.val_batches)]
        # A resumed run draws fresh batches.
        batches = loader(train_set, config.seed + 100 + step, config.invalid_as_negative)
    stage_steps = list(config.steps) + [config.part_kind_steps, config.handle_steps]
    total = sum(stage_steps)
    # The part-kind and handle stages' batches and loss weights, made when each starts.
    clouds = val_clouds = kind_weight = handle_weight = cloud_stage = None
    rows = [json.loads(line) for line in metrics_path.read_text().splitlines()] if metrics_path.exists() else []
    if len(rows) > step:  # steps logged after the last checkpoint of a killed run are redone
        rows = [r for r in rows if r["step"] <= step]
        write_bytes_atomic(metrics_path, "".join(json.dumps(r) + "\n" for r in rows).encode())
    t_start, t_ckpt, f1, kind_recall, handle_pr = time.perf_counter(), time.perf_counter(), float("nan"), None, None
    bar = tqdm(total=total, initial=step, disable=not progress, unit="step", dynamic_ncols=True)
    optimizer = None

    def save(tag: str) -> None:
        save_checkpoint(path=ckpt_path, model=model, meta={"step": step, "stage": STAGES[min(stage_index, len(STAGES) - 1)],
                                                           "val_f1": f1, "train_config": cfg_dict, "tag": tag,
                                                           "init_from_sha256": init_sha})
        tmp = state_path.with_suffix(".tmp")
        torch.save({"step": step, "stage": stage_index, "adaptive_done": adaptive_done,
                    "optimizer": optimizer.state_dict() if optimizer else {}}, tmp)
        tmp.replace(state_path)
        _plot(out, rows)

    adaptive_done = int(state.get("adaptive_done", 0)) if state else 0
    warned_collapse = False
    while stage_index < len(STAGES):
        stage = STAGES[stage_index]
        stage_end = sum(stage_steps[: stage_index + 1])
        if step >= stage_end:
            stage_index += 1
            optimizer = None
            continue
        if stage in ("part_kind", "handle") and cloud_stage != stage:
            cloud_stage, n = stage, config.clouds_per_batch or 8
            clouds = CloudLoader(train_set, clouds=n, n_points=config.n_points,
                                 seed=config.seed + (200 if stage == "part_kind" else 300) + step)
            val_clouds = [_cloud_tensors(b, device) for b in _val_cloud_batches(val_set, train_set, config, n)]
            if stage == "part_kind":
                model.add_part_kind_head()
                if config.part_kind_balance:
                    w = kind_weights(kind_counts(train_set), config.part_kind_balance)
                    kind_weight = torch.as_tensor(w, dtype=next(model.parameters()).dtype, device=device)
                    tqdm.write("part-kind loss weights " + ", ".join(f"{k} {v:.3f}" for k, v in zip(PART_KINDS, w)))
            else:
                model.add_handle_head()
                counts = handle_counts(train_set)
                handle_weight = float(counts[0] / max(counts[1], 1))
                tqdm.write(f"handle points {counts[1]} of {counts.sum()}: loss weight {handle_weight:.1f}")
        if optimizer is None:
            optimizer = torch.optim.Adam(model.stage_parameters(stage), lr=config.lr, weight_decay=config.weight_decay)
            if state and state.get("stage") == stage_index and state.get("optimizer"):
                optimizer.load_state_dict(state["optimizer"])
        if stage == "part_kind":
            b = _cloud_tensors(clouds.batch(), device)
            loss = {"part_kind": part_kind_loss(model.part_kind_logits(b["points"], b["normals"]), b["part_kind"],
                                                kind_weight)}
            objective = loss["part_kind"]
        elif stage == "handle":
            b = _cloud_tensors(clouds.batch(), device)
            loss = {"handle": handle_loss(model.part_kind_head.handle_logits(_frozen_features(model, b)), b["handle"],
                                          handle_weight)}
            objective = loss["handle"]
        else:
            b = to_tensors(batches.batch(), device)
            loss = _policy_losses(model, b, stage, config)
            objective = loss[stage] if stage != "joint" else loss["critic"] + loss["actor"] + 100.0 * loss["affordance"]
        stage_start = stage_end - stage_steps[stage_index]
        lr = stage_lr(config, step - stage_start, stage_steps[stage_index])
        for group in optimizer.param_groups:
            group["lr"] = lr
        optimizer.zero_grad()
        objective.backward()
        optimizer.step()
        step += 1
        row = {"step": step, "stage": stage, **{k: float(v.detach()) for k, v in loss.items()},
               "time": round(time.perf_counter() - t_start, 2), **({"lr": lr} if config.lr_schedule != "constant" else {})}
        if step % config.val_every == 0 or step == stage_end:
            if val_batches:
                f1 = critic_f1(model, val_batches)
                row["val_f1"] = f1
                row["feature_spread"] = spread = feature_spread(model, val_batches[0])
                if spread < COLLAPSED and not warned_collapse:
                    warned_collapse = True
                    tqdm.write(f"step {step}: the encoder's per-point features have collapsed (spread over points "
                               f"{spread:.1e}): every point looks alike to the heads")
            if stage == "part_kind":
                kind_recall = part_kind_recall(model, val_clouds)
                row.update({f"val_recall_{k}": v for k, v in kind_recall.items()})
            if stage == "handle":
                handle_pr = handle_validation(model, val_clouds)
                row.update({f"val_handle_{k}": v for k, v in handle_pr.items()})
        rows.append(row)
        with open(metrics_path, "a") as fh:
            fh.write(json.dumps(row) + "\n")
        # The critic's F1, or the head's drawer recall in a part-kind stage (the critic does not change).
        shown = {"drawer": f"{kind_recall['drawer']:.3f}"} if stage == "part_kind" and kind_recall else \
            {"handle_recall": f"{handle_pr['recall']:.3f}"} if stage == "handle" and handle_pr else \
            {"f1": f"{f1:.3f}"} if val_batches else {}
        bar.set_postfix(stage=stage, loss=f"{float(objective.detach()):.3f}", **shown, refresh=False)
        bar.update(1)
        if stage == "critic" and adaptive_done < config.adaptive_rounds and \
                step >= (adaptive_done + 1) * config.steps[0] // (config.adaptive_rounds + 1):
            _adaptive_round(model=model, config=config, round_index=adaptive_done, device=device)
            adaptive_done += 1
            dataset = Dataset(config.data)
            train_set = dataset.select(lambda e: not _is_val(e))
            batches = loader(train_set, config.seed + 100 + step, config.invalid_as_negative)
        if time.perf_counter() - t_ckpt > config.checkpoint_every_s or step == stage_end:
            save("periodic" if step != stage_end else f"end of {stage}")
            t_ckpt = time.perf_counter()
    bar.close()
    if optimizer is None and step == 0:
        save("empty")
    return TrainSummary(out=str(out), steps=step, final_val_f1=f1, wall_time=time.perf_counter() - t_start,
                        part_kind_recall=kind_recall, handle=handle_pr)


def _policy_losses(model, b: dict, stage: str, config: TrainConfig) -> dict:
    """The policy stages' losses on one interaction batch (the encoder frozen for actor and affordance)."""
    frozen = stage in ("actor", "affordance")
    with torch.set_grad_enabled(not frozen):
        enc = model.encode(b["points"], b["normals"])
    if frozen:
        enc = type(enc)(per_point=tuple(t.detach() for t in enc.per_point))
    terms = ("critic", "actor", "affordance") if stage == "joint" else (stage,)
    return losses(model, enc, cloud=b["cloud"], point=b["point"], R_WG=b["R_WG"], primitive=b["primitive"],
                  label=b["label"], proposals=config.proposals,
                  top_k=config.topk if config.affordance_target == "topk" else None, terms=terms,
                  affordance_at=_affordance_points(b, config) if "affordance" in terms else None)


def _cloud_tensors(batch: CloudBatch, device) -> dict:
    return dict(points=torch.as_tensor(batch.points, device=device), normals=torch.as_tensor(batch.normals, device=device),
                part_kind=torch.as_tensor(batch.part_kind, device=device),
                handle=torch.as_tensor(batch.handle, device=device))


def _frozen_features(model, b: dict) -> torch.Tensor:
    """The part-kind head's features in eval mode without gradients: its batch norm keeps its
    statistics, so P(kind) stays bit for bit while the handle output learns."""
    encoder = model.part_kind_head.encoder
    was_training = encoder.training
    encoder.eval()
    with torch.no_grad():
        f = model.part_kind_head.features(b["points"], b["normals"])
    encoder.train(was_training)
    return f


def _val_cloud_batches(val_set, train_set, config: TrainConfig, clouds: int) -> list[CloudBatch]:
    """The part-kind head's fixed validation clouds: the held-out tenth (its training units where
    that is empty, as the critic's F1 does)."""
    source = val_set if len(val_set) else train_set
    loader = CloudLoader(source, clouds=clouds, n_points=config.n_points, seed=config.seed + 2)
    return [loader.batch() for _ in range(config.val_batches)]


def kind_counts(dataset: Dataset) -> np.ndarray:
    """(K,) points of each PART_KINDS kind over the dataset's clouds."""
    return sum(np.bincount(dataset.load(e).observation.part_kind, minlength=len(PART_KINDS)) for e in dataset.entries)


def handle_counts(dataset: Dataset) -> np.ndarray:
    """(2,) other and handle points over the dataset's clouds."""
    n = np.zeros(2, dtype=np.int64)
    for e in dataset.entries:
        o = dataset.load(e).observation
        h = int(handle_points(o.p_W, o.n_W, o.part_id).sum())
        n += [len(o.p_W) - h, h]
    return n


@torch.no_grad()
def handle_validation(model, batches: list[dict]) -> dict:
    """Precision and recall of P(handle) >= 0.5 over the batches' points."""
    pred = [(model.part_kind_head.handle_logits(_frozen_features(model, b)) >= 0).cpu().numpy() for b in batches]
    return handle_precision_recall(np.concatenate([p.ravel() for p in pred]),
                                   np.concatenate([b["handle"].cpu().numpy().ravel() for b in batches]))


@torch.no_grad()
def part_kind_recall(model, batches: list[dict]) -> dict:
    """Per-kind recall of the part-kind head's argmax over the batches' points."""
    model.eval()
    conf = sum(confusion(model.part_kind_logits(b["points"], b["normals"]).argmax(-1).cpu().numpy(),
                         b["part_kind"].cpu().numpy()) for b in batches)
    model.train()
    return recall(conf)


def _affordance_points(b: dict, config: TrainConfig) -> tuple | None:
    """(cloud, point, primitive), each (M + U A,), for the affordance loss: the batch's M
    interaction points, then A = config.affordance_points random ones of each of its U clouds,
    each with one of the configured primitives drawn at random (None when A is 0)."""
    A = config.affordance_points
    if not A:
        return None
    U, N = b["points"].shape[:2]
    device = b["points"].device
    ids = torch.tensor([PRIMITIVES.index(p) for p in config.primitives], device=device)
    return (torch.cat([b["cloud"], torch.arange(U, device=device).repeat_interleave(A)]),
            torch.cat([b["point"], torch.randint(N, (U * A,), device=device)]),
            torch.cat([b["primitive"], ids[torch.randint(len(ids), (U * A,), device=device)]]))


def _adaptive_round(*, model, config: TrainConfig, round_index: int, device) -> None:
    from eqv_planner.data.adaptive import collect_adaptive, dataset_physics
    from eqv_planner.data.collect import CollectConfig

    @torch.no_grad()
    def score_fn(obs, idx, R, primitive):
        model.eval()
        enc = model.encode_observation(obs, device=device)
        n = len(idx)
        s = model.score(enc, torch.zeros(n, dtype=torch.long, device=device), torch.as_tensor(idx, device=device),
                        torch.as_tensor(R, dtype=torch.float32, device=device),
                        torch.full((n,), PRIMITIVES.index(primitive), dtype=torch.long, device=device))
        model.train()
        return s.cpu().numpy()

    physics = dataset_physics(config.data)  # the trials it appends are labelled as the data's were
    for k, primitive in enumerate(config.primitives):
        done = collect_adaptive(out=config.data, config=CollectConfig(observations=config.adaptive_observations,
                                                                      seed=config.adaptive_seed + 97 * round_index + k,
                                                                      physics=physics),
                                score_fn=score_fn, primitive=primitive)
        if done.units_skipped:
            tqdm.write(f"adaptive round {round_index} ({primitive}): {config.data} already holds it (run {done.run}); "
                       "not collected again (set train.adaptive_seed for new units)")
