"""The baseline reads each cloud in its upright camera frame A (Where2Act's input): a turn of the
scene about world up, camera included, changes nothing it sees, a tilt does; in the z setting A is
the camera frame with its axes renamed."""

import numpy as np
import pytest
import torch
from cameras import level_cameras

from eqv_planner.learning.baseline import Where2ActConfig, upright_camera_rotation
from eqv_planner.learning.checkpoint import build_model
from eqv_planner.learning.equivariance import random_cloud, random_rotation
from eqv_planner.perception.observation import Observation, look_at
from eqv_planner.sim.sampling import random_rotation as random_rotation_np

# R_CA of a camera with no roll: x_A = z_C (the optical axis), y_A = -x_C (left), z_A = -y_C (up).
R_CA_UPRIGHT = np.array([[0.0, -1, 0], [0, 0, -1], [1, 0, 0]])


def _yaw(angle: float, dtype) -> torch.Tensor:
    c, s = np.cos(angle), np.sin(angle)
    return torch.tensor([[c, -s, 0], [s, c, 0], [0, 0, 1]], dtype=dtype)


def _camera_on_object(R_WO: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """X_WC (4, 4) of a camera drawn in the object's front hemisphere, upright in O (as the benchmark's)."""
    az, el = rng.uniform(-np.pi / 3, np.pi / 3), rng.uniform(-0.3, 0.9)
    p_OC = 2.0 * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    X_OC = look_at(p_AC=p_OC, p_ATarget=np.zeros(3), up_A=np.array([0.0, 0.0, 1.0])).GetAsMatrix4()
    X_WO = np.eye(4)
    X_WO[:3, :3] = R_WO
    return X_WO @ X_OC


def test_the_upright_frame_is_the_camera_frame_renamed_in_z_and_leans_in_so3():
    rng = np.random.default_rng(0)
    for setting in ("z", "so3"):
        off = []
        for _ in range(20):
            yaw = rng.uniform(-np.pi, np.pi)
            R_WO = _yaw(yaw, torch.float64).numpy() if setting == "z" else random_rotation_np(rng)
            X_WC = _camera_on_object(R_WO, rng)
            R_WA = upright_camera_rotation(torch.tensor(X_WC[None]))[0].numpy()
            np.testing.assert_allclose(R_WA.T @ R_WA, np.eye(3), atol=1e-12)
            np.testing.assert_allclose(R_WA[:, 0], X_WC[:3, 2], atol=1e-12)  # x_A is the optical axis
            off.append(np.abs(X_WC[:3, :3].T @ R_WA - R_CA_UPRIGHT).max())
        if setting == "z":
            assert max(off) < 1e-12
        else:
            assert np.median(off) > 0.1  # the object, and the camera drawn on it, lean


def test_a_camera_looking_straight_down_takes_its_image_up():
    X_WC = torch.eye(4, dtype=torch.float64)
    X_WC[:3, :3] = torch.tensor([[1.0, 0, 0], [0, -1, 0], [0, 0, -1]])  # z_C down, image up (-y_C) = +y_W
    R_WA = upright_camera_rotation(X_WC[None])[0]
    # x_A down the optical axis, z_A the image up (+y_W), y_A = z_A × x_A.
    torch.testing.assert_close(R_WA, torch.tensor([[0.0, -1, 0], [0, 0, 1], [-1, 0, 0]], dtype=torch.float64))


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32], ids=["float64", "float32"])
def test_a_turn_about_world_up_changes_nothing_the_baseline_sees_and_a_tilt_does(dtype):
    torch.manual_seed(0)
    model = build_model(kind="where2act").to(dtype).eval()
    points = random_cloud(n=400, batch=1, dtype=dtype, seed=3)
    X_WC = level_cameras(1, dtype=dtype, seed=3)
    g = torch.Generator().manual_seed(4)
    M = 6
    cloud, point, prim = torch.zeros(M, dtype=torch.long), torch.arange(M) * 50, torch.arange(M) % 6
    z = torch.randn(M, 3, model.latent_dim, generator=g, dtype=dtype)
    R_WG = torch.stack([random_rotation(g, dtype) for _ in range(M)])

    def seen(Q: torch.Tensor, t: torch.Tensor):
        X = torch.eye(4, dtype=dtype)
        X[:3, :3], X[:3, 3] = Q, t
        with torch.no_grad():
            enc = model.encode(points @ Q.T + t, X_WC=X @ X_WC)
            return (model.affordance(enc, torch.tensor([1])), model.propose(enc, cloud, point, prim, z),
                    model.score(enc, cloud, point, Q @ R_WG, prim))

    aff, R, s = seen(torch.eye(3, dtype=dtype), torch.zeros(3, dtype=dtype))
    tol = 1e-9 if dtype == torch.float64 else 2e-4
    turned = seen(_yaw(2.1, dtype), torch.tensor([0.4, -1.0, 0.3], dtype=dtype))
    assert (turned[0] - aff).abs().max() < tol
    assert (turned[1] - _yaw(2.1, dtype) @ R).abs().max() < tol  # the proposals turn with the scene
    assert (turned[2] - s).abs().max() < tol
    tilt = torch.tensor([[1.0, 0, 0], [0, np.cos(1.0), -np.sin(1.0)], [0, np.sin(1.0), np.cos(1.0)]], dtype=dtype)
    tilted = seen(tilt, torch.zeros(3, dtype=dtype))
    assert (tilted[0] - aff).abs().max() > 1e-3 and (tilted[2] - s).abs().max() > 1e-3


def test_the_camera_poses_are_required_and_old_configs_read_the_world_frame():
    model = build_model(kind="where2act")
    points = random_cloud(n=64, batch=2, dtype=torch.float32)
    with pytest.raises(ValueError, match=r"X_WC=None: this baseline reads each cloud in its upright camera frame "
                                         r"\(input_frame: upright_camera\) and needs the camera poses, \(2, 4, 4\)"):
        model.encode(points)
    with pytest.raises(ValueError, match=r"X_WC=\(1, 4, 4\)"):
        model.encode(points, X_WC=level_cameras(1))
    config = model.config.to_dict()
    del config["input_frame"]
    old = build_model(kind="where2act", config=config)  # saved before the field: read in W, as built
    assert old.config.input_frame == "world" and old.encode(points).R_WA is None
    with pytest.raises(ValueError, match=r"where2act\.input_frame='camera': allowed \['upright_camera', 'world'\]"):
        Where2ActConfig(input_frame="camera")


def test_an_observation_is_read_in_its_own_camera_frame():
    torch.manual_seed(0)
    model = build_model(kind="where2act").eval()
    rng = np.random.default_rng(2)
    p_W = rng.normal(size=(200, 3)) * 0.2
    X_WC = _camera_on_object(random_rotation_np(rng), rng)
    obs = Observation(p_W=p_W, n_W=np.tile([1.0, 0, 0], (200, 1)), part_id=np.zeros(200, np.int32),
                      joint_id=np.full(200, -1, np.int32), part_kind=np.zeros(200, np.int8),
                      pixel_vu=np.zeros((200, 2), np.int32), X_WC=X_WC, X_WO=np.eye(4), meta={})
    with torch.no_grad():
        got = model.encode_observation(obs)
        want = model.encode(torch.tensor(p_W[None], dtype=torch.float32),
                            X_WC=torch.tensor(X_WC[None], dtype=torch.float32))
    assert torch.equal(got.per_point[0], want.per_point[0]) and torch.equal(got.R_WA, want.R_WA)
    # The ship check's spreads are of the features the model computes, in that frame.
    assert model.feature_spreads(obs) == model.backbone.spreads(torch.tensor(p_W[None], dtype=torch.float32) @ got.R_WA)
