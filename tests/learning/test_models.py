"""EqvAfford is exactly SE(3)-equivariant (float64 and float32); the baseline is not."""

import numpy as np
import pytest
import torch
from cameras import level_cameras

from eqv_planner.learning.checkpoint import build_model
from eqv_planner.learning.common import geodesic_angle, losses
from eqv_planner.learning.encoder import EncoderConfig
from eqv_planner.learning.equivariance import (
    assert_equivariant,
    check_equivariance,
    permutation_check,
    random_cloud,
    random_normals,
    random_rotation,
)
from eqv_planner.learning.eqvafford import EqvAfford, EqvAffordConfig


@pytest.fixture(params=[torch.float64, torch.float32], ids=["float64", "float32"])
def dtype(request):
    return request.param


def _model(kind="eqvafford", dtype=torch.float64, **encoder):
    torch.manual_seed(0)
    if encoder:
        return EqvAfford(EqvAffordConfig(encoder=EncoderConfig(**encoder))).to(dtype).eval()
    return build_model(kind=kind).to(dtype).eval()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_eqvafford_is_se3_equivariant(dtype, seed):
    model = _model(dtype=dtype)
    points = random_cloud(n=600, batch=2, dtype=dtype, seed=seed)
    report = assert_equivariant(model, points, generator=torch.Generator().manual_seed(seed), n_queries=48)
    if dtype == torch.float64:
        assert max(report.errors.values()) < 1e-9  # every proposal, near-parallel ones included
    else:
        # Near-parallel predicted vectors are counted and reported, not hidden.
        assert report.near_parallel <= 0.1 * report.proposals, report
    print(report)


def test_dynamic_graph_is_equivariant_in_float64():
    model = _model(dynamic_graph=True)
    assert_equivariant(model, random_cloud(n=400, batch=1, seed=3))


def test_normals_input_is_se3_equivariant_and_read(dtype):
    """encoder.normals: the normals rotate with the cloud (exact equivariance) and change the
    features (the input is read, not dropped); leaving them unrotated breaks the check."""
    model = _model(dtype=dtype, normals=True)
    points = random_cloud(n=500, batch=2, dtype=dtype, seed=11)
    normals = random_normals(points, torch.Generator().manual_seed(11))
    report = assert_equivariant(model, points, normals=normals, generator=torch.Generator().manual_seed(11))
    if dtype == torch.float64:
        assert max(report.errors.values()) < 1e-9
    with torch.no_grad():
        a = model.encode(points, normals).per_point[0]
        b = model.encode(points, -normals).per_point[0]
    assert float((a - b).abs().max() / a.abs().max()) > 1e-2
    # Normals left unrotated while the cloud turns: the affordance map changes (they matter).
    R = random_rotation(torch.Generator().manual_seed(12), dtype)
    prim = torch.zeros(2, dtype=torch.long)
    with torch.no_grad():
        base = model.affordance(model.encode(points, normals), prim)
        turned = model.affordance(model.encode(points @ R.T, normals @ R.T), prim)
        stale = model.affordance(model.encode(points @ R.T, normals), prim)
    assert float((turned - base).abs().max()) < (1e-9 if dtype == torch.float64 else 1e-4)
    assert float((stale - base).abs().max()) > 100 * max(float((turned - base).abs().max()), 1e-6)


def test_normals_input_errors():
    model = _model(dtype=torch.float32, normals=True)
    points = random_cloud(n=100, dtype=torch.float32)
    with pytest.raises(ValueError, match="takes normals"):
        model.encode(points)
    with pytest.raises(ValueError, match="unit vectors"):
        model.encode(points, 2 * random_normals(points))
    with pytest.raises(ValueError, match="expected the points' shape"):
        model.encode(points, random_normals(points)[:, :50])
    with pytest.raises(ValueError, match="encoder.normals"):
        EncoderConfig(normals="yes")


def test_permutation_equivariance(dtype):
    model = _model(dtype=dtype)
    assert permutation_check(model, random_cloud(n=500, dtype=dtype, seed=4)) < (1e-12 if dtype == torch.float64 else 1e-6)


def test_the_baseline_is_not_invariant_so_the_check_can_fail():
    # Reading world-frame numbers: the check moves the cloud, not a camera (test_baseline_frame
    # covers the upright camera frame, which a turn about world up does not change).
    torch.manual_seed(0)
    model = build_model(kind="where2act", config={**build_model(kind="where2act").config.to_dict(),
                                                   "input_frame": "world"}).double().eval()
    report = check_equivariance(model, random_cloud(n=600, batch=2, seed=5))
    assert not report.ok
    assert report.errors["invariant:affordance"] > 1e-3 and report.errors["rotation:proposal"] > 1e-2
    with pytest.raises(AssertionError, match="not equivariant"):
        assert_equivariant(model, random_cloud(n=600, batch=2, seed=5))


@pytest.mark.parametrize("kind", ["eqvafford", "where2act"])
def test_outputs_shapes_ranges_and_losses(kind):
    model = _model(kind, torch.float32)
    points = random_cloud(n=512, batch=3, dtype=torch.float32, seed=6)
    g = torch.Generator().manual_seed(0)
    enc = model.encode(points, X_WC=level_cameras(3))
    aff = model.affordance(enc, torch.tensor([0, 3, 5]))
    assert aff.shape == (3, 512) and aff.min() >= 0 and aff.max() <= 1
    M = 10
    cloud, point, prim = torch.randint(0, 3, (M,)), torch.randint(0, 512, (M,)), torch.randint(0, 6, (M,))
    R = model.propose(enc, cloud, point, prim, torch.randn(M, 7, model.latent_dim))
    assert R.shape == (M, 7, 3, 3)
    torch.testing.assert_close(R.transpose(-1, -2) @ R, torch.eye(3).expand(M, 7, 3, 3), atol=1e-5, rtol=0)
    assert torch.allclose(torch.det(R), torch.ones(M, 7), atol=1e-5)
    s = model.score(enc, cloud, point, R[:, 0], prim)
    assert s.shape == (M,) and 0 <= s.min() and s.max() <= 1
    torch.testing.assert_close(model.affordance_at(enc, cloud, point, prim[:]),
                               torch.stack([model.affordance(enc, prim[i:i + 1].expand(3))[cloud[i], point[i]]
                                            for i in range(M)]))
    model.train()
    enc = model.encode(points, X_WC=level_cameras(3))
    Rq = torch.stack([random_rotation(g, torch.float32) for _ in range(M)])
    label = torch.tensor([1.0, 0.0] * 5)
    loss = losses(model, enc, cloud=cloud, point=point, R_WG=Rq, primitive=prim, label=label, proposals=8)
    total = loss["critic"] + loss["actor"] + 100 * loss["affordance"]
    total.backward()
    assert all(torch.isfinite(v) for v in loss.values())
    assert 0 <= loss["actor"] <= torch.pi
    grads = [p.grad for p in model.parameters() if p.requires_grad]
    assert sum(g is not None and bool(torch.any(g != 0)) for g in grads) > 0.8 * len(grads)


def test_geodesic_angle():
    g = torch.Generator().manual_seed(3)
    R = random_rotation(g)
    assert geodesic_angle(R, R) < 1e-3
    Rz = torch.tensor([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]], dtype=torch.float64)
    assert abs(float(geodesic_angle(R, R @ Rz)) - torch.pi / 2) < 1e-6


@pytest.mark.parametrize("kind", ["eqvafford", "where2act"])
def test_bad_input_gives_clear_errors(kind):
    model = _model(kind, torch.float32)
    with pytest.raises(ValueError, match="non-finite"):
        model.encode(torch.tensor([[[float("nan"), 0, 0]] * 64]))
    with pytest.raises(ValueError, match=r"expected \(B, N, 3\)"):
        model.encode(torch.zeros(64, 3))
    with pytest.raises(ValueError, match="dtype"):
        model.encode(torch.zeros(1, 64, 3, dtype=torch.int64))
    with pytest.raises(ValueError, match="torch.Tensor"):
        model.encode([[0.0, 0.0, 0.0]])
    enc = model.encode(random_cloud(n=64, dtype=torch.float32), X_WC=level_cameras(1))
    with pytest.raises(ValueError, match="primitive ids"):
        model.affordance(enc, torch.tensor([6]))
    if kind == "eqvafford":
        with pytest.raises(ValueError, match="fewer than k=16"):
            model.encode(torch.randn(1, 10, 3))


def test_affordance_loss_at_other_points():
    """affordance_at moves the affordance term (only) to the given points: the L2 to the mean
    critic score of proposals there; without it, at the batch's own points."""
    model = _model("eqvafford", torch.float64)
    points = random_cloud(n=300, batch=2, seed=7)
    enc = model.encode(points)
    M = 6
    cloud, point, prim = torch.tensor([0, 0, 0, 1, 1, 1]), torch.arange(M) * 7, torch.tensor([0, 1, 0, 1, 0, 1])
    R, label = torch.eye(3, dtype=torch.float64).expand(M, 3, 3), torch.ones(M, dtype=torch.float64)
    at = (torch.tensor([1, 0, 1]), torch.tensor([250, 3, 99]), torch.tensor([1, 1, 0]))
    torch.manual_seed(5)
    got = losses(model, enc, cloud=cloud, point=point, R_WG=R, primitive=prim, label=label, proposals=4,
                 terms=("affordance",), affordance_at=at)["affordance"]
    torch.manual_seed(5)
    z = torch.randn(3, 4, model.latent_dim, dtype=torch.float64)
    R_prop = model.propose(enc, *at[:2], at[2], z)
    s = model.score(enc, at[0].repeat_interleave(4), at[1].repeat_interleave(4), R_prop.reshape(-1, 3, 3),
                    at[2].repeat_interleave(4)).reshape(3, 4)
    want = ((model.affordance_at(enc, *at) - s.mean(1)) ** 2).mean()
    torch.testing.assert_close(got, want)
    torch.manual_seed(5)
    default = losses(model, enc, cloud=cloud, point=point, R_WG=R, primitive=prim, label=label, proposals=4,
                     terms=("affordance",))["affordance"]
    assert abs(float((default - got).detach())) > 1e-6
    # The batch's own points given explicitly: the same draws, the same loss as the default.
    torch.manual_seed(5)
    same = losses(model, enc, cloud=cloud, point=point, R_WG=R, primitive=prim, label=label, proposals=4,
                  terms=("affordance",), affordance_at=(cloud, point, prim))["affordance"]
    torch.testing.assert_close(same, default, rtol=0, atol=0)


def test_feature_spread_tells_a_collapsed_encoder():
    from eqv_planner.learning.metrics import COLLAPSED
    from eqv_planner.training.stages import feature_spread

    model = _model("where2act", torch.float32).train()
    points = random_cloud(n=300, batch=2, dtype=torch.float32, seed=8)
    batch = {"points": points, "normals": random_normals(points, torch.Generator().manual_seed(8)),
             "X_WC": level_cameras(2)}
    assert feature_spread(model, batch) > 10 * COLLAPSED
    norm = model.backbone.fp[-1].mlp[-2]  # the last LayerNorm: zero gain, every point gets its bias
    torch.nn.init.zeros_(norm.weight)
    torch.nn.init.constant_(norm.bias, 0.5)
    assert feature_spread(model, batch) < COLLAPSED
    assert feature_spread(_model("eqvafford", torch.float32), batch) > 10 * COLLAPSED


def test_baseline_feeds_points_to_its_finest_level_and_old_checkpoints_load_as_built(tmp_path):
    from pathlib import Path

    from eqv_planner.learning.checkpoint import load_checkpoint, save_checkpoint
    from eqv_planner.learning.pointnet2 import PointNet2Config

    fresh = build_model(kind="where2act")
    assert (fresh.config.backbone.point_input, fresh.config.backbone.norm, fresh.config.backbone.xyz_features) == \
        ("xyz", "batch", True)
    assert fresh.backbone.fp[-1].mlp[0].in_features == 128 + 3  # interpolated features + the point's own xyz
    assert fresh.backbone.sa[0].mlp[0].in_features == 3 + 3  # offsets from the centroid + centred coordinates
    # A checkpoint whose config lacks the field loads as it was built (no xyz at the finest level).
    saved = tmp_path / "old.pt"
    config = fresh.config.to_dict()
    del config["backbone"]["point_input"]
    legacy = build_model(kind="where2act", config=config)  # a config dict without the key
    assert legacy.config.backbone.point_input == "none"
    save_checkpoint(path=saved, model=legacy)
    old, _ = load_checkpoint(path=saved)
    assert old.config.backbone.point_input == "none" and old.backbone.fp[-1].mlp[0].in_features == 128
    shipped, _ = load_checkpoint(path=Path(__file__).resolve().parents[2] / "models/where2act_pushpull_z/checkpoint.pt")
    assert (shipped.config.backbone.point_input, shipped.config.backbone.norm,
            shipped.config.backbone.xyz_features) == ("xyz", "layer", False)  # built before both existed
    with pytest.raises(ValueError, match=r"pointnet2\.point_input='normals'"):
        PointNet2Config(point_input="normals")


def _cabinet_front(seed: int, n: int = 1024) -> np.ndarray:
    """(n, 3) points of a cabinet's front face, one side and a handle bar [m]."""
    rng = np.random.default_rng(seed)
    a, b = n // 2, n // 4
    face = np.column_stack([np.full(a, 0.2), rng.uniform(-0.3, 0.3, a), rng.uniform(0.0, 0.8, a)])
    side = np.column_stack([rng.uniform(-0.2, 0.2, b), np.full(b, -0.3), rng.uniform(0.0, 0.8, b)])
    c = n - a - b
    bar = np.column_stack([rng.uniform(0.22, 0.24, c), rng.uniform(0.1, 0.12, c), rng.uniform(0.3, 0.5, c)])
    return np.concatenate([face, side, bar])


def test_the_baseline_backbone_tells_points_apart_at_every_level():
    """Where2Act's shared MLPs (bias-free, batch norm over points and neighbours) give features
    that vary over points at every level but the coarsest (8 centroids); normalising each point
    on its own, as the first baseline did, leaves the bias to swamp the ~5 cm offsets at every
    level (spread 0.02-0.05 here at initialisation, 0.0004-0.012 once trained)."""
    points = torch.tensor(np.stack([_cabinet_front(s) for s in range(4)]), dtype=torch.float32)
    spreads = {}
    for norm in ("batch", "layer"):
        torch.manual_seed(0)
        config = build_model(kind="where2act").config.to_dict()
        config["backbone"].update(norm=norm, xyz_features=norm == "batch")
        spreads[norm] = build_model(kind="where2act", config=config).train().backbone.spreads(points)
    levels = [k for k in spreads["batch"] if k != "sa3"]
    assert len(levels) == 7 and all(spreads["batch"][k] > 0.2 for k in levels), spreads
    assert all(spreads["batch"][k] > 5 * spreads["layer"][k] for k in levels), spreads
