"""The same VN-DGCNN encoder in the published layout [B, C, 3, N, (k)], for the benchmark only.

As in the public Vector Neurons code: edge features [x_j - x_i, x_i] materialised for every
edge, each VN layer run on the edge tensor (linear via nn.Linear on the channel axis moved
last, `torch.norm` over the strided xyz axis, two-branch leaky ReLU). Same widths and graph as
`VNDGCNNEncoder`; not used for training.
"""

import torch
from torch import nn

from .encoder import EncoderConfig, knn

EPS = 1e-6


class _Linear(nn.Module):
    def __init__(self, c_in, c_out):
        super().__init__()
        self.map = nn.Linear(c_in, c_out, bias=False)

    def forward(self, x):  # [B, C, 3, ...]
        return self.map(x.transpose(1, -1)).transpose(1, -1)


class _LinearLeakyReLU(nn.Module):
    def __init__(self, c_in, c_out, dim):
        super().__init__()
        self.feat, self.dir = _Linear(c_in, c_out), _Linear(c_in, c_out)
        self.bn = nn.BatchNorm2d(c_out) if dim == 5 else nn.BatchNorm1d(c_out)

    def forward(self, x):
        p = self.feat(x)
        norm = torch.norm(p, dim=2) + EPS
        p = p / norm.unsqueeze(2) * self.bn(norm).unsqueeze(2)
        d = self.dir(x)
        dot = (p * d).sum(2, keepdim=True)
        mask = (dot >= 0).float()
        d_sq = (d * d).sum(2, keepdim=True)
        return 0.2 * p + 0.8 * (mask * p + (1 - mask) * (p - (dot / (d_sq + EPS)) * d))


def _graph_feature(x, idx):
    """x [B, C, 3, N] -> [B, 2C, 3, N, k] of [x_j - x_i, x_i]."""
    B, C, _, N = x.shape
    k = idx.shape[-1]
    flat = (idx + torch.arange(B).view(B, 1, 1) * N).reshape(-1)
    pts = x.permute(0, 3, 1, 2).reshape(B * N, C, 3)
    nb = pts[flat].reshape(B, N, k, C, 3).permute(0, 3, 4, 1, 2)
    ctr = x.unsqueeze(-1).expand(-1, -1, -1, -1, k)
    return torch.cat([nb - ctr, ctr], dim=1)


class PublishedLayoutEncoder(nn.Module):
    def __init__(self, config: EncoderConfig) -> None:
        super().__init__()
        self.config = config
        w = config.widths
        self.edges = nn.ModuleList([_LinearLeakyReLU(2 * (1 if i == 0 else w[i - 1]), c, 5) for i, c in enumerate(w)])
        self.to_global = _LinearLeakyReLU(sum(w), config.global_width, 4)
        self.to_out = _LinearLeakyReLU(sum(w) + config.global_width, config.out_width, 4)

    def forward(self, points):
        x = points - points.mean(1, keepdim=True)
        idx = knn(x, self.config.k)
        h = x.transpose(1, 2).unsqueeze(1)  # [B, 1, 3, N]
        blocks = []
        for edge in self.edges:
            h = edge(_graph_feature(h, idx)).mean(-1)
            blocks.append(h)
        h = torch.cat(blocks, 1)
        g = self.to_global(h).mean(-1, keepdim=True).expand(-1, -1, -1, h.shape[-1])
        return self.to_out(torch.cat([h, g], 1))
