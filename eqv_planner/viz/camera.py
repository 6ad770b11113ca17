"""The opening camera of a view: a 3/4 view from in front of the object's opening side (+x_O),
close enough that the object fills most of the frame.

Meshcat keeps the camera as scene state (`SetCameraPose`: the `/Cameras/default` position and the
orbit target), so the live page and its StaticHtml export open on the same view.
"""

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import Role
from pydrake.math import RigidTransform

FOV_DEG = 75.0  # vertical field of view of Meshcat's default perspective camera
# The object's bounding sphere spans the whole vertical field of view: the closed object is in
# view from any direction, in any landscape window, and fills a good part of it.
FILL = 1.0
AZIMUTH_DEG = -35.0  # about z_O from +x_O: in front, toward the viewer's left (-y_O)
ELEVATION_DEG = 25.0  # above the object's x_O-y_O plane
# In W: an object rotated to face the floor or the sky is still seen from near its front, but the
# orbit controls turn about z_W and cannot look straight down or up.
ELEVATION_RANGE_DEG = (-30.0, 60.0)
_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)


@dataclass(frozen=True)
class CameraView:
    """Where the viewer's camera stands (p_WC) and what it orbits about (p_WT, at the object's centre)."""

    p_WC: np.ndarray
    p_WT: np.ndarray

    def apply(self, meshcat) -> None:
        meshcat.SetCameraPose(self.p_WC, self.p_WT)


def geometry_corners_B(*, plant, scene_graph, instances) -> dict[int, np.ndarray]:
    """Body index -> (8k, 3) corners, in the body frame B, of the oriented bounding boxes of the
    body's illustration geometry (what the viewer draws), for the bodies of `instances`."""
    inspector = scene_graph.model_inspector()
    out = {}
    for instance in instances:
        for body in plant.GetBodyIndices(instance):
            frame_id = plant.GetBodyFrameIdIfExists(body)
            corners = []
            for gid in inspector.GetGeometries(frame_id, Role.kIllustration) if frame_id is not None else ():
                obb = inspector.GetObbInGeometryFrame(gid)
                if obb is None:  # unbounded (a half space): no extent to frame
                    continue
                X_BBox = inspector.GetPoseInFrame(gid) @ obb.pose()
                corners.append((X_BBox @ (_CORNERS * obb.half_width()).T).T)
            if corners:
                out[int(body)] = np.concatenate(corners)
    return out


def corners_W(*, corners_B: dict[int, np.ndarray], X_WB: dict[int, np.ndarray]) -> np.ndarray:
    """The corners of `geometry_corners_B` placed at body poses X_WB (body index -> 4x4)."""
    parts = []
    for body, p_B in corners_B.items():
        X = np.asarray(X_WB[body], dtype=float)
        parts.append(p_B @ X[:3, :3].T + X[:3, 3])
    return np.concatenate(parts)


def _direction_W(R_WO: np.ndarray, *, azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """The unit direction from the object's centre to the camera, in W."""
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    d_W = R_WO @ np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    lo, hi = np.radians(ELEVATION_RANGE_DEG)
    elevation = float(np.arcsin(np.clip(d_W[2], -1.0, 1.0)))
    if lo <= elevation <= hi:
        return d_W
    horizontal = d_W[:2]
    for fallback in (R_WO[:2, 0], R_WO[:2, 1]):  # straight up or down: keep the front's heading
        if np.linalg.norm(horizontal) > 1e-6:
            break
        horizontal = fallback
    heading = horizontal / np.linalg.norm(horizontal)
    elevation = float(np.clip(elevation, lo, hi))
    return np.array([*(np.cos(elevation) * heading), np.sin(elevation)])


def framing_view(*, X_WO: RigidTransform, p_W: np.ndarray, azimuth_deg: float = AZIMUTH_DEG,
                 elevation_deg: float = ELEVATION_DEG) -> CameraView:
    """A 3/4 view from in front of the object's opening side (+x_O, turned azimuth_deg about z_O,
    raised elevation_deg) of the box in O that holds the points p_W (K, 3), e.g. the corners of
    its geometry or its observed cloud.

    The camera stands at the distance where the box's bounding sphere spans FILL of Meshcat's
    vertical field of view."""
    p_W = np.asarray(p_W, dtype=float).reshape(-1, 3)
    if len(p_W) == 0 or not np.all(np.isfinite(p_W)):
        raise ValueError(f"p_W: {len(p_W)} points, expected at least one, all finite")
    X_OW = X_WO.inverse()
    p_O = p_W @ X_OW.rotation().matrix().T + X_OW.translation()
    lo, hi = p_O.min(axis=0), p_O.max(axis=0)
    p_WT = X_WO @ ((lo + hi) / 2)
    radius = max(float(np.linalg.norm(hi - lo)) / 2, 0.05)  # a point still gets a view a hand across
    distance = radius / np.sin(np.radians(FILL * FOV_DEG / 2))
    return CameraView(p_WC=p_WT + distance * _direction_W(X_WO.rotation().matrix(), azimuth_deg=azimuth_deg,
                                                               elevation_deg=elevation_deg), p_WT=p_WT)
