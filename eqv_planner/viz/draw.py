"""Meshcat drawing: coloured point clouds, gripper markers, triads, paths.

Everything is drawn under a caller-given path, so the scene tree groups it (per step, per kind)
and each group can be shown or hidden from the Meshcat controls.
"""

import numpy as np
from pydrake.geometry import Cylinder, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.perception import BaseField, Fields, PointCloud

SUCCESS = Rgba(0.1, 0.8, 0.2, 1.0)
FAILURE = Rgba(0.9, 0.15, 0.1, 1.0)
INVALID = Rgba(0.55, 0.55, 0.55, 0.6)
CHOSEN = Rgba(0.1, 0.5, 1.0, 1.0)


def colormap(values: np.ndarray, *, name: str, vmin: float = 0.0, vmax: float = 1.0) -> np.ndarray:
    """values (N,) -> RGB (N, 3) floats in [0, 1] of a matplotlib colour map."""
    import matplotlib

    v = (np.asarray(values, dtype=float) - vmin) / max(vmax - vmin, 1e-12)
    return matplotlib.colormaps[name](np.clip(v, 0.0, 1.0))[:, :3]


def rgba(rgb, alpha: float = 1.0) -> Rgba:
    r, g, b = (float(c) for c in rgb[:3])
    return Rgba(r, g, b, alpha)


def draw_cloud(meshcat, path: str, *, p_W: np.ndarray, rgb: np.ndarray | None = None,
               point_size: float = 0.006) -> None:
    """p_W (N, 3) [m]; rgb (N, 3) in [0, 1] (None: grey)."""
    p_W = np.asarray(p_W, dtype=float)
    cloud = PointCloud(len(p_W), Fields(BaseField.kXYZs | BaseField.kRGBs))
    cloud.mutable_xyzs()[:] = p_W.T
    colors = np.full((len(p_W), 3), 0.6) if rgb is None else np.asarray(rgb, dtype=float)
    cloud.mutable_rgbs()[:] = np.clip(np.round(colors * 255), 0, 255).astype(np.uint8).T
    meshcat.SetObject(path, cloud, point_size=point_size)


def gripper_segments(X_WG: RigidTransform, *, size: float = 0.04) -> tuple[np.ndarray, np.ndarray]:
    """A U-shaped parallel-jaw marker: fingertips at the origin of G, opening along y_G, palm back
    along -z_G. Returns start, end (3, 4) of its four line segments, in W."""
    s = size
    local = np.array([  # (start, end) in G
        [[0, -s / 2, -s], [0, s / 2, -s]],  # palm bar
        [[0, -s / 2, -s], [0, -s / 2, 0]],  # finger
        [[0, s / 2, -s], [0, s / 2, 0]],  # finger
        [[0, 0, -s], [0, 0, -2 * s]],  # stem (the approach comes from here)
    ], dtype=float)
    R, p = X_WG.rotation().matrix(), X_WG.translation()
    start = (local[:, 0] @ R.T + p).T
    end = (local[:, 1] @ R.T + p).T
    return start, end


def draw_gripper_marker(meshcat, path: str, *, X_WG: RigidTransform, color: Rgba, size: float = 0.04,
                        line_width: float = 3.0) -> None:
    start, end = gripper_segments(X_WG, size=size)
    meshcat.SetLineSegments(path, start, end, line_width, color)


def draw_point(meshcat, path: str, *, p_W: np.ndarray, color: Rgba, radius: float = 0.01) -> None:
    meshcat.SetObject(path, Sphere(radius), color)
    meshcat.SetTransform(path, RigidTransform(np.asarray(p_W, dtype=float)))


def draw_triad(meshcat, path: str, *, X_WT: RigidTransform, length: float = 0.06, radius: float = 0.003,
               opacity: float = 1.0) -> None:
    """x red, y green, z blue, as cylinders (pydrake 1.51 has no Meshcat triad)."""
    axes = [("x", RotationMatrix.MakeYRotation(np.pi / 2), Rgba(1, 0, 0, opacity)),
            ("y", RotationMatrix.MakeXRotation(-np.pi / 2), Rgba(0, 1, 0, opacity)),
            ("z", RotationMatrix(), Rgba(0, 0, 1, opacity))]
    for name, R, color in axes:
        meshcat.SetObject(f"{path}/{name}", Cylinder(radius, length), color)
        meshcat.SetTransform(f"{path}/{name}", RigidTransform(R, R @ [0.0, 0.0, length / 2]))
    meshcat.SetTransform(path, X_WT)


def draw_path(meshcat, path: str, *, points_W: np.ndarray, color: Rgba, line_width: float = 4.0,
              knot_radius: float = 0.006) -> None:
    """A polyline through points_W (K, 3) with a small sphere at each knot."""
    pts = np.asarray(points_W, dtype=float)
    meshcat.SetLine(f"{path}/line", pts.T, line_width, color)
    for i, p in enumerate(pts):
        meshcat.SetObject(f"{path}/knot_{i}", Sphere(knot_radius), color)
        meshcat.SetTransform(f"{path}/knot_{i}", RigidTransform(p))
