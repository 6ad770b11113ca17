"""What EqvAfford and the baseline share: the interface, rotations from vectors, the losses."""

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from eqv_planner.types import PRIMITIVES, check_primitive

from .pointnet2 import spread

NUM_PRIMITIVES = len(PRIMITIVES)


def gram_schmidt(approach: torch.Tensor, closing: torch.Tensor) -> torch.Tensor:
    """Two vectors (..., 3) -> rotations (..., 3, 3) with columns [x_G, y_G, z_G]:
    z_G along `approach`, y_G = `closing` made orthogonal to it, x_G = y_G × z_G."""
    z = approach / torch.sqrt((approach * approach).sum(-1, keepdim=True) + 1e-12)
    y = closing
    for _ in range(2):  # twice: one pass leaves y off-orthogonal by eps/|y| when y ≈ ±z
        y = y - (y * z).sum(-1, keepdim=True) * z
        y = y / torch.sqrt((y * y).sum(-1, keepdim=True) + 1e-12)
    x = torch.cross(y, z, dim=-1)
    return torch.stack([x, y, z], dim=-1)


def geodesic_angle(R1: torch.Tensor, R2: torch.Tensor) -> torch.Tensor:
    """(..., 3, 3) x2 -> (...) rotation angle of R1ᵀR2 [rad]."""
    trace = (R1 * R2).sum((-1, -2))
    return torch.acos(torch.clamp((trace - 1.0) / 2.0, -1.0 + 1e-7, 1.0 - 1e-7))


def mlp(sizes: list[int]) -> nn.Sequential:
    layers = []
    for a, b in zip(sizes[:-2], sizes[1:-1]):
        layers += [nn.Linear(a, b), nn.LayerNorm(b), nn.LeakyReLU(0.2)]
    layers.append(nn.Linear(sizes[-2], sizes[-1]))
    return nn.Sequential(*layers)


def observation_tensors(observation, device=None) -> tuple[torch.Tensor, torch.Tensor]:
    """One Observation's p_W and n_W as float32 (1, N, 3) tensors on `device`."""
    t = lambda a: torch.as_tensor(a[None], dtype=torch.float32, device=device)  # noqa: E731
    return t(observation.p_W), t(observation.n_W)


@dataclass
class Encoding:
    """A model's per-point features for U clouds: whatever its heads need (model specific), and
    R_WA (U, 3, 3), the frame a model that is not equivariant read each cloud in (None: W)."""

    per_point: tuple  # tensors with leading (U, N)
    R_WA: torch.Tensor | None = None


@torch.no_grad()
def score_actions(model, enc: Encoding, *, point_index, R_WG, primitive) -> np.ndarray:
    """The critic's scores of M actions on one encoded cloud (an Encoding with U = 1, on any
    device): point_index (M,) integer indices into its points, R_WG (M, 3, 3) tool orientations
    (arrays or tensors; scored as float32), primitive one PRIMITIVES name for all M or a
    sequence of M names. Returns (M,) float32 scores in [0, 1] on the CPU. The model's mode
    (train or eval) is the caller's."""
    device = enc.per_point[0].device
    point = torch.as_tensor(point_index, dtype=torch.long, device=device)
    m = point.shape[0]
    names = [primitive] * m if isinstance(primitive, str) else list(primitive)
    if len(names) != m:
        raise ValueError(f"primitive: {len(names)} names for {m} actions; expected one name or one per action")
    for name in set(names):
        check_primitive(name)
    ids = torch.as_tensor([PRIMITIVES.index(p) for p in names], dtype=torch.long, device=device)
    R = torch.as_tensor(R_WG, dtype=torch.float32, device=device)
    return model.score(enc, torch.zeros(m, dtype=torch.long, device=device), point, R, ids).cpu().numpy()


def check_primitive_ids(primitive: torch.Tensor) -> None:
    if primitive.dtype not in (torch.int64, torch.int32):
        raise ValueError(f"primitive has dtype {primitive.dtype}; expected integer PRIMITIVES indices")
    if primitive.numel() and (primitive.min() < 0 or primitive.max() >= NUM_PRIMITIVES):
        raise ValueError(f"primitive ids must be in [0, {NUM_PRIMITIVES}); got {primitive.unique().tolist()}")


class AffordanceModel(nn.Module):
    """The interface training and evaluation use, for EqvAfford and the baseline alike.

    encode(points (U, N, 3), normals (U, N, 3) or None, *, X_WC (U, 4, 4) the camera poses, or None)
    -> Encoding; encode_observation(observation)
    affordance(enc, primitive (U,)) -> (U, N) in [0, 1]; affordance_at(enc, cloud, point,
    primitive) -> (M,) the same at chosen points (training batches mix primitives)
    propose(enc, cloud (M,), point (M,), primitive (M,), z (M, K, latent)) -> (M, K, 3, 3)
    score(enc, cloud (M,), point (M,), R_WG (M, 3, 3), primitive (M,)) -> (M,) in [0, 1]
    (score_logits: the same before the sigmoid, for the BCE loss).
    """

    kind = "abstract"
    latent_dim = 10

    def encode_observation(self, observation, device=None) -> Encoding:
        """One Observation's cloud (p_W and n_W as float32 on `device`, and its camera) -> its Encoding (U = 1)."""
        X_WC = torch.as_tensor(observation.X_WC[None], dtype=torch.float32, device=device)
        return self.encode(*observation_tensors(observation, device), X_WC=X_WC)

    def has_part_kind(self) -> bool:
        return getattr(self, "part_kind_head", None) is not None

    def has_handle(self) -> bool:
        return self.has_part_kind() and self.part_kind_head.handle_head is not None

    def add_part_kind_head(self) -> None:
        raise ValueError(f"a part-kind head is built for 'eqvafford' models only; this one is {self.kind!r}")

    def part_kind_logits(self, points: torch.Tensor, normals: torch.Tensor | None = None) -> torch.Tensor:
        raise ValueError(f"a {self.kind!r} model has no part-kind head")

    @torch.no_grad()
    def part_kind_probs(self, observation, device=None) -> np.ndarray:
        """One Observation -> (N, len(PART_KINDS)) float64 P(kind) of each point."""
        logits = self.part_kind_logits(*observation_tensors(observation, device))[0]
        return torch.softmax(logits.double(), -1).cpu().numpy()

    @torch.no_grad()
    def part_kind_and_handle_probs(self, observation, device=None) -> tuple[np.ndarray, np.ndarray]:
        """One Observation -> P(kind) (N, len(PART_KINDS)) and P(handle) (N,), float64, one pass."""
        if not self.has_handle():
            raise ValueError(f"this {self.kind!r} model has no handle output: train one with train.handle_steps > 0")
        logits, handle = self.part_kind_and_handle_logits(*observation_tensors(observation, device))
        return (torch.softmax(logits[0].double(), -1).cpu().numpy(),
                torch.sigmoid(handle[0].double()).cpu().numpy())

    @torch.no_grad()
    def feature_spreads(self, observation) -> dict[str, float]:
        """One Observation -> how much the per-point features the heads read vary over its points,
        by level where the encoder has levels (learning.pointnet2.spread; near 0: collapsed)."""
        return {"out": spread(self.invariant_features(self.encode_observation(observation)))}

    def score(self, enc, cloud, point, R_WG, primitive):
        return torch.sigmoid(self.score_logits(enc, cloud, point, R_WG, primitive))

    def invariant_features(self, enc: Encoding) -> torch.Tensor:
        """(U, N, D) per-point features the affordance head reads (invariant for EqvAfford)."""
        return enc.per_point[0]

    def affordance(self, enc: Encoding, primitive: torch.Tensor) -> torch.Tensor:
        f = self.invariant_features(enc)
        check_primitive_ids(primitive)
        e = self.primitive_embedding(primitive).unsqueeze(1).expand(-1, f.shape[1], -1)
        return torch.sigmoid(self.affordance_head(torch.cat([f, e], -1)).squeeze(-1))

    def affordance_at(self, enc: Encoding, cloud, point, primitive) -> torch.Tensor:
        check_primitive_ids(primitive)
        x = torch.cat([self.invariant_features(enc)[cloud, point], self.primitive_embedding(primitive)], -1)
        return torch.sigmoid(self.affordance_head(x).squeeze(-1))


def losses(model: AffordanceModel, enc: Encoding, *, cloud, point, R_WG, primitive, label, proposals: int = 16,
           top_k: int | None = None, terms=("critic", "actor", "affordance"),
           affordance_at: tuple | None = None) -> dict[str, torch.Tensor]:
    """Where2Act's three losses on one batch (each module trained through its own head):

    critic: BCE of score(R_WG) vs label; actor: min over `proposals` samples of the geodesic
    angle to R_WG, on positives; affordance: L2 to the mean (or top-k mean) of the detached
    critic scores of proposals at the same points, or at affordance_at = (cloud (A,), point
    (A,), primitive (A,)) where given. `terms`: which ones to compute.
    """
    out = {}
    if "critic" in terms:
        out["critic"] = nn.functional.binary_cross_entropy_with_logits(
            model.score_logits(enc, cloud, point, R_WG, primitive), label)
    if "actor" not in terms and "affordance" not in terms:
        return out

    def sample(cloud, point, primitive):  # (M, K, 3, 3) actor proposals at M points
        z = torch.randn(cloud.shape[0], proposals, model.latent_dim, dtype=enc.per_point[0].dtype, device=cloud.device)
        return model.propose(enc, cloud, point, primitive, z)

    if "actor" in terms:
        R_prop = sample(cloud, point, primitive)
        pos = label > 0.5
        if pos.any():
            angle = geodesic_angle(R_prop[pos], R_WG[pos].unsqueeze(1).expand(-1, proposals, -1, -1))
            out["actor"] = angle.min(dim=1).values.mean()
        else:
            out["actor"] = R_prop.sum() * 0.0
    if "affordance" in terms:
        a_cloud, a_point, a_prim = affordance_at if affordance_at is not None else (cloud, point, primitive)
        with torch.no_grad():
            # The actor's proposals at the batch's points serve again, unless the points differ.
            if affordance_at is not None or "actor" not in terms:
                R_prop = sample(a_cloud, a_point, a_prim)
            rep = lambda t: t.unsqueeze(1).expand(-1, proposals).reshape(-1)  # noqa: E731
            s = model.score(enc, rep(a_cloud), rep(a_point), R_prop.detach().reshape(-1, 3, 3), rep(a_prim))
            s = s.reshape(a_cloud.shape[0], proposals)
            target = s.topk(min(top_k, proposals), dim=1).values.mean(1) if top_k else s.mean(1)
        out["affordance"] = ((model.affordance_at(enc, a_cloud, a_point, a_prim) - target) ** 2).mean()
    return out
