"""Check a model's SE(3) equivariance numerically, as a library feature (like e3nn's
`assert_equivariant`): rotate and translate the cloud by a random g, compare.

Checked: invariant features and the affordance unchanged; equivariant features rotated;
proposals R_p(g·x) = R_g R_p(x) (same latent); scores s(g·x, R_g R) = s(x, R). Tolerances keyed
by dtype. Proposals whose two predicted vectors are nearly parallel make Gram–Schmidt
ill-conditioned in float32: they are counted and reported, not failed.
"""

from dataclasses import dataclass, field

import numpy as np
import torch

TOLERANCES = {
    torch.float64: {"invariant": 1e-9, "equivariant": 1e-9, "rotation": 1e-9},
    torch.float32: {"invariant": 1e-4, "equivariant": 1e-4, "rotation": 1e-3},
}


def random_rotation(generator: torch.Generator, dtype=torch.float64) -> torch.Tensor:
    """Uniform on SO(3) (normalised Gaussian quaternion)."""
    q = torch.randn(4, generator=generator, dtype=torch.float64)
    w, x, y, z = q / q.norm()
    R = torch.stack([
        torch.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)]),
        torch.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)]),
        torch.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]),
    ])
    return R.to(dtype)


@dataclass
class EquivarianceReport:
    dtype: str
    errors: dict = field(default_factory=dict)  # name -> relative (or max-abs for rotations) error
    tolerances: dict = field(default_factory=dict)
    near_parallel: int = 0  # proposals excluded from the rotation check
    proposals: int = 0

    @property
    def ok(self) -> bool:
        return all(self.errors[k] <= self.tolerances[k.split(":")[0]] for k in self.errors)


def _rel(a: torch.Tensor, b: torch.Tensor) -> float:
    return float((a - b).abs().max() / b.abs().max().clamp_min(1e-30))


def check_equivariance(model, points: torch.Tensor, *, generator: torch.Generator | None = None,
                       translation_scale: float = 10.0, n_queries: int = 32, n_proposals: int = 4,
                       parallel_cos: float = 0.999, normals: torch.Tensor | None = None) -> EquivarianceReport:
    """points (B, N, 3) in the model's dtype, normals (B, N, 3) unit (random ones if None: a
    model reads them only when made to); the model in eval mode. Returns the report."""
    generator = generator or torch.Generator().manual_seed(0)
    dtype = points.dtype
    if dtype not in TOLERANCES:
        raise ValueError(f"points dtype {dtype}: allowed {list(TOLERANCES)}")
    if model.training:
        raise ValueError("check_equivariance needs the model in eval mode (batch norm statistics)")
    B, N, _ = points.shape
    R = random_rotation(generator, dtype)
    scale = float((points - points.mean(1, keepdim=True)).abs().max())
    t = (torch.rand(3, generator=generator, dtype=torch.float64) * 2 - 1).to(dtype) * translation_scale * scale
    moved = points @ R.T + t
    normals = random_normals(points, generator) if normals is None else normals
    moved_normals = normals @ R.T  # normals rotate, and translation leaves them alone
    cloud = torch.randint(0, B, (n_queries,), generator=generator)
    point = torch.randint(0, N, (n_queries,), generator=generator)
    primitive = torch.randint(0, 6, (n_queries,), generator=generator)
    z = torch.randn(n_queries, n_proposals, model.latent_dim, generator=generator, dtype=torch.float64).to(dtype)
    R_query = torch.stack([random_rotation(generator, dtype) for _ in range(n_queries)])
    report = EquivarianceReport(dtype=str(dtype).replace("torch.", ""), tolerances=TOLERANCES[dtype])
    with torch.no_grad():
        a, b = model.encode(points, normals), model.encode(moved, moved_normals)
        if hasattr(model, "encoder"):  # EqvAfford exposes its features
            report.errors["invariant:f_inv"] = _rel(b.per_point[0], a.per_point[0])
            report.errors["equivariant:f_eqv"] = _rel(b.per_point[1], a.per_point[1] @ R.T)
        if model.has_part_kind():  # P(kind) must not change when the cloud moves
            report.errors["invariant:part_kind"] = _rel(torch.softmax(model.part_kind_logits(moved, moved_normals), -1),
                                                        torch.softmax(model.part_kind_logits(points, normals), -1))
        if model.has_handle():  # nor P(handle)
            report.errors["invariant:handle"] = _rel(
                torch.sigmoid(model.part_kind_and_handle_logits(moved, moved_normals)[1]),
                torch.sigmoid(model.part_kind_and_handle_logits(points, normals)[1]))
        prim_cloud = torch.randint(0, 6, (B,), generator=generator)
        report.errors["invariant:affordance"] = _rel(model.affordance(b, prim_cloud), model.affordance(a, prim_cloud))
        report.errors["invariant:score"] = _rel(model.score(b, cloud, point, R @ R_query, primitive),
                                                model.score(a, cloud, point, R_query, primitive))
        Pa = model.propose(a, cloud, point, primitive, z)
        Pb = model.propose(b, cloud, point, primitive, z)
        keep = torch.ones(Pa.shape[:2], dtype=torch.bool)
        if hasattr(model, "proposal_vectors"):  # the raw vectors tell when Gram–Schmidt is ill-posed
            out = model.proposal_vectors(a, cloud, point, primitive, z)
            u, v = out[..., 0, :], out[..., 1, :]
            parallel = (u * v).sum(-1).abs() / (u.norm(dim=-1) * v.norm(dim=-1)).clamp_min(1e-30) >= parallel_cos
            report.near_parallel = int(parallel.sum())
            if dtype == torch.float32:  # only float32 gets the exemption; float64 holds for every proposal
                keep = ~parallel
        report.proposals = int(keep.numel())
        diff = (Pb - R @ Pa).abs().amax((-1, -2))
        report.errors["rotation:proposal"] = float(diff[keep].max()) if keep.any() else 0.0
    return report


def assert_equivariant(model, points: torch.Tensor, **kwargs) -> EquivarianceReport:
    """check_equivariance, raising AssertionError with the report when a check fails."""
    report = check_equivariance(model, points, **kwargs)
    if not report.ok:
        bad = {k: v for k, v in report.errors.items() if v > report.tolerances[k.split(":")[0]]}
        raise AssertionError(f"not equivariant in {report.dtype}: {bad} (tolerances {report.tolerances})")
    return report


def permutation_check(model, points: torch.Tensor, *, generator: torch.Generator | None = None) -> float:
    """Max abs change of the affordance map when the points are permuted (should be ~0)."""
    generator = generator or torch.Generator().manual_seed(1)
    perm = torch.randperm(points.shape[1], generator=generator)
    prim = torch.zeros(points.shape[0], dtype=torch.long)
    normals = random_normals(points, generator)
    with torch.no_grad():
        a = model.affordance(model.encode(points, normals), prim)
        b = model.affordance(model.encode(points[:, perm], normals[:, perm]), prim)
    return float((b - a[:, perm]).abs().max())


def random_normals(points: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
    """(B, N, 3) random unit vectors in the points' dtype (normals for a model that reads them)."""
    n = torch.randn(points.shape, generator=generator, dtype=torch.float64)
    return (n / n.norm(dim=-1, keepdim=True)).to(points.dtype)


def random_cloud(*, n: int, batch: int = 1, dtype=torch.float64, seed: int = 0) -> torch.Tensor:
    """A random, non-symmetric cloud (anisotropic Gaussian blob plus a plate) — never a grid:
    kNN ties on grids break equivariance numerically."""
    g = np.random.default_rng(seed)
    blob = g.normal(size=(batch, n // 2, 3)) * [0.3, 0.2, 0.1]
    plate = np.concatenate([g.uniform(-0.4, 0.4, (batch, n - n // 2, 2)), g.normal(0.25, 0.01, (batch, n - n // 2, 1))], -1)
    return torch.tensor(np.concatenate([blob, plate], 1), dtype=dtype)
