"""EqvAfford: VN-DGCNN features and three heads, SE(3)-equivariant by construction.

- affordance a = D_a(f_inv, primitive) ∈ [0, 1]: invariant inputs only.
- proposal R = D_r(f_eqv, z, primitive) ∈ SO(3): the latent z and the primitive enter only as
  invariant gates on the vector channels (computed from f_inv, z, primitive); two VN-linear
  output vectors, Gram–Schmidt -> R(g·x) = R_g R(x).
- score s = D_s(f_inv, f_eqvᵀ R, primitive): f_eqv R holds the feature vectors' coordinates in
  the gripper frame, (f Qᵀ)(Q R) = f R, so s(g·x, R_g R) = s(x, R) exactly.
One shared encoder, one set of heads conditioned on a learned primitive embedding (an
invariant input): one encoding serves all six primitives, and they share what geometry says.
"""

from dataclasses import asdict, dataclass, field

import torch
from torch import nn

from .common import NUM_PRIMITIVES, AffordanceModel, Encoding, check_primitive_ids, gram_schmidt, mlp
from .encoder import EncoderConfig, VNDGCNNEncoder
from .part_kind import PartKindHead
from .vn import VNBlock, VNLinear


@dataclass
class EqvAffordConfig:
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    primitive_dim: int = 16
    hidden: int = 128
    latent_dim: int = 10
    # A part-kind head with its own encoder (learning/part_kind.py), trained by train's part_kind
    # stage; off in checkpoints made before it.
    part_kind: bool = False
    # Its handle output (train's handle stage); off in checkpoints made before it.
    part_kind_handle: bool = False

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "EqvAffordConfig":
        return cls(**{**d, "encoder": EncoderConfig(**d["encoder"])})


class EqvAfford(AffordanceModel):
    kind = "eqvafford"

    def __init__(self, config: EqvAffordConfig | None = None) -> None:
        super().__init__()
        self.config = config = config or EqvAffordConfig()
        self.latent_dim = config.latent_dim
        self.encoder = VNDGCNNEncoder(config.encoder)
        C = config.encoder.out_width
        D, P, H = 3 * C, config.primitive_dim, config.hidden
        self.primitive_embedding = nn.Embedding(NUM_PRIMITIVES, P)
        self.affordance_head = mlp([D + P, H, H // 2, 1])
        self.gates = mlp([D + P + config.latent_dim, H, C])
        self.actor_vn = nn.Sequential(VNBlock(C, C, batch_norm=False), VNLinear(C, 2))
        self.critic_head = mlp([D + 3 * C + P, H, H // 2, 1])
        self.part_kind_head = PartKindHead(config.encoder, handle=config.part_kind_handle) if config.part_kind else None

    def stage_parameters(self, stage: str) -> list:
        """Parameters trained in each stage: the critic stage trains the encoder with it; joint
        fine-tuning leaves the part-kind head alone (its loss is not in it)."""
        policy = [self.encoder, self.primitive_embedding, self.affordance_head, self.gates, self.actor_vn,
                  self.critic_head]
        heads = {"critic": [self.encoder, self.primitive_embedding, self.critic_head],
                 "actor": [self.gates, self.actor_vn], "affordance": [self.affordance_head], "joint": policy,
                 "part_kind": [self.part_kind_head] if self.part_kind_head is not None else [],
                 "handle": [self.part_kind_head.handle_head] if self.has_handle() else []}
        return [p for m in heads[stage] for p in m.parameters()]

    def add_part_kind_head(self) -> None:
        """A part-kind head whose encoder starts as a copy of this model's (the warm start that
        learned fastest, docs/FINDINGS.md). No-op when it has one."""
        if self.part_kind_head is not None:
            return
        self.config.part_kind = True
        head = PartKindHead(self.config.encoder)
        head.encoder.load_state_dict(self.encoder.state_dict())
        p = next(self.parameters())
        self.part_kind_head = head.to(device=p.device, dtype=p.dtype)

    def _require_part_kind(self) -> None:
        if self.part_kind_head is None:
            raise ValueError("this model has no part-kind head (config part_kind: false): train one with "
                             "train.part_kind_steps > 0")

    def add_handle_head(self) -> None:
        """A fresh handle output on the part-kind head's features. No-op when it has one."""
        if self.part_kind_head is None:
            raise ValueError("a handle output reads the part-kind head's features, and this model has none: "
                             "train one first (train.part_kind_steps > 0, or init_from a checkpoint with one)")
        self.part_kind_head.add_handle()
        self.config.part_kind_handle = True

    def part_kind_logits(self, points: torch.Tensor, normals: torch.Tensor | None = None) -> torch.Tensor:
        """points, normals (U, N, 3) -> (U, N, len(PART_KINDS)) logits, invariant under SE(3)."""
        self._require_part_kind()
        return self.part_kind_head(points, normals)

    def part_kind_and_handle_logits(self, points: torch.Tensor, normals: torch.Tensor | None = None):
        """points, normals (U, N, 3) -> logits (U, N, len(PART_KINDS)) and (U, N) of P(handle), one
        encoder pass; both invariant under SE(3)."""
        self._require_part_kind()
        f = self.part_kind_head.features(points, normals)
        return self.part_kind_head.head(f), self.part_kind_head.handle_logits(f)

    def encode(self, points: torch.Tensor, normals: torch.Tensor | None = None, *, X_WC=None) -> Encoding:
        """points, normals (U, N, 3) -> Encoding((f_inv (U, N, 3C), f_eqv (U, N, C, 3))). The
        normals are read only by an encoder made with encoder.normals; the camera poses X_WC are
        not read: an equivariant model needs no canonical frame."""
        return Encoding(per_point=self.encoder(points, normals if self.config.encoder.normals else None))

    def proposal_vectors(self, enc, cloud, point, primitive, z):
        """z (M, K, latent) -> the two raw equivariant vectors (M, K, 2, 3) behind each proposal."""
        f_inv, f_eqv = enc.per_point
        check_primitive_ids(primitive)
        K = z.shape[1]
        inv = torch.cat([f_inv[cloud, point], self.primitive_embedding(primitive)], -1)  # (M, D+P)
        gates = torch.sigmoid(self.gates(torch.cat([inv.unsqueeze(1).expand(-1, K, -1), z], -1)))  # (M, K, C)
        return self.actor_vn(f_eqv[cloud, point].unsqueeze(1) * gates.unsqueeze(-1))

    def propose(self, enc, cloud, point, primitive, z):
        """z (M, K, latent) -> R (M, K, 3, 3), columns [x_G, y_G, z_G]."""
        out = self.proposal_vectors(enc, cloud, point, primitive, z)
        return gram_schmidt(out[..., 0, :], out[..., 1, :])

    def score_logits(self, enc, cloud, point, R_WG, primitive):
        f_inv, f_eqv = enc.per_point
        check_primitive_ids(primitive)
        in_gripper = torch.matmul(f_eqv[cloud, point], R_WG)  # (M, C, 3): (f Qᵀ)(Q R) = f R
        x = torch.cat([f_inv[cloud, point], in_gripper.flatten(1), self.primitive_embedding(primitive)], -1)
        return self.critic_head(x).squeeze(-1)
