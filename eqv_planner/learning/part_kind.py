"""A per-point part-kind head: P(fixed, door, drawer) of each observed point, SE(3)-invariant.

The critic's batches never ask the shared encoder which part a point is on, and it holds little
of that (docs/FINDINGS.md: a head on its frozen features finds 53 % of
door points on training-category shapes, 16 % on test categories). Supervised per point on the
observation's labels (free in simulation), a copy of the encoder learns it; multiplied into the
affordance map as a prior it moves the top point off the carcass. Its own encoder, so training it
leaves the critic, the actor and the map exactly as they were. Invariant by construction: the
MLP reads only the encoder's invariant features.

An optional handle output, P(handle) per point, reads the same features: a pull succeeds at a
handle 62-83 % of the time and at 0-18 % elsewhere on its part
(docs/FINDINGS.md), and P(kind) sees a handle, which stands off its part's
face, as carcass as often as not. It is trained after the kind head with the encoder frozen
(train.handle_steps), so adding it leaves P(kind) bit for bit.
"""

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from eqv_planner.types import PART_KINDS, KindPriorConfig

from .common import mlp
from .encoder import EncoderConfig, VNDGCNNEncoder


class PartKindHead(nn.Module):
    """points (U, N, 3) [, normals] -> logits (U, N, len(PART_KINDS)); with a handle output,
    handle_logits(features) -> (U, N)."""

    def __init__(self, encoder_config: EncoderConfig, *, handle: bool = False) -> None:
        super().__init__()
        self.encoder = VNDGCNNEncoder(encoder_config)
        self.head = mlp([3 * encoder_config.out_width, 128, 64, len(PART_KINDS)])
        self.handle_head = None
        if handle:
            self.add_handle()

    def add_handle(self) -> None:
        if self.handle_head is None:
            p = next(self.parameters())
            self.handle_head = mlp([3 * self.encoder.config.out_width, 64, 1]).to(device=p.device, dtype=p.dtype)

    def features(self, points: torch.Tensor, normals: torch.Tensor | None = None) -> torch.Tensor:
        """(U, N, 3 out_width) invariant features, which both outputs read."""
        return self.encoder(points, normals if self.encoder.config.normals else None)[0]

    def forward(self, points: torch.Tensor, normals: torch.Tensor | None = None) -> torch.Tensor:
        return self.head(self.features(points, normals))

    def handle_logits(self, features: torch.Tensor) -> torch.Tensor:
        """features (U, N, D) -> (U, N) logits of P(handle)."""
        if self.handle_head is None:
            raise ValueError("this part-kind head has no handle output: train one with train.handle_steps > 0")
        return self.handle_head(features)[..., 0]


def handle_loss(logits: torch.Tensor, handle: torch.Tensor, pos_weight: float) -> torch.Tensor:
    """Binary cross-entropy over all points: logits (U, N), handle (U, N) bool; handle points
    weighted by pos_weight (the non-handle / handle ratio of the training points makes both halves
    of the loss weigh alike: handles are 2-4 % of the points)."""
    w = torch.as_tensor(pos_weight, dtype=logits.dtype, device=logits.device)
    return nn.functional.binary_cross_entropy_with_logits(logits, handle.to(logits.dtype), pos_weight=w)


def handle_precision_recall(pred: np.ndarray, handle: np.ndarray) -> dict:
    """Precision and recall of predicted handle points (NaN where undefined)."""
    pred, handle = np.asarray(pred, bool).ravel(), np.asarray(handle, bool).ravel()
    tp = int((pred & handle).sum())
    return {"precision": tp / int(pred.sum()) if pred.any() else float("nan"),
            "recall": tp / int(handle.sum()) if handle.any() else float("nan")}


def part_kind_loss(logits: torch.Tensor, part_kind: torch.Tensor, weight: torch.Tensor | None = None) -> torch.Tensor:
    """Cross-entropy over all points: logits (U, N, K), part_kind (U, N) int64 PART_KINDS codes,
    weight (K,) per kind or None (the weighted mean over points, as torch's)."""
    return nn.functional.cross_entropy(logits.reshape(-1, logits.shape[-1]), part_kind.reshape(-1), weight=weight)


def kind_weights(counts: np.ndarray, balance: float) -> np.ndarray:
    """(K,) point counts per kind -> (K,) loss weights share^-balance, mean 1 over the points.

    Drawers are 15 % of the training clouds' points: plain cross-entropy (balance 0) lets the head
    call a drawer's front carcass and lose little. At 1 every kind weighs as much as the others.
    A kind with no points gets weight 0 (nothing to weigh)."""
    counts = np.asarray(counts, dtype=np.float64)
    share = counts / counts.sum()
    w = np.where(share > 0, np.maximum(share, 1e-12) ** -float(balance), 0.0)
    return w / float((share * w).sum())


def confusion(pred: np.ndarray, part_kind: np.ndarray) -> np.ndarray:
    """(K, K) counts, rows the true kind, columns the predicted one."""
    K = len(PART_KINDS)
    out = np.zeros((K, K), dtype=np.int64)
    np.add.at(out, (np.asarray(part_kind).ravel(), np.asarray(pred).ravel()), 1)
    return out


def recall(conf: np.ndarray) -> dict:
    """Per-kind share of its points predicted as that kind (NaN for a kind with no points)."""
    n = conf.sum(1)
    return {k: float(conf[i, i] / n[i]) if n[i] else float("nan") for i, k in enumerate(PART_KINDS)}


@dataclass(frozen=True)
class KindPrior:
    """The affordance map multiplied by P(part_kind)^power before the top points are taken.

    min_points: the prior applies only to a cloud with at least this many points of
    P(part_kind) >= 0.5; elsewhere the map alone. A head that finds no part of the kind (a head
    that finds 1 % of test-category drawer points) ranks the points by noise, which moves the top
    point off the part the map had found.
    The shipped head's prior is power 0.125 with min_points 50 (of a cloud's 2048 points), and
    handle_power 1 on pulls, each chosen on held-out clouds before any episode ran
    (docs/FINDINGS.md). A
    stronger prior pulls pulls off their handles (the head sees a handle as carcass as often as
    not). min_points 0, the default, applies the prior to every cloud.
    handle_power: the map also times P(handle)^handle_power (a head with a handle output), on
    every cloud (the gate is about the kind); 0, the default, leaves it out. For pulls, which
    succeed at handles."""

    part_kind: str
    power: float = 0.125
    min_points: int = 0
    handle_power: float = 0.0

    def __post_init__(self) -> None:
        if self.part_kind not in PART_KINDS[1:]:
            raise ValueError(f"kind_prior.part_kind={self.part_kind!r}: allowed {list(PART_KINDS[1:])}")
        # The values' checks are the settings' own.
        KindPriorConfig(power=self.power, min_points=self.min_points, handle_power=self.handle_power)

    @classmethod
    def of(cls, config: KindPriorConfig, *, part_kind: str, handle: bool = True) -> "KindPrior":
        """The prior of `config` on `part_kind`; handle=False leaves P(handle) out (pushes do not grasp)."""
        return cls(part_kind=part_kind, power=config.power, min_points=config.min_points,
                   handle_power=config.handle_power if handle else 0.0)

    def applies(self, probs: np.ndarray) -> bool:
        """probs (N, K): does the head find enough of the kind in this cloud for the prior to apply?"""
        return int((probs[:, PART_KINDS.index(self.part_kind)] >= 0.5).sum()) >= self.min_points

    def weight(self, probs: np.ndarray, handle: np.ndarray | None = None) -> np.ndarray:
        """probs (N, K), handle (N,) P(handle) (needed when handle_power > 0) -> (N,)
        P(part_kind)^power (ones where the prior does not apply) x P(handle)^handle_power."""
        w = probs[:, PART_KINDS.index(self.part_kind)] ** self.power if self.applies(probs) else np.ones(len(probs))
        if self.handle_power:
            if handle is None:
                raise ValueError(f"kind_prior.handle_power={self.handle_power}: needs P(handle) (a head with a "
                                 "handle output)")
            w = w * handle ** self.handle_power
        return w
