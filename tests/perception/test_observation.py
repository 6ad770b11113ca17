"""Headless depth-camera observations: geometry, labels, normals, equivariance, bad cases."""

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.math import RigidTransform, RotationMatrix

import eqv_planner.perception.observation as observation
from eqv_planner.perception.observation import CameraConfig, Observation, look_at, observe, sample_camera_pose
from eqv_planner.sim.objects import ObjectSpec, build_object
from eqv_planner.sim.sampling import random_rotation
from eqv_planner.sim.scene import Scene
from eqv_planner.types import ObjectState

SMALL = CameraConfig(width=320, height=240, n_points=1024)


@pytest.fixture(scope="module")
def cabinet_scene():
    return Scene(object_model=build_object(spec=ObjectSpec(family="storage_cabinet", seed=3)), render=True)


def _observe(scene, *, seed, X_WO=None, q=None, config=SMALL):
    rng = np.random.default_rng(seed)
    X_OC = sample_camera_pose(scene=scene, config=config, rng=rng)
    q = q if q is not None else {p.joint_name: 0.4 * p.upper for p in scene.object_model.movable_parts}
    state = ObjectState(X_WO=X_WO or RigidTransform(RotationMatrix(random_rotation(rng)), rng.uniform(-1, 1, 3)), q=q)
    return observe(scene=scene, state=state, X_OC=X_OC, config=config, rng=np.random.default_rng(seed + 1000)), state


def _nearest(scene, p_W):
    """Per point: distance to the nearest object geometry, its part id, its outward normal."""
    query = scene.scene_graph.get_query_output_port().Eval(scene.sg_context)
    inspector = query.inspector()
    dist, part, normal = [], [], []
    for p in p_W:
        best = min(query.ComputeSignedDistanceToPoint(p, threshold=0.05), key=lambda d: abs(d.distance))
        body = scene.plant.GetBodyFromFrameId(inspector.GetFrameId(best.id_G))
        dist.append(abs(best.distance))
        part.append(scene.part_by_body.get(int(body.index()), -1))
        normal.append(np.asarray(best.grad_W))
    return np.array(dist), np.array(part), np.array(normal)


def test_points_lie_on_their_parts_with_true_normals(cabinet_scene):
    # Default resolution: at 320x240 the 15–20 mm panel edges are 2–3 px and their normals blur.
    result, state = _observe(cabinet_scene, seed=0, config=CameraConfig(n_points=1024))
    assert result.ok, result
    obs = result.observation
    assert obs.p_W.shape == (1024, 3) and obs.n_W.shape == (1024, 3)
    assert len(np.unique(obs.p_W, axis=0)) == 1024  # FPS picks distinct points
    dist, part, normal = _nearest(cabinet_scene, obs.p_W)  # scene state is the observed one
    # Stated tolerance: 0.2 mm (measured max 4e-5 m: float32 depth at ~3 m).
    assert dist.max() < 2e-4, dist.max()
    assert np.mean(part == obs.part_id) > 0.99  # mismatches only where two parts are within 1 mm
    assert set(np.unique(obs.part_id)) >= {0, 1}  # carcass and at least one door seen
    # Normals: unit, toward the camera, and along the true face normal except at edges.
    np.testing.assert_allclose(np.linalg.norm(obs.n_W, axis=1), 1.0, atol=1e-9)
    to_camera = obs.X_WC[:3, 3] - obs.p_W
    assert np.all(np.einsum("ij,ij->i", obs.n_W, to_camera) > 0)
    # Within 10° except at creases and panel edges (measured 97.5 %, median error 0.03°).
    cos = np.abs(np.einsum("ij,ij->i", obs.n_W, normal))
    assert np.mean(cos > np.cos(np.deg2rad(10))) > 0.95, np.mean(cos > np.cos(np.deg2rad(10)))
    assert np.median(cos) > np.cos(np.deg2rad(1))
    # Labels consistent with the model.
    for pid in np.unique(obs.part_id):
        part_info = cabinet_scene.object_model.parts[pid]
        kinds = obs.part_kind[obs.part_id == pid]
        assert np.all(kinds == observation.PART_KINDS.index(part_info.kind))
        joints = obs.joint_id[obs.part_id == pid]
        expected = -1 if pid == 0 else [p.part_id for p in cabinet_scene.object_model.movable_parts].index(pid)
        assert np.all(joints == expected)
    np.testing.assert_array_equal(obs.movable, obs.part_id > 0)


def test_sensor_is_se3_equivariant(cabinet_scene):
    """Object and camera moved together by g: the cloud moves by g, labels stay."""
    rng = np.random.default_rng(5)
    X_WO = RigidTransform(RotationMatrix(random_rotation(rng)), rng.uniform(-1, 1, 3))
    g = RigidTransform(RotationMatrix(random_rotation(rng)), rng.uniform(-5, 5, 3))
    a, _ = _observe(cabinet_scene, seed=3, X_WO=X_WO)
    b, _ = _observe(cabinet_scene, seed=3, X_WO=g @ X_WO)
    assert a.ok and b.ok
    A, B = a.observation, b.observation
    np.testing.assert_array_equal(A.part_id, B.part_id)
    np.testing.assert_array_equal(A.pixel_vu, B.pixel_vu)
    R, p = g.rotation().matrix(), g.translation()
    # Stated tolerance: 1 µm (measured 2e-15 m: the camera moves with the object, so VTK renders
    # the same image and FPS, run in the camera frame, picks the same pixels).
    np.testing.assert_allclose((R @ A.p_W.T).T + p, B.p_W, atol=1e-6)
    np.testing.assert_allclose((R @ A.n_W.T).T, B.n_W, atol=1e-6)


def test_reposed_is_the_view_of_the_object_at_the_new_pose(cabinet_scene):
    """Observation.reposed (how `evaluate` scores held-out clouds in another setting) gives what
    rendering the object at the new pose gives, camera moved with it."""
    rng = np.random.default_rng(8)
    X_WO = RigidTransform(RotationMatrix.MakeZRotation(0.7), [0.2, -0.1, 0.0])
    X_WO_new = RigidTransform(RotationMatrix(random_rotation(rng)), rng.uniform(-1, 1, 3))
    a, _ = _observe(cabinet_scene, seed=4, X_WO=X_WO)
    b, _ = _observe(cabinet_scene, seed=4, X_WO=X_WO_new)
    moved = a.observation.reposed(X_WO=X_WO_new.GetAsMatrix4())
    B = b.observation
    for name in ("p_W", "n_W", "X_WC", "X_WO"):
        np.testing.assert_allclose(getattr(moved, name), getattr(B, name), atol=1e-6, err_msg=name)
    for name in ("part_id", "joint_id", "part_kind", "pixel_vu"):
        np.testing.assert_array_equal(getattr(moved, name), getattr(B, name))
    back = moved.reposed(X_WO=X_WO.GetAsMatrix4())
    np.testing.assert_allclose(back.p_W, a.observation.p_W, atol=1e-12)
    with pytest.raises(ValueError, match=r"X_WO has shape \(3, 3\)"):
        a.observation.reposed(X_WO=np.eye(3))


def test_deterministic_for_a_seed_and_round_trips_losslessly(cabinet_scene, tmp_path):
    a, _ = _observe(cabinet_scene, seed=7)
    b, _ = _observe(cabinet_scene, seed=7)
    c, _ = _observe(cabinet_scene, seed=8)
    for name, value in a.observation.to_arrays().items():
        np.testing.assert_array_equal(value, b.observation.to_arrays()[name])
    assert not np.array_equal(a.observation.p_W, c.observation.p_W)
    path = tmp_path / "obs.npz"
    np.savez(path, **a.observation.to_arrays())
    with np.load(path) as data:
        back = Observation.from_arrays(data)
    for name, value in a.observation.to_arrays().items():
        got = back.to_arrays()[name]
        assert got.dtype == value.dtype
        np.testing.assert_array_equal(got, value)
    assert back.meta == a.observation.meta
    assert back.meta["object"]["family"] == "storage_cabinet"


def test_the_gripper_is_not_in_the_picture(cabinet_scene):
    inspector = cabinet_scene.scene_graph.model_inspector()
    plant = cabinet_scene.plant
    for body in plant.GetBodyIndices(cabinet_scene.gripper.instance):
        frame_id = plant.GetBodyFrameIdIfExists(body)
        if frame_id is not None:
            assert inspector.NumGeometriesForFrameWithRole(frame_id, Role.kPerception) == 0
    assert inspector.NumGeometriesWithRole(Role.kPerception) > 0


def test_bad_cases_are_statuses(cabinet_scene, monkeypatch):
    model = cabinet_scene.object_model
    rng = np.random.default_rng(0)
    centre = np.array([0.0, 0.0, model.size_O[2] / 2])
    inside = look_at(p_AC=centre, p_ATarget=centre + [1.0, 0, 0], up_A=np.array([0, 0, 1.0]))
    r = observe(scene=cabinet_scene, state=ObjectState(), X_OC=inside, config=SMALL, rng=rng)
    assert r.status == "camera_inside_object" and r.observation is None
    away = look_at(p_AC=[3.0, 0, 1.0], p_ATarget=[6.0, 0, 1.0], up_A=np.array([0, 0, 1.0]))
    r = observe(scene=cabinet_scene, state=ObjectState(), X_OC=away, config=SMALL, rng=rng)
    assert r.status == "object_not_in_view"
    far = look_at(p_AC=[60.0, 0, 1.0], p_ATarget=centre, up_A=np.array([0, 0, 1.0]))
    r = observe(scene=cabinet_scene, state=ObjectState(), X_OC=far, config=SMALL, rng=rng)
    assert r.status == "too_few_points" and 0 < r.n_object_pixels < SMALL.n_points
    real_render = observation.render

    def nan_render(**kwargs):
        depth, label = real_render(**kwargs)
        depth = depth.copy()
        depth[10, 10] = np.nan
        return depth, label

    monkeypatch.setattr(observation, "render", nan_render)
    X_OC = sample_camera_pose(scene=cabinet_scene, config=SMALL, rng=rng)
    r = observe(scene=cabinet_scene, state=ObjectState(), X_OC=X_OC, config=SMALL, rng=rng)
    assert r.status == "non_finite_depth"


def test_bad_config_and_missing_renderer_raise(drawer_scene):
    with pytest.raises(ValueError, match=r"camera.width=8"):
        CameraConfig(width=8)
    with pytest.raises(ValueError, match=r"camera.elevation_deg=\[60.0, 30.0\]"):
        CameraConfig(elevation_deg=[60.0, 30.0])
    with pytest.raises(ValueError, match="render=True"):
        observe(scene=drawer_scene, state=ObjectState(), X_OC=RigidTransform([3.0, 0, 0]), config=SMALL,
                rng=np.random.default_rng(0))


def test_camera_is_in_front_of_the_opening_side(cabinet_scene):
    rng = np.random.default_rng(1)
    config = CameraConfig()
    for _ in range(50):
        X_OC = sample_camera_pose(scene=cabinet_scene, config=config, rng=rng)
        p = X_OC.translation()
        az = np.rad2deg(np.arctan2(p[1], p[0]))
        assert -60.5 <= az <= 60.5 and p[0] > 0
        z_C = X_OC.rotation().matrix()[:, 2]
        assert z_C[0] < 0  # looking back toward the front face
