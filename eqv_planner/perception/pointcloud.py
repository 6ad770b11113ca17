"""Point-cloud utilities: farthest point sampling."""

import numpy as np


def farthest_point_sampling(points: np.ndarray, n: int, *, start: int = 0) -> np.ndarray:
    """Indices (n,) of n points of `points` (M, 3) chosen by exact farthest point sampling.

    Distances use |q|² - 2 p·q + |p|² in float32 on mean-centred coordinates (float32 keeps each
    of the n steps at ~5 µs for M = 4096; centring keeps |p|² ~ 1 m² so spacing down to ~0.1 mm
    survives the cancellation). Callers thin a large cloud to a few times n first. Results
    depend only on the points' relative geometry up to round-off; pass points in a frame that
    moves with the object (e.g. the camera's) for bit-identical choices under object motion.
    """
    points = np.asarray(points)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points has shape {points.shape}; expected (M, 3)")
    m = points.shape[0]
    if not 1 <= n <= m:
        raise ValueError(f"n={n}: must be in [1, {m}] (the number of points)")
    if not 0 <= start < m:
        raise ValueError(f"start={start}: must be in [0, {m})")
    if not np.all(np.isfinite(points)):
        raise ValueError("points contain non-finite values")
    P = np.ascontiguousarray(points - points.mean(axis=0), dtype=np.float32)
    sq = np.einsum("ij,ij->i", P, P)
    minus_2P = -2.0 * P
    chosen = np.empty(n, dtype=np.int64)
    chosen[0] = start
    d = sq - 2.0 * (P @ P[start]) + sq[start]
    buf = np.empty_like(d)
    for k in range(1, n):
        i = int(d.argmax())
        chosen[k] = i
        np.matmul(minus_2P, P[i], out=buf)
        buf += sq
        buf += sq[i]
        np.minimum(d, buf, out=d)
    return chosen
