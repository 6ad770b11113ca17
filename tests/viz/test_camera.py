"""The opening camera: a 3/4 view from in front of the object that holds all of it in the frame."""

import numpy as np
import pytest
from meshcat_html import box_corners_W, image_coordinates
from pydrake.common import RandomGenerator
from pydrake.math import RigidTransform, RollPitchYaw, UniformlyRandomRotationMatrix
from pydrake.multibody.tree import BodyIndex

from eqv_planner.sim.objects import ObjectSpec, build_object
from eqv_planner.sim.scene import Scene
from eqv_planner.viz.camera import ELEVATION_RANGE_DEG, corners_W, framing_view, geometry_corners_B

SIZES_O = [(0.45, 0.94, 0.66), (0.3, 1.5, 0.4), (1.0, 1.0, 1.0), (0.1, 0.1, 2.0)]


def _box(size):
    sx, sy, sz = size
    return np.array([-sx / 2, -sy / 2, 0.0]), np.array([sx / 2, sy / 2, sz])


@pytest.mark.parametrize("size", SIZES_O)
def test_any_pose_is_seen_whole_from_in_front(size):
    """For 50 poses in SO(3): the camera orbits the box's centre, every corner is in the frame,
    it stands on the opening (+x_O) side, and it looks neither straight down nor up."""
    lo, hi = _box(size)
    generator = RandomGenerator(7)
    for k in range(50):
        X_WO = RigidTransform(UniformlyRandomRotationMatrix(generator), [0.2, -0.3, 0.5])
        p_W = box_corners_W(X_WO=X_WO.GetAsMatrix4(), lo_O=lo, hi_O=hi)
        view = framing_view(X_WO=X_WO, p_W=p_W)
        np.testing.assert_allclose(view.p_WT, X_WO @ ((lo + hi) / 2), atol=1e-12)
        uv = image_coordinates(p_WC=view.p_WC, p_WT=view.p_WT, p_W=p_W)
        assert np.abs(uv).max() <= 1.0, (k, uv)
        d_W = (view.p_WC - view.p_WT) / np.linalg.norm(view.p_WC - view.p_WT)
        assert d_W @ X_WO.rotation().matrix()[:, 0] > 0, k
        elevation = np.degrees(np.arcsin(d_W[2]))
        assert ELEVATION_RANGE_DEG[0] - 1e-9 <= elevation <= ELEVATION_RANGE_DEG[1] + 1e-9, (k, elevation)


@pytest.mark.parametrize("yaw_deg", [0.0, 10.0, -20.0, 140.0])
def test_an_upright_object_fills_most_of_the_frame_from_front_left_above(yaw_deg):
    lo, hi = _box(SIZES_O[0])  # a storage cabinet's extents
    X_WO = RigidTransform(RollPitchYaw(0, 0, np.radians(yaw_deg)), [0.2, -0.3, 0.0])
    p_W = box_corners_W(X_WO=X_WO.GetAsMatrix4(), lo_O=lo, hi_O=hi)
    view = framing_view(X_WO=X_WO, p_W=p_W)
    uv = image_coordinates(p_WC=view.p_WC, p_WT=view.p_WT, p_W=p_W)
    assert np.ptp(uv[:, 1]) / 2 >= 0.6 and np.abs(uv).max() <= 1.0, uv  # 60% of the frame's height at least
    d_O = X_WO.rotation().matrix().T @ (view.p_WC - view.p_WT)
    assert d_O[0] > 0 and d_O[1] < 0 and d_O[2] > 0, d_O  # in front, toward the viewer's left, above


def test_geometry_corners_span_the_objects_extents():
    """The boxes of the drawn geometry, closed at X_WO = I, span size_O (the closed object's box)."""
    for family in ("storage_cabinet", "microwave", "drawer_chest"):
        model = build_object(spec=ObjectSpec(family=family, seed=3))
        scene = Scene(object_model=model)
        plant = scene.plant
        corners_B = geometry_corners_B(plant=plant, scene_graph=scene.scene_graph, instances=[scene.object_instance])
        X_WB = {i: plant.EvalBodyPoseInWorld(scene.plant_context, plant.get_body(BodyIndex(i))).GetAsMatrix4()
                for i in corners_B}
        p_W = corners_W(corners_B=corners_B, X_WB=X_WB)
        np.testing.assert_allclose(np.ptp(p_W, axis=0), model.size_O, atol=1e-9)
        assert abs(p_W[:, 1].min() + p_W[:, 1].max()) < 1e-9 and abs(p_W[:, 2].min()) < 1e-9  # y-centred, on the floor


def test_no_points_is_an_error():
    with pytest.raises(ValueError, match=r"p_W: 0 points, expected at least one"):
        framing_view(X_WO=RigidTransform(), p_W=np.zeros((0, 3)))
    with pytest.raises(ValueError, match=r"all finite"):
        framing_view(X_WO=RigidTransform(), p_W=np.array([[0.0, np.nan, 0.0]]))
