"""Vector-neuron layers, channels-last: features are [..., C, 3] (C vector channels).

Every map is bias-free and mixes channels only, so it commutes with any rotation acting on the
last axis: f(x Rᵀ) = f(x) Rᵀ. Norms are sqrt(Σx² + eps) (smooth at 0).
"""

import torch
from torch import nn

EPS = 1e-6


def vn_norm(x: torch.Tensor) -> torch.Tensor:
    """[..., C, 3] -> [..., C] vector norms."""
    return torch.sqrt((x * x).sum(-1) + EPS)


class VNLinear(nn.Module):
    """[..., C_in, 3] -> [..., C_out, 3]: a channel mix, no bias."""

    def __init__(self, c_in: int, c_out: int) -> None:
        super().__init__()
        self.weight = nn.Parameter(torch.empty(c_out, c_in))
        nn.init.kaiming_uniform_(self.weight, a=5 ** 0.5)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # One large GEMM over all leading axes and the xyz axis.
        return torch.matmul(x.transpose(-1, -2), self.weight.t()).transpose(-1, -2)


def vn_leaky_relu(x: torch.Tensor, d: torch.Tensor, slope: float = 0.2) -> torch.Tensor:
    """Where <x, d> < 0 remove x's component along d, then blend with slope (VN-LeakyReLU).

    x: [..., C, 3]; d: [..., C, 3] or [..., 1, 3] (a shared direction). Written as one update,
    x - (1 - slope) min(<x, d>, 0) / |d|² d, which equals the published two-branch form and
    makes half the temporaries on the large edge tensors.
    """
    dot = (x * d).sum(-1, keepdim=True)
    d_sq = (d * d).sum(-1, keepdim=True)
    return x - ((1.0 - slope) * torch.clamp(dot, max=0.0) / (d_sq + EPS)) * d


class VNLeakyReLU(nn.Module):
    """Learned direction d = U x, then vn_leaky_relu."""

    def __init__(self, c: int, *, share: bool = False, slope: float = 0.2) -> None:
        super().__init__()
        self.direction = VNLinear(c, 1 if share else c)
        self.slope = slope

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return vn_leaky_relu(x, self.direction(x), self.slope)


class VNBatchNorm(nn.Module):
    """Batch norm of the vector norms; each vector is rescaled, its direction kept."""

    def __init__(self, c: int) -> None:
        super().__init__()
        self.bn = nn.BatchNorm1d(c)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        norm = vn_norm(x)  # [..., C]
        flat = norm.reshape(-1, norm.shape[-1])
        scaled = self.bn(flat).reshape(norm.shape)
        return x * (scaled / norm).unsqueeze(-1)


class VNBlock(nn.Module):
    """Linear -> batch norm on norms -> leaky ReLU: the unit of every VN stack."""

    def __init__(self, c_in: int, c_out: int, *, batch_norm: bool = True) -> None:
        super().__init__()
        self.linear = VNLinear(c_in, c_out)
        self.bn = VNBatchNorm(c_out) if batch_norm else nn.Identity()
        self.act = VNLeakyReLU(c_out)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.act(self.bn(self.linear(x)))


class VNInvariant(nn.Module):
    """Invariant features by projection on a learned equivariant frame (VN-StdFeature).

    A small VN stack predicts 3 vectors per point, [..., 3, 3]; projecting the C input vectors on
    them gives C × 3 numbers that do not change under rotation: (x Rᵀ)(F Rᵀ)ᵀ = x Fᵀ.
    """

    def __init__(self, c: int) -> None:
        super().__init__()
        self.frame = nn.Sequential(VNBlock(c, max(c // 2, 3)), VNLinear(max(c // 2, 3), 3))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        frame = self.frame(x)  # [..., 3, 3]
        return torch.matmul(x, frame.transpose(-1, -2)).flatten(-2)  # [..., C * 3]
