"""Camera poses for model tests: the baseline reads each cloud in its upright camera frame."""

import math

import torch


def level_cameras(batch: int, *, dtype=torch.float32, seed: int = 0) -> torch.Tensor:
    """(batch, 4, 4) X_WC of upright cameras 1 m from the origin, level with it, looking at it
    from random azimuths (Drake's camera axes: x right, y down, z forward)."""
    g = torch.Generator().manual_seed(seed)
    X = torch.zeros(batch, 4, 4, dtype=dtype)
    for i, az in enumerate(torch.rand(batch, generator=g, dtype=torch.float64) * 2 * math.pi):
        forward = torch.tensor([-math.cos(az), -math.sin(az), 0.0], dtype=torch.float64)
        down = torch.tensor([0.0, 0.0, -1.0], dtype=torch.float64)
        X[i, :3, :3] = torch.stack([torch.linalg.cross(down, forward), down, forward], dim=-1).to(dtype)
        X[i, :3, 3] = (-forward).to(dtype)
        X[i, 3, 3] = 1
    return X
