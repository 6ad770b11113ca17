"""Vector-neuron layers commute with rotations; the fused leaky ReLU equals the published one."""

import pytest
import torch

from eqv_planner.learning.encoder import gather_points, knn
from eqv_planner.learning.equivariance import random_rotation
from eqv_planner.learning.vn import VNBatchNorm, VNBlock, VNInvariant, VNLeakyReLU, VNLinear, vn_leaky_relu


@pytest.fixture(params=[torch.float64, torch.float32], ids=["float64", "float32"])
def dtype(request):
    return request.param


def _tol(dtype):
    return 1e-12 if dtype == torch.float64 else 1e-5


def test_layers_are_equivariant(dtype):
    g = torch.Generator().manual_seed(0)
    R = random_rotation(g, dtype)
    x = torch.randn(4, 50, 7, 3, generator=g, dtype=torch.float64).to(dtype)
    torch.manual_seed(0)
    for layer in (VNLinear(7, 5), VNLeakyReLU(7), VNLeakyReLU(7, share=True), VNBatchNorm(7), VNBlock(7, 6)):
        layer = layer.to(dtype)
        for mode in (layer.train, layer.eval):
            mode()
            out, out_rot = layer(x), layer(x @ R.T)
            assert (out_rot - out @ R.T).abs().max() <= _tol(dtype) * out.abs().max(), (layer, mode)
    inv = VNInvariant(7).to(dtype).eval()
    assert (inv(x @ R.T) - inv(x)).abs().max() <= _tol(dtype) * inv(x).abs().max()


def test_fused_leaky_relu_equals_the_published_two_branch_form():
    g = torch.Generator().manual_seed(1)
    x = torch.randn(1000, 4, 3, generator=g, dtype=torch.float64)
    d = torch.randn(1000, 4, 3, generator=g, dtype=torch.float64)
    dot = (x * d).sum(-1, keepdim=True)
    mask = (dot >= 0).double()
    d_sq = (d * d).sum(-1, keepdim=True)
    published = 0.2 * x + 0.8 * (mask * x + (1 - mask) * (x - dot / (d_sq + 1e-6) * d))
    torch.testing.assert_close(vn_leaky_relu(x, d), published, rtol=0, atol=1e-12)


def test_knn_and_gather():
    g = torch.Generator().manual_seed(2)
    x = torch.randn(2, 300, 3, generator=g)
    idx = knn(x, 8)
    assert idx.shape == (2, 300, 8)
    assert torch.all(idx[..., 0] == torch.arange(300))  # the nearest point is the point itself
    brute = torch.cdist(x.double(), x.double()).topk(8, largest=False).indices
    assert torch.equal(idx.sort(-1).values, brute.sort(-1).values)
    nb = gather_points(x, idx)
    torch.testing.assert_close(nb[1, 5, 3], x[1, idx[1, 5, 3]])
