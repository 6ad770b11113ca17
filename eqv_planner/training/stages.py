"""The stage runners of a training: what one step of each stage draws and minimises, and what it
validates.

PolicyStages serves critic, actor, affordance and joint on balanced interaction batches (the
encoder trained with the critic, frozen for actor and affordance so the critic the later stages
learn from stays fixed); CloudStage serves the part-kind head and its handle output on whole
labelled clouds; adaptive_round collects the interactions the current critic picks.
"""

import dataclasses

import numpy as np
import torch
from tqdm import tqdm

from eqv_planner.data.dataset import Dataset
from eqv_planner.data.loader import BalancedLoader, CloudBatch, CloudLoader, InteractionBatch
from eqv_planner.learning.common import losses, score_actions
from eqv_planner.learning.metrics import COLLAPSED, f1_score
from eqv_planner.learning.part_kind import (
    confusion,
    handle_loss,
    handle_precision_recall,
    kind_weights,
    part_kind_loss,
    recall,
)
from eqv_planner.learning.pointnet2 import spread
from eqv_planner.sim.part_geometry import handle_points
from eqv_planner.training.config import TrainConfig
from eqv_planner.types import PART_KINDS, PRIMITIVES


def is_validation(entry) -> bool:
    """A fixed tenth of the units (by key) is held out for validation."""
    return (entry.run * 1_000_003 + entry.unit * 7919) % 10 == 0


def to_tensors(batch: InteractionBatch, device) -> dict:
    t = lambda a, dtype: torch.as_tensor(a, dtype=dtype, device=device)  # noqa: E731
    return dict(points=t(batch.points, torch.float32), normals=t(batch.normals, torch.float32),
                X_WC=t(batch.X_WC, torch.float32), cloud=t(batch.cloud_index, torch.long),
                point=t(batch.point_index, torch.long), R_WG=t(batch.R_WG, torch.float32),
                primitive=t(batch.primitive, torch.long), label=t(batch.label, torch.float32),
                flipped=t(batch.flipped, torch.bool))


def cloud_tensors(batch: CloudBatch, device) -> dict:
    return dict(points=torch.as_tensor(batch.points, device=device), normals=torch.as_tensor(batch.normals, device=device),
                part_kind=torch.as_tensor(batch.part_kind, device=device),
                handle=torch.as_tensor(batch.handle, device=device))


class PolicyStages:
    """Critic, actor, affordance and joint: config.batch_size interactions a step over
    config.clouds_per_batch clouds, and fixed validation batches for the critic's F1. Where all
    config.steps are 0 there are neither (the part-kind and handle stages read clouds, not trials,
    and the critic does not change)."""

    def __init__(self, *, config: TrainConfig, train_set: Dataset, val_set: Dataset, step: int, device) -> None:
        self.config, self.device = config, device
        self.batches, self.val_batches = None, []
        self.warned_collapse = False
        if not any(config.steps):
            return
        # Validation F1 on valid trials only, whatever the training negatives: comparable across runs.
        try:
            val_loader = self._loader(val_set, config.seed + 1)
        except ValueError:  # too small a dataset to hold out both labels: validate on training units
            val_loader = self._loader(train_set, config.seed + 1)
        self.val_batches = [to_tensors(val_loader.batch(), device) for _ in range(config.val_batches)]
        self.resample(train_set=train_set, step=step)

    def _loader(self, ds: Dataset, seed: int, invalid_as_negative: bool = False) -> BalancedLoader:
        c = self.config
        return BalancedLoader(ds, batch_size=c.batch_size, primitives=c.primitives, flip_negatives=c.flip_negatives,
                              seed=seed, clouds_per_batch=c.clouds_per_batch, n_points=c.n_points,
                              invalid_as_negative=invalid_as_negative, flip_fraction=c.flip_fraction)

    def resample(self, *, train_set: Dataset, step: int) -> None:
        """Training batches from `step` on, seeded by it: a resumed run, or one whose data an
        adaptive round grew, draws fresh ones."""
        self.batches = self._loader(train_set, self.config.seed + 100 + step, self.config.invalid_as_negative)

    def losses(self, model, stage: str) -> tuple[dict, torch.Tensor]:
        """The stage's losses on the next batch, and the objective they sum to."""
        b = to_tensors(self.batches.batch(), self.device)
        loss = _policy_losses(model, b, stage, self.config)
        objective = loss[stage] if stage != "joint" else loss["critic"] + loss["actor"] + 100.0 * loss["affordance"]
        return loss, objective

    def validate(self, model, step: int) -> dict:
        """{val_f1, feature_spread} on the validation batches ({} without them)."""
        if not self.val_batches:
            return {}
        row = {"val_f1": critic_f1(model, self.val_batches), "feature_spread": feature_spread(model, self.val_batches[0])}
        if row["feature_spread"] < COLLAPSED and not self.warned_collapse:
            self.warned_collapse = True
            tqdm.write(f"step {step}: the encoder's per-point features have collapsed (spread over points "
                       f"{row['feature_spread']:.1e}): every point looks alike to the heads")
        return row


def _policy_losses(model, b: dict, stage: str, config: TrainConfig) -> dict:
    """The policy stages' losses on one interaction batch (the encoder frozen for actor and affordance)."""
    frozen = stage in ("actor", "affordance")
    with torch.set_grad_enabled(not frozen):
        enc = model.encode(b["points"], b["normals"], X_WC=b["X_WC"])
    if frozen:
        enc = dataclasses.replace(enc, per_point=tuple(t.detach() for t in enc.per_point))
    terms = ("critic", "actor", "affordance") if stage == "joint" else (stage,)
    return losses(model, enc, cloud=b["cloud"], point=b["point"], R_WG=b["R_WG"], primitive=b["primitive"],
                  label=b["label"], proposals=config.proposals,
                  top_k=config.topk if config.affordance_target == "topk" else None, terms=terms,
                  affordance_at=_affordance_points(b, config) if "affordance" in terms else None)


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


@torch.no_grad()
def critic_f1(model, batches: list[dict]) -> float:
    model.eval()
    preds, labels = [], []
    for b in batches:
        enc = model.encode(b["points"], b["normals"], X_WC=b["X_WC"])
        s = model.score(enc, b["cloud"], b["point"], b["R_WG"], b["primitive"])
        preds.append((s > 0.5).cpu().numpy())
        labels.append((b["label"] > 0.5).cpu().numpy())
    model.train()
    return f1_score(np.concatenate(preds), np.concatenate(labels))


@torch.no_grad()
def feature_spread(model, batch: dict) -> float:
    """How much the encoder's first per-point features vary over points, relative to their size
    (learning.pointnet2.spread)."""
    model.eval()
    f = model.encode(batch["points"], batch["normals"], X_WC=batch["X_WC"]).per_point[0]
    model.train()
    return spread(f)


CLOUD_STAGES = ("part_kind", "handle")


class CloudStage:
    """The part-kind head (stage part_kind) or its handle output (stage handle), made when the
    stage starts: it adds the head or output to the model and learns the labels of whole clouds,
    config.clouds_per_batch (8 where that is 0) of config.n_points a step, drawn uniformly."""

    def __init__(self, *, stage: str, model, config: TrainConfig, train_set: Dataset, val_set: Dataset, step: int,
                 device) -> None:
        self.stage, self.device = stage, device
        n = config.clouds_per_batch or 8
        self.clouds = CloudLoader(train_set, clouds=n, n_points=config.n_points,
                                  seed=config.seed + (200 if stage == "part_kind" else 300) + step)
        self.val_clouds = [cloud_tensors(b, device) for b in _val_cloud_batches(val_set, train_set, config, n)]
        self.weight = None  # part_kind: (K,) per-kind weights or None; handle: the handle points' weight
        if stage == "part_kind":
            model.add_part_kind_head()
            if config.part_kind_balance:
                w = kind_weights(kind_counts(train_set), config.part_kind_balance)
                self.weight = torch.as_tensor(w, dtype=next(model.parameters()).dtype, device=device)
                tqdm.write("part-kind loss weights " + ", ".join(f"{k} {v:.3f}" for k, v in zip(PART_KINDS, w)))
        else:
            model.add_handle_head()
            counts = handle_counts(train_set)
            self.weight = float(counts[0] / max(counts[1], 1))
            tqdm.write(f"handle points {counts[1]} of {counts.sum()}: loss weight {self.weight:.1f}")

    def losses(self, model, stage: str) -> tuple[dict, torch.Tensor]:
        """The stage's loss on the next cloud batch, and the objective (the same)."""
        b = cloud_tensors(self.clouds.batch(), self.device)
        if stage == "part_kind":
            loss = {"part_kind": part_kind_loss(model.part_kind_logits(b["points"], b["normals"]), b["part_kind"],
                                                self.weight)}
        else:
            loss = {"handle": handle_loss(model.part_kind_head.handle_logits(_frozen_features(model, b)), b["handle"],
                                          self.weight)}
        return loss, loss[stage]

    def validate(self, model) -> dict:
        """The head's per-kind recall, or the handle output's precision and recall, on the
        validation clouds."""
        if self.stage == "part_kind":
            return part_kind_recall(model, self.val_clouds)
        return handle_validation(model, self.val_clouds)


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


def adaptive_round(*, model, config: TrainConfig, round_index: int, device) -> None:
    """One round of online adaptive collection: for each configured primitive, config.adaptive_observations
    units whose interactions the current critic picks, appended to config.data. Round r of
    primitive k is seeded config.adaptive_seed + 97 r + k; a round the data already holds is not
    collected again."""
    from eqv_planner.data.adaptive import collect_adaptive, dataset_physics
    from eqv_planner.data.collect import CollectConfig

    @torch.no_grad()
    def score_fn(obs, idx, R, primitive):
        model.eval()
        scores = score_actions(model, model.encode_observation(obs, device=device), point_index=idx, R_WG=R,
                               primitive=primitive)
        model.train()
        return scores

    physics = dataset_physics(config.data)  # the trials it appends are labelled as the data's were
    for k, primitive in enumerate(config.primitives):
        done = collect_adaptive(out=config.data, config=CollectConfig(observations=config.adaptive_observations,
                                                                      seed=config.adaptive_seed + 97 * round_index + k,
                                                                      physics=physics),
                                score_fn=score_fn, primitive=primitive)
        if done.units_skipped:
            tqdm.write(f"adaptive round {round_index} ({primitive}): {config.data} already holds it (run {done.run}); "
                       "not collected again (set train.adaptive_seed for new units)")
