"""VN-DGCNN segmentation encoder, channels-last, with exact SE(3) equivariance.

points (B, N, 3) [, normals (B, N, 3)] -> f_eqv (B, N, C, 3) equivariant, f_inv (B, N, 3C) invariant.
With `normals` on, each point enters as two vectors, its centred position and its unit normal.
Vector neurons take no cross products, so every feature of a flat patch lies in the span of its
in-plane edge vectors and the positions: the surface normal, which says which way is "into" a
door and how steeply a gripper meets it, is otherwise out of reach of the local features. Normals
rotate with the object and ignore translation, so equivariance stays exact.
The cloud is centred inside forward (exact translation invariance); the kNN graph is built on
the centred coordinates once (static, default) or recomputed on features in later blocks
(dynamic, as published). Edge features [x_j - x_i, x_i] go through a linear map, which equals
W1 x_j + W2 x_i: both terms are computed per point and only added per edge, so no layer runs
on the (B, N, k, C, 3) edge tensor except the nonlinearity.
"""

from dataclasses import dataclass, field
from typing import List

import torch
from torch import nn

from .vn import VNBatchNorm, VNBlock, VNInvariant, VNLinear, vn_leaky_relu


@dataclass
class EncoderConfig:
    k: int = 16  # neighbours per point
    widths: List[int] = field(default_factory=lambda: [21, 21, 21])  # vector channels per edge block
    global_width: int = 96  # vector channels of the global (mean-pooled) feature
    out_width: int = 48  # vector channels of f_eqv; f_inv has 3x as many numbers
    dynamic_graph: bool = False
    normals: bool = False  # the points' normals as a second input vector

    def __post_init__(self) -> None:
        if not isinstance(self.normals, bool):
            raise ValueError(f"encoder.normals={self.normals!r}: must be true or false")
        if not (isinstance(self.k, int) and 2 <= self.k <= 64):
            raise ValueError(f"encoder.k={self.k!r}: must be an integer in [2, 64]")
        if not self.widths or any(not (isinstance(w, int) and w >= 1) for w in self.widths):
            raise ValueError(f"encoder.widths={self.widths!r}: a non-empty list of positive integers")
        for name in ("global_width", "out_width"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 3):
                raise ValueError(f"encoder.{name}={v!r}: must be an integer >= 3")


def check_points(points: torch.Tensor, *, k: int) -> None:
    if not isinstance(points, torch.Tensor):
        raise ValueError(f"points is a {type(points).__name__}; expected a torch.Tensor (B, N, 3)")
    if points.dim() != 3 or points.shape[-1] != 3:
        raise ValueError(f"points has shape {tuple(points.shape)}; expected (B, N, 3)")
    if points.dtype not in (torch.float32, torch.float64):
        raise ValueError(f"points has dtype {points.dtype}; expected float32 or float64")
    if points.shape[1] < k:
        raise ValueError(f"points has N={points.shape[1]} points, fewer than k={k} neighbours")
    if not torch.isfinite(points).all():
        raise ValueError("points contain non-finite values (NaN or inf)")


def check_normals(normals, points: torch.Tensor) -> None:
    if normals is None:
        raise ValueError("this encoder takes normals (encoder.normals: true): pass normals (B, N, 3) with the points")
    if not isinstance(normals, torch.Tensor) or normals.shape != points.shape:
        shape = tuple(normals.shape) if isinstance(normals, torch.Tensor) else type(normals).__name__
        raise ValueError(f"normals has shape {shape}; expected the points' shape {tuple(points.shape)}")
    if not torch.isfinite(normals).all():
        raise ValueError("normals contain non-finite values (NaN or inf)")
    norm = normals.norm(dim=-1)
    if ((norm - 1).abs() > 1e-3).any():
        raise ValueError(f"normals must be unit vectors; norms range over [{float(norm.min()):.4g}, {float(norm.max()):.4g}]")


def knn(x: torch.Tensor, k: int, *, margin: int = 4) -> torch.Tensor:
    """(B, N, D) -> (B, N, k) indices of the k nearest points (the point itself included).

    Candidates from |x|² - 2x·y + |y|² in the input dtype, then the k nearest of the k + margin
    candidates by exact float64 differences: in float32 the expansion's cancellation (~1e-7 |x|²)
    flips near-tied neighbours under rotation (measured: 1 point in 1000, error 1.5e-3), and a
    full float64 distance matrix costs 4x more.
    """
    n = x.shape[1]
    sq = (x * x).sum(-1)
    d = sq.unsqueeze(2) - 2.0 * torch.matmul(x, x.transpose(1, 2)) + sq.unsqueeze(1)
    m = min(n, k + margin)
    cand = d.topk(m, dim=-1, largest=False).indices  # (B, N, m)
    if x.dtype == torch.float64 and m == k:
        return cand
    xd = x.double()
    diff = gather_points(xd, cand) - xd.unsqueeze(2)  # (B, N, m, D)
    exact = (diff * diff).sum(-1)
    order = exact.topk(k, dim=-1, largest=False).indices
    return torch.gather(cand, -1, order)


def gather_points(x: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """x (B, N, ...) and idx (B, N, k) -> (B, N, k, ...)."""
    B, N = x.shape[:2]
    flat = (idx + torch.arange(B, device=idx.device).view(B, 1, 1) * N).reshape(-1)
    return x.reshape(B * N, *x.shape[2:])[flat].reshape(*idx.shape, *x.shape[2:])


class VNEdgeConv(nn.Module):
    """One edge block: linear on [x_j - x_i, x_i], VN-LeakyReLU per edge, mean over k, norm BN."""

    def __init__(self, c_in: int, c_out: int) -> None:
        super().__init__()
        self.feat_nb, self.feat_ctr = VNLinear(c_in, c_out), VNLinear(c_in, c_out)
        self.dir_nb, self.dir_ctr = VNLinear(c_in, c_out), VNLinear(c_in, c_out)
        self.bn = VNBatchNorm(c_out)

    def forward(self, x: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
        edge = gather_points(self.feat_nb(x), idx) + self.feat_ctr(x).unsqueeze(2)
        direction = gather_points(self.dir_nb(x), idx) + self.dir_ctr(x).unsqueeze(2)
        return self.bn(vn_leaky_relu(edge, direction).mean(2))


class VNDGCNNEncoder(nn.Module):
    def __init__(self, config: EncoderConfig) -> None:
        super().__init__()
        self.config = config
        widths = config.widths
        self.edges = nn.ModuleList(
            [VNEdgeConv((2 if config.normals else 1) if i == 0 else widths[i - 1], w) for i, w in enumerate(widths)]
        )
        total = sum(widths)
        self.to_global = VNBlock(total, config.global_width)
        self.to_out = VNBlock(total + config.global_width, config.out_width)
        self.invariant = VNInvariant(config.out_width)

    def forward(self, points: torch.Tensor, normals: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """points (B, N, 3), normals (B, N, 3) unit (config.normals only) -> (f_inv (B, N, 3C), f_eqv (B, N, C, 3))."""
        check_points(points, k=self.config.k)
        x = points - points.mean(dim=1, keepdim=True)
        idx = knn(x, self.config.k)
        if self.config.normals:
            check_normals(normals, points)
            h = torch.stack([x, normals.to(x.dtype)], dim=2)  # (B, N, 2, 3)
        else:
            h = x.unsqueeze(2)  # (B, N, 1, 3)
        blocks = []
        for i, edge in enumerate(self.edges):
            if i > 0 and self.config.dynamic_graph:
                idx = knn(h.flatten(2), self.config.k)  # rotation-invariant feature distances
            h = edge(h, idx)
            blocks.append(h)
        h = torch.cat(blocks, dim=2)
        g = self.to_global(h).mean(dim=1, keepdim=True).expand(-1, h.shape[1], -1, -1)
        f_eqv = self.to_out(torch.cat([h, g], dim=2))
        return self.invariant(f_eqv), f_eqv
