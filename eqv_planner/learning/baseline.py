"""The Where2Act baseline: PointNet++ features and the same three heads, the action given as
raw numbers (the first two columns of its rotation, i.e. Where2Act's 6D), so nothing is equivariant.

It reads the cloud, and gives and takes actions, in its upright camera frame A (input_frame, the
default): Where2Act feeds its network the cloud in the frame of a camera that stands upright
(no roll), and A is that frame here, built from the optical axis and world up. Our cameras are
drawn upright relative to the object, so in the z setting A is the camera frame with its axes
renamed; in SO(3) the object leans in it. `world` reads world-frame numbers (the shipped
baseline's input).
"""

from dataclasses import asdict, dataclass, field

import torch
from torch import nn

from .common import NUM_PRIMITIVES, AffordanceModel, Encoding, check_primitive_ids, gram_schmidt, mlp
from .encoder import check_points
from .pointnet2 import PointNet2Config, PointNet2Seg

INPUT_FRAMES = ("upright_camera", "world")


@dataclass
class Where2ActConfig:
    backbone: PointNet2Config = field(default_factory=PointNet2Config)
    primitive_dim: int = 16
    hidden: int = 128
    latent_dim: int = 10
    input_frame: str = "upright_camera"  # or "world"

    def __post_init__(self) -> None:
        if self.input_frame not in INPUT_FRAMES:
            raise ValueError(f"where2act.input_frame={self.input_frame!r}: allowed {list(INPUT_FRAMES)}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "Where2ActConfig":
        # A config saved before a field existed was built without what it adds.
        before = {"point_input": "none", "norm": "layer", "xyz_features": False}
        return cls(**{"input_frame": "world", **d, "backbone": PointNet2Config(**{**before, **d["backbone"]})})


def upright_camera_rotation(X_WC: torch.Tensor) -> torch.Tensor:
    """Camera poses X_WC (U, 4, 4) -> R_WA (U, 3, 3), the camera's view without its roll: x_A the
    optical axis (z_C), y_A = up × x_A (left), z_A = x_A × y_A (world up made orthogonal to the
    axis). A camera looking straight up or down has no upright: its image's up (-y_C) stands in."""
    R_WC = X_WC[..., :3, :3]
    x = R_WC[..., :, 2]
    up = torch.zeros_like(x)
    up[..., 2] = 1.0
    y = torch.cross(up, x, dim=-1)
    steep = y.norm(dim=-1, keepdim=True) < 1e-3
    y = torch.where(steep, torch.cross(-R_WC[..., :, 1], x, dim=-1), y)
    y = y / y.norm(dim=-1, keepdim=True)
    return torch.stack([x, y, torch.cross(x, y, dim=-1)], dim=-1)


class Where2Act(AffordanceModel):
    kind = "where2act"

    def __init__(self, config: Where2ActConfig | None = None) -> None:
        super().__init__()
        self.config = config = config or Where2ActConfig()
        self.latent_dim = config.latent_dim
        self.backbone = PointNet2Seg(config.backbone)
        F, P, H = config.backbone.out_dim, config.primitive_dim, config.hidden
        self.primitive_embedding = nn.Embedding(NUM_PRIMITIVES, P)
        self.affordance_head = mlp([F + P, H, H // 2, 1])
        self.actor_head = mlp([F + P + config.latent_dim, H, H, 6])
        self.critic_head = mlp([F + 6 + P, H, H // 2, 1])

    def stage_parameters(self, stage: str) -> list:
        heads = {"critic": [self.backbone, self.primitive_embedding, self.critic_head],
                 "actor": [self.actor_head], "affordance": [self.affordance_head], "joint": [self]}
        return [p for m in heads[stage] for p in m.parameters()]

    def encode(self, points: torch.Tensor, normals: torch.Tensor | None = None, *, X_WC=None) -> Encoding:
        """points (U, N, 3) [, X_WC (U, 4, 4): the clouds' camera poses, which input_frame
        upright_camera needs] -> Encoding((f (U, N, F),), R_WA (U, 3, 3) or None for W); the
        normals are ignored: the published baseline reads xyz only."""
        check_points(points, k=3)  # 3-NN interpolation needs 3 points
        points_in, R_WA = self._in_input_frame(points, X_WC)
        return Encoding(per_point=(self.backbone(points_in),), R_WA=R_WA)

    def _in_input_frame(self, points: torch.Tensor, X_WC) -> tuple[torch.Tensor, torch.Tensor | None]:
        """points (U, N, 3) in W -> the same in the frame the model reads them in, and R_WA (U, 3, 3)
        (None: W)."""
        if self.config.input_frame == "world":
            return points, None
        if not (isinstance(X_WC, torch.Tensor) and X_WC.shape == (points.shape[0], 4, 4)):
            shape = tuple(X_WC.shape) if isinstance(X_WC, torch.Tensor) else X_WC
            raise ValueError(f"X_WC={shape!r}: this baseline reads each cloud in its upright camera frame "
                             f"(input_frame: upright_camera) and needs the camera poses, ({points.shape[0]}, 4, 4)")
        R_WA = upright_camera_rotation(X_WC.to(points.dtype))
        return torch.matmul(points, R_WA), R_WA  # rows: p_Aᵀ = p_Wᵀ R_WA

    @torch.no_grad()
    def feature_spreads(self, observation) -> dict[str, float]:
        """One Observation -> each PointNet++ level's spread over points (sa0.., fp0..; the last is
        what the heads read), in the frame the model reads the cloud in."""
        t = lambda a: torch.as_tensor(a[None], dtype=torch.float32)  # noqa: E731
        return self.backbone.spreads(self._in_input_frame(t(observation.p_W), t(observation.X_WC))[0])

    def propose(self, enc, cloud, point, primitive, z):
        (f,) = enc.per_point
        check_primitive_ids(primitive)
        K = z.shape[1]
        x = torch.cat([f[cloud, point], self.primitive_embedding(primitive)], -1).unsqueeze(1).expand(-1, K, -1)
        six = self.actor_head(torch.cat([x, z], -1))  # (M, K, 6): approach and closing, raw, in A
        R = gram_schmidt(six[..., :3], six[..., 3:])
        return R if enc.R_WA is None else torch.matmul(enc.R_WA[cloud].unsqueeze(1), R)  # R_WG = R_WA R_AG

    def score_logits(self, enc, cloud, point, R_WG, primitive):
        (f,) = enc.per_point
        check_primitive_ids(primitive)
        R = R_WG if enc.R_WA is None else torch.matmul(enc.R_WA[cloud].transpose(-1, -2), R_WG)  # R_AG
        six = torch.cat([R[..., :, 2], R[..., :, 1]], -1)  # raw numbers in the frame it read the cloud in
        return self.critic_head(torch.cat([f[cloud, point], six, self.primitive_embedding(primitive)], -1)).squeeze(-1)
