"""Observation -> ranked actions, from a trained model (no ground-truth labels used, unless a
diagnostic passes them in as `candidates`)."""

from dataclasses import dataclass

import numpy as np
import torch

from eqv_planner.decide.clearance import ClearanceConfig, SeenSurface, blocked
from eqv_planner.learning.checkpoint import load_checkpoint
from eqv_planner.learning.common import score_actions
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.perception.observation import Observation
from eqv_planner.types import PRIMITIVES, Action, check_primitive


@dataclass(frozen=True)
class RankedAction:
    action: Action
    point_index: int
    affordance: float
    score: float
    clear: bool | None = None  # the clearance check's verdict; None: not checked


@dataclass(frozen=True)
class Decision:
    """affordance (N,) over the observed points (times the kind prior's weight where one was
    given: the map the points were ranked by); ranked: best first; part_kind_probs (N, 3)
    P(fixed, door, drawer) of each point where a kind prior was given, else None;
    kind_prior_applied: whether that prior weighted the map (KindPrior.min_points), else None;
    handle_probs (N,) P(handle) where the prior had a handle power, else None."""

    affordance: np.ndarray
    ranked: list
    part_kind_probs: np.ndarray | None = None
    kind_prior_applied: bool | None = None
    handle_probs: np.ndarray | None = None


class Policy:
    """affordance over all points (or the `candidates`) -> top-m points -> K proposals each -> scores,
    one batched pass."""

    def __init__(self, model, *, checkpoint: str = "(in memory)") -> None:
        self.model = model.eval()
        self.checkpoint = str(checkpoint)  # where the weights came from, for messages

    @classmethod
    def from_checkpoint(cls, path) -> "Policy":
        model, _ = load_checkpoint(path=path)
        return cls(model, checkpoint=path)

    def check_kind_prior(self, kind_prior: KindPrior | None, *, field: str = "kind_prior") -> None:
        """The one check that this policy's model can apply `kind_prior` (None: nothing to check): a
        part-kind head, and a handle output where kind_prior.handle_power > 0. Raises ValueError
        naming `field` (the config field the prior came from) and the checkpoint."""
        if kind_prior is None:
            return
        if not self.model.has_part_kind():
            raise ValueError(f"{field}.power={kind_prior.power}: this {self.model.kind!r} checkpoint ({self.checkpoint}) "
                             "has no part-kind head (train one with train.part_kind_steps > 0)")
        if kind_prior.handle_power and not self.model.has_handle():
            raise ValueError(f"{field}.handle_power={kind_prior.handle_power}: the part-kind head of this checkpoint "
                             f"({self.checkpoint}) has no handle output (train one with train.handle_steps > 0)")

    def decide(self, *, observation: Observation, primitive: str, top_points: int = 1, proposals: int = 100,
               seed: int = 0, candidates: np.ndarray | None = None,
               clearance: ClearanceConfig | None = None, kind_prior: KindPrior | None = None) -> list[RankedAction]:
        """Ranked actions (best first) at the top_points highest-affordance points (among
        `candidates`, an (N,) bool mask, when given). With `clearance`, the proposals whose gripper
        would start among the observed points (a push's approach too), or with clearance.hidden_limit
        too much in the space hidden behind them, rank after all the others,
        and where none of those points has a clear one, the next points by affordance are tried,
        one at a time (seed + 1, + 2, ...), up to clearance.fallback_points points in all. With
        `kind_prior`, the points are ranked by the map times the model's part-kind head's
        P(kind_prior.part_kind)^kind_prior.power (a checkpoint trained with train.part_kind_steps),
        and its P(handle)^kind_prior.handle_power (one trained with train.handle_steps)."""
        return self.decide_with_affordance(observation=observation, primitive=primitive, top_points=top_points,
                                           proposals=proposals, seed=seed, candidates=candidates,
                                           clearance=clearance, kind_prior=kind_prior).ranked

    @torch.no_grad()
    def decide_with_affordance(self, *, observation: Observation, primitive: str, top_points: int = 1,
                               proposals: int = 100, seed: int = 0, candidates: np.ndarray | None = None,
                               clearance: ClearanceConfig | None = None,
                               kind_prior: KindPrior | None = None) -> Decision:
        """`decide`, with the affordance map it ranked the points by (for views and diagnostics)."""
        check_primitive(primitive)
        if kind_prior is not None and not isinstance(kind_prior, KindPrior):
            raise ValueError(f"kind_prior={kind_prior!r}: expected a KindPrior or None")
        self.check_kind_prior(kind_prior)
        n = len(observation.p_W)
        if candidates is not None:
            candidates = np.asarray(candidates)
            if candidates.shape != (n,) or candidates.dtype != bool or not candidates.any():
                raise ValueError(f"candidates: shape {candidates.shape}, dtype {candidates.dtype}, "
                                 f"{int(candidates.sum()) if candidates.dtype == bool else '?'} true; "
                                 f"expected an ({n},) bool mask with at least one true")
        enc = self.encode(observation)
        aff = self.affordance(enc, primitive)
        probs = handle = None
        if kind_prior is not None:
            probs, handle = (self.model.part_kind_and_handle_probs(observation) if kind_prior.handle_power
                             else (self.model.part_kind_probs(observation), None))
            aff = aff * kind_prior.weight(probs, handle)
        order = np.argsort(-aff, kind="stable")
        if candidates is not None:
            order = order[candidates[order]]
        # Points in affordance order: the top_points first, then (with clearance, while nothing
        # proposed so far is clear) one more at a time, up to clearance.fallback_points in all.
        groups = [order[:top_points]]
        if clearance is not None:
            groups += [order[i:i + 1] for i in range(top_points, min(clearance.fallback_points, len(order)))]
        seen = (SeenSurface.from_observation(observation)
                if clearance is not None and clearance.hidden_limit is not None else None)
        ranked = []
        for g, top in enumerate(groups):
            R, s = self.score_proposals(enc, point_index=top, primitive=[primitive] * len(top), proposals=proposals,
                                        seed=seed + g)
            clear = np.full(s.shape, None, dtype=object)
            if clearance is not None:
                for i, k in enumerate(top):
                    clear[i] = ~blocked(p_W=observation.p_W, point_W=observation.p_W[k], R_WG=R[i],
                                        primitive=primitive, config=clearance, seen=seen)
            ranked += [(float(s[i, j]), int(k), R[i, j], clear[i, j]) for i, k in enumerate(top)
                       for j in range(proposals)]
            if clearance is None or any(bool(c) for c in clear.ravel()):
                break
        ranked.sort(key=lambda r: (r[3] is not None and not r[3], -r[0]))  # blocked ones last
        out = [RankedAction(action=Action(p_W=observation.p_W[k], R_WG=orthonormal(R_WG), primitive=primitive),
                            point_index=k, affordance=float(aff[k]), score=score,
                            clear=None if ok is None else bool(ok)) for score, k, R_WG, ok in ranked]
        return Decision(affordance=aff, ranked=out, part_kind_probs=probs, handle_probs=handle,
                        kind_prior_applied=None if probs is None else kind_prior.applies(probs))

    @torch.no_grad()
    def encode(self, observation: Observation):
        return self.model.encode_observation(observation)

    @torch.no_grad()
    def affordance(self, enc, primitive: str) -> np.ndarray:
        """(N,) affordance over the encoded cloud's points."""
        check_primitive(primitive)
        return self.model.affordance(enc, torch.tensor([PRIMITIVES.index(primitive)]))[0].numpy()

    @torch.no_grad()
    def score_proposals(self, enc, *, point_index: np.ndarray, primitive: list, proposals: int,
                        seed: int) -> tuple[np.ndarray, np.ndarray]:
        """K = proposals actor samples at each of m points (primitive[i] at point_index[i]) and the
        critic's scores: R (m, K, 3, 3) float64 (not yet re-orthonormalized), s (m, K)."""
        for p in set(primitive):
            check_primitive(p)
        model = self.model
        m = len(point_index)
        g = torch.Generator().manual_seed(seed)
        z = torch.randn(m, proposals, model.latent_dim, generator=g)
        point = torch.as_tensor(np.asarray(point_index), dtype=torch.long)
        primitive_ids = torch.as_tensor([PRIMITIVES.index(p) for p in primitive], dtype=torch.long)
        R = model.propose(enc, torch.zeros(m, dtype=torch.long), point, primitive_ids, z)  # (m, K, 3, 3)
        s = score_actions(model, enc, point_index=point.repeat_interleave(proposals), R_WG=R.reshape(-1, 3, 3),
                          primitive=[p for p in primitive for _ in range(proposals)]).reshape(m, proposals)
        return R.double().numpy(), s


def orthonormal(R: np.ndarray) -> np.ndarray:
    """The rotation nearest a float32-rounded one (SVD), so Drake accepts it as a RotationMatrix."""
    U, _, Vt = np.linalg.svd(R)
    return U @ np.diag([1, 1, np.linalg.det(U @ Vt)]) @ Vt
