"""PointNet++ (single-scale grouping) segmentation backbone in plain PyTorch, as in Where2Act:
farthest point sampling, ball query, set abstraction, feature propagation. No compiled ops.

As Where2Act's (its PointNet2SemSegSSG, fed the cloud twice, `pcs.repeat(1, 1, 2)`): the first
level reads each neighbour's centred coordinates as features beside its offset from the centroid,
and every shared MLP layer is a bias-free linear map, batch norm over all points and neighbours,
ReLU. The first version of this baseline normalised each point on its own (LayerNorm); its
features did not vary over points (docs/FINDINGS.md), and `norm: layer` keeps it readable.

points (B, N, 3) -> per-point features (B, N, F). Not equivariant (it sees raw coordinates);
the cloud is centred first so only rotation, not translation, changes its view.
"""

from dataclasses import dataclass, field
from typing import List

import torch
from torch import nn


@dataclass
class PointNet2Config:
    # Per set-abstraction level: centroids, radius [m], neighbours, MLP widths.
    npoints: List[int] = field(default_factory=lambda: [512, 128, 32, 8])
    radii: List[float] = field(default_factory=lambda: [0.08, 0.2, 0.5, 1.2])
    nsamples: List[int] = field(default_factory=lambda: [32, 32, 32, 8])
    mlps: List[List[int]] = field(
        default_factory=lambda: [[32, 32, 64], [64, 64, 128], [128, 128, 256], [256, 256, 512]])
    out_dim: int = 128
    # Per-point input of the finest feature-propagation step, as PointNet++ segmentation feeds
    # its input points there: "xyz" (the centred coordinates) or "none" (only features
    # interpolated from 512 centroids, so neighbours look nearly alike: per-point features built
    # that way collapse to one vector in training, docs/FINDINGS.md).
    point_input: str = "xyz"
    # Shared-MLP normalisation: "batch" (Where2Act's: over all points and neighbours of the batch)
    # or "layer" (each point alone, as the first version of this baseline).
    norm: str = "batch"
    # The first level's features: the neighbours' centred coordinates (Where2Act's), or none.
    xyz_features: bool = True

    def __post_init__(self) -> None:
        if self.point_input not in ("xyz", "none"):
            raise ValueError(f"pointnet2.point_input={self.point_input!r}: allowed ['xyz', 'none']")
        if self.norm not in NORMS:
            raise ValueError(f"pointnet2.norm={self.norm!r}: allowed {list(NORMS)}")
        n = len(self.npoints)
        if not (len(self.radii) == len(self.nsamples) == len(self.mlps) == n) or n == 0:
            raise ValueError("pointnet2: npoints, radii, nsamples and mlps must have the same, non-zero length")


def spread(f: torch.Tensor) -> float:
    """How much features f (B, N, ...) vary over their N points, relative to their size: the mean
    over channels of the std over points over the mean magnitude. Near zero, every point looks
    alike (a collapsed encoder: the heads can read the action only, and a map is flat)."""
    f = f.flatten(2)
    return float(f.std(1).mean() / (f.abs().mean() + 1e-12))


def farthest_point_sample(x: torch.Tensor, n: int) -> torch.Tensor:
    """(B, N, 3) -> (B, n) indices, starting at index 0 (deterministic)."""
    B, N, _ = x.shape
    idx = torch.zeros(B, n, dtype=torch.long)
    dist = torch.full((B, N), float("inf"), dtype=x.dtype)
    far = torch.zeros(B, dtype=torch.long)
    rows = torch.arange(B)
    for i in range(n):
        idx[:, i] = far
        d = ((x - x[rows, far].unsqueeze(1)) ** 2).sum(-1)
        dist = torch.minimum(dist, d)
        far = dist.argmax(-1)
    return idx


def index_points(x: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """x (B, N, C), idx (B, ...) -> (B, ..., C)."""
    B = x.shape[0]
    batch = torch.arange(B).view(B, *([1] * (idx.dim() - 1)))
    return x[batch, idx]


def ball_query(radius: float, nsample: int, xyz: torch.Tensor, centres: torch.Tensor) -> torch.Tensor:
    """(B, N, 3), (B, S, 3) -> (B, S, nsample): the first nsample points within radius (by
    index), padded with the first one found (the centre itself is always within)."""
    d = torch.cdist(centres, xyz) ** 2  # (B, S, N)
    N = xyz.shape[1]
    order = torch.arange(N).expand_as(d).clone()
    order[d > radius * radius] = N
    idx = order.sort(-1).values[..., :nsample]
    first = idx[..., :1].expand_as(idx)
    return torch.where(idx == N, first, idx)


class PointBatchNorm(nn.BatchNorm1d):
    """Batch norm of the last (channel) axis over every leading one: (..., C) -> (..., C), i.e.
    statistics over all clouds, points and neighbours, as BatchNorm2d on (B, C, S, k) does."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return super().forward(x.reshape(-1, x.shape[-1])).reshape(x.shape)


NORMS = ("batch", "layer")


def shared_mlp(sizes: list[int], norm: str = "batch") -> nn.Sequential:
    """Linear, norm, ReLU per layer; a batch-normed layer has no bias (the norm's shift is one)."""
    layers = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        if norm == "batch":
            layers += [nn.Linear(a, b, bias=False), PointBatchNorm(b), nn.ReLU()]
        else:
            layers += [nn.Linear(a, b), nn.LayerNorm(b), nn.ReLU()]
    return nn.Sequential(*layers)


class SetAbstraction(nn.Module):
    def __init__(self, npoint: int, radius: float, nsample: int, c_in: int, widths: list[int], norm: str) -> None:
        super().__init__()
        self.npoint, self.radius, self.nsample = npoint, radius, nsample
        self.mlp = shared_mlp([c_in + 3, *widths], norm)

    def forward(self, xyz: torch.Tensor, feats: torch.Tensor | None):
        centres = index_points(xyz, farthest_point_sample(xyz, min(self.npoint, xyz.shape[1])))
        group = ball_query(self.radius, self.nsample, xyz, centres)  # (B, S, ns)
        rel = index_points(xyz, group) - centres.unsqueeze(2)
        x = rel if feats is None else torch.cat([rel, index_points(feats, group)], -1)
        return centres, self.mlp(x).max(dim=2).values


class FeaturePropagation(nn.Module):
    def __init__(self, c_in: int, widths: list[int], norm: str) -> None:
        super().__init__()
        self.mlp = shared_mlp([c_in, *widths], norm)

    def forward(self, xyz1, xyz2, feats1, feats2):
        """Interpolate feats2 (at xyz2) onto xyz1 by inverse distance of the 3 nearest."""
        d = torch.cdist(xyz1, xyz2)
        k = min(3, xyz2.shape[1])
        dist, idx = d.topk(k, dim=-1, largest=False)
        w = 1.0 / (dist + 1e-8)
        w = w / w.sum(-1, keepdim=True)
        interp = (index_points(feats2, idx) * w.unsqueeze(-1)).sum(2)
        x = interp if feats1 is None else torch.cat([feats1, interp], -1)
        return self.mlp(x)


class PointNet2Seg(nn.Module):
    def __init__(self, config: PointNet2Config) -> None:
        super().__init__()
        self.config = config
        self.sa = nn.ModuleList()
        c = 3 if config.xyz_features else 0
        channels = []
        for npoint, r, ns, widths in zip(config.npoints, config.radii, config.nsamples, config.mlps):
            self.sa.append(SetAbstraction(npoint, r, ns, c, widths, config.norm))
            c = widths[-1]
            channels.append(c)
        self.fp = nn.ModuleList()
        skip = [3 if config.point_input == "xyz" else 0] + channels[:-1]  # widths at each FP step's finer level
        c_up = channels[-1]
        for level in reversed(range(len(channels))):
            out = max(config.out_dim, skip[level]) if level else config.out_dim
            self.fp.append(FeaturePropagation(c_up + skip[level], [out, out], config.norm))
            c_up = out

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        return self.levels(points)[-1]

    @torch.no_grad()
    def spreads(self, points: torch.Tensor) -> dict[str, float]:
        """How much each level's features vary over its points, relative to their size (the mean
        over channels of the std over points over the mean magnitude), keyed "sa0".. then
        "fp0"..: near zero, that level sees every point alike. The check a trained baseline must
        pass before it ships (the first one collapsed, docs/FINDINGS.md). points (B, N, 3)."""
        names = [f"sa{i}" for i in range(len(self.sa))] + [f"fp{i}" for i in range(len(self.fp))]
        return {name: spread(f) for name, f in zip(names, self.levels(points))}

    def levels(self, points: torch.Tensor) -> list[torch.Tensor]:
        """Every level's features, set abstraction coarsening then propagation refining: the last
        is the output, (B, N, out_dim)."""
        xyz = points - points.mean(dim=1, keepdim=True)
        levels = [(xyz, xyz if self.config.xyz_features else None)]
        for sa in self.sa:
            levels.append(sa(*levels[-1]))
        feats = levels[-1][1]
        out = [f for _, f in levels[1:]]
        for step, level in enumerate(reversed(range(len(self.sa)))):
            fine_xyz, fine_feats = levels[level]
            if level == 0:  # the input points' own features: their coordinates, or none
                fine_feats = xyz if self.config.point_input == "xyz" else None
            feats = self.fp[step](fine_xyz, levels[level + 1][0], fine_feats, feats)
            out.append(feats)
        return out
