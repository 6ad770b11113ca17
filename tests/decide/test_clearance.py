"""The observed-cloud clearance check: the gripper's boxes from its SDFormat, synthetic walls,
invariance to a rigid motion, agreement with Drake's own start-pose check on a rendered cloud."""

import numpy as np
import pytest

from eqv_planner.decide.clearance import (
    ClearanceConfig,
    SeenSurface,
    blocked,
    gripper_boxes_G,
    hidden_share,
)
from eqv_planner.decide.planner import PlannerConfig, check_action
from eqv_planner.perception.observation import CameraConfig, Observation, _back_project, observe, sample_camera_pose
from eqv_planner.sim.objects import ObjectSpec, build_object
from eqv_planner.sim.sampling import random_rotation, where2act_rotation
from eqv_planner.sim.scene import Scene
from eqv_planner.types import Action, ObjectState


def _wall(z=0.0, half=0.3, step=0.005):
    """A grid of points on the plane z = `z` (a wall facing -z), 5 mm apart."""
    u = np.arange(-half, half + 1e-9, step)
    x, y = np.meshgrid(u, u)
    return np.stack([x.ravel(), y.ravel(), np.full(x.size, z)], axis=1)


# The observed points alone (hidden_limit=None; the hidden space is tested below).
CLOUD = ClearanceConfig(hidden_limit=None)


def _rot_x(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def test_the_boxes_are_the_gripper_sdformats_at_the_finger_opening():
    closed, opened = gripper_boxes_G(0.0), gripper_boxes_G(0.04)
    assert len(closed) == len(opened) == 3  # palm and two fingers
    palm = [b for b in closed if b[2][1] == pytest.approx(0.10)]
    assert len(palm) == 1 and np.allclose(palm[0][1], [0, 0, -0.085])
    finger_y = sorted(b[1][1] for b in opened if b[2][1] == pytest.approx(0.006))
    assert finger_y == pytest.approx([-0.046, 0.046])  # 0.04 opening + the pad's 6 mm half width
    assert sorted(b[1][1] for b in closed if b[2][1] == pytest.approx(0.006)) == pytest.approx([-0.006, 0.006])


def test_a_head_on_approach_is_clear_and_one_along_the_wall_is_blocked():
    wall = _wall()
    point = np.zeros(3)
    # +z_G into the wall: start 5 cm in front of it, nothing in the way.
    head_on = np.eye(3)[None]
    # Tilted 90 deg: the hand lies in the wall's plane and the palm is inside it.
    along = _rot_x(np.pi / 2)[None]
    for primitive in ("pushing", "pulling"):
        assert blocked(p_W=wall, point_W=point, R_WG=np.concatenate([head_on, along]), primitive=primitive,
                       config=CLOUD).tolist() \
            == [False, True]


def test_only_a_push_is_swept_up_to_its_contact():
    # A second wall 3 cm in front of the target: clear of the start pose (5 cm back) but in a
    # push's path to contact.
    cloud = np.concatenate([_wall(), _wall(z=-0.03, half=0.04)])
    R = np.eye(3)[None]
    assert blocked(p_W=cloud, point_W=np.zeros(3), R_WG=R, primitive="pushing", config=CLOUD)[0]
    assert not blocked(p_W=cloud, point_W=np.zeros(3), R_WG=R, primitive="pushing",
                       config=ClearanceConfig(sweep_pushes=False, hidden_limit=None))[0]
    assert not blocked(p_W=cloud, point_W=np.zeros(3), R_WG=R, primitive="pulling", config=CLOUD)[0]
    # The target's own surface is what a push arrives at: never an obstacle of the sweep.
    assert not blocked(p_W=_wall(), point_W=np.zeros(3), R_WG=R, primitive="pushing", config=CLOUD)[0]


def test_a_rigid_motion_of_everything_changes_no_verdict():
    rng = np.random.default_rng(0)
    cloud = np.concatenate([_wall(), _wall(z=-0.03, half=0.04)])
    # Approaches within 60 deg of head-on, from a point off the small wall's edge.
    R_WG = np.stack([R for R in (random_rotation(rng) for _ in range(2000)) if R[2, 2] > 0.5][:64])
    point = np.array([0.07, 0.0, 0.0])
    ref = blocked(p_W=cloud, point_W=point, R_WG=R_WG, primitive="pushing", config=CLOUD)
    assert 0 < ref.sum() < len(ref)  # both verdicts occur, so the comparison can fail
    for dtype in (np.float32, np.float64):
        R, p = random_rotation(rng), rng.uniform(-1, 1, 3)
        moved = blocked(p_W=(cloud @ R.T + p).astype(dtype), point_W=(R @ point + p).astype(dtype),
                        R_WG=np.einsum("ij,kjl->kil", R, R_WG).astype(dtype), primitive="pushing", config=CLOUD)
        assert np.array_equal(moved, ref)


@pytest.mark.parametrize("field,value", [("margin", -0.001), ("margin", float("nan")), ("margin", "0.01"),
                                         ("sweep_margin", 0.2), ("tip_tolerance", -1.0), ("sweep_pushes", "yes"),
                                         ("fallback_points", 0), ("fallback_points", True), ("fallback_points", 1.5),
                                         ("hidden_limit", 1.0), ("hidden_limit", -0.1), ("hidden_limit", True),
                                         ("hidden_limit", "0.5"), ("hidden_tolerance", -0.01)])
def test_bad_config_names_the_field(field, value):
    with pytest.raises(ValueError, match=f"clearance.{field}="):
        ClearanceConfig(**{field: value})


@pytest.fixture(scope="module")
def cabinet_view():
    scene = Scene(object_model=build_object(spec=ObjectSpec(family="storage_cabinet", seed=3)), render=True)
    state = ObjectState(q={p.joint_name: 0.5 * p.upper for p in scene.object_model.movable_parts})
    return scene, state, _rendered(scene, state)


def _rendered(scene, state):
    """The scene's object at `state`, seen from a camera pose of seed 7: its 2048-point cloud."""
    rng = np.random.default_rng(7)
    camera = CameraConfig(width=320, height=240, n_points=2048)
    result = observe(scene=scene, state=state, X_OC=sample_camera_pose(scene=scene, config=camera, rng=rng),
                     config=camera, rng=rng)
    assert result.ok
    return result.observation


# Drake's verdicts: a pull's start pose (the cloud check's only test for pulls), a push's start
# pose and approach. Pushes get Where2Act's into-the-surface orientations only: most random ones
# collide. Drake's approach check stops 1 cm before contact and the sweep ignores the last 2 cm,
# so a push may be flagged a little more often than Drake finds it blocked.
CASES = {"pulling": (ClearanceConfig(margin=0.0, hidden_limit=None), PlannerConfig(approach_samples=2),
                     ("start_pose_in_collision",), 0.05),
         "pushing": (CLOUD, PlannerConfig(), ("start_pose_in_collision", "approach_in_collision"), 0.1)}


@pytest.mark.parametrize("primitive", list(CASES))
def test_it_agrees_with_drakes_check_on_a_rendered_cloud(cabinet_view, primitive):
    """Drake's verdict uses the object's true geometry; the check sees only the observed points,
    so it may miss collisions behind the cloud, but a flagged proposal is one Drake finds blocked too."""
    scene, state, obs = cabinet_view
    config, planner, drake_blocked, false_share = CASES[primitive]
    rng = np.random.default_rng(11)
    drake, ours = [], []
    for _ in range(200):
        k = int(rng.integers(len(obs.p_W)))
        R = where2act_rotation(n_W=obs.n_W[k], rng=rng) \
            if primitive == "pushing" or rng.random() < 0.5 else random_rotation(rng)
        reason = check_action(scene=scene, state=state, action=Action(p_W=obs.p_W[k], R_WG=R, primitive=primitive),
                              config=planner)
        if reason == "point_not_on_object":
            continue
        drake.append(reason in drake_blocked)
        ours.append(blocked(p_W=obs.p_W, point_W=obs.p_W[k], R_WG=R[None], primitive=primitive, config=config)[0])
    drake, ours = np.array(drake), np.array(ours)
    assert drake.sum() >= 30 and (~drake).sum() >= 25  # both kinds, so the test can fail
    assert (ours & ~drake).sum() <= false_share * (~drake).sum()  # hardly a clear proposal flagged
    assert (ours & drake).sum() >= 0.6 * drake.sum()  # most blocked ones caught from the cloud alone


def _wall_seen(X_WC=np.eye(4), depth=0.5, dtype=float):
    """A camera (64 x 48 px, 2 px between cloud points) facing a wall that fills its image at
    `depth` along z_C; the observation and the wall's point at the image centre, in W."""
    camera = CameraConfig(width=64, height=48, n_points=16)
    v, u = np.meshgrid(np.arange(0, 48, 2), np.arange(0, 64, 2), indexing="ij")
    v, u = v.ravel(), u.ravel()
    p_C = _back_project(camera.camera_info(), v, u, np.full(v.size, depth))
    R, p = X_WC[:3, :3], X_WC[:3, 3]
    n = v.size
    obs = Observation(p_W=(p_C @ R.T + p).astype(dtype), n_W=np.tile(-R[:, 2], (n, 1)),
                      part_id=np.zeros(n, np.int32), joint_id=np.full(n, -1, np.int32), part_kind=np.zeros(n, np.int8),
                      pixel_vu=np.column_stack([v, u]).astype(np.int32), X_WC=X_WC.astype(dtype), X_WO=np.eye(4),
                      meta={"camera": {"width": 64, "height": 48, "fov_y_deg": camera.fov_y_deg},
                            "n_object_pixels": 4 * n})
    return obs, R @ np.array([0.0, 0.0, depth]) + p


def test_a_hand_behind_the_seen_surface_is_hidden_and_one_before_it_is_not():
    obs, point = _wall_seen()
    seen = SeenSurface.from_observation(obs)
    assert seen.cell == 2  # one cloud point's spacing
    front = np.eye(3)  # +z_G along the camera's view: the hand between the camera and the wall
    behind = _rot_x(np.pi)  # the hand on the far side of the wall
    R_WG = np.stack([front, behind])
    for primitive in ("pushing", "pulling"):
        share = hidden_share(seen=seen, point_W=point, R_WG=R_WG, primitive=primitive)
        assert share[0] == 0.0 and share[1] == 1.0
        # Nothing observed is inside either hand: the cloud check alone passes both.
        assert blocked(p_W=obs.p_W, point_W=point, R_WG=R_WG, primitive=primitive,
                       config=CLOUD).tolist() == [False, False]
        assert blocked(p_W=obs.p_W, point_W=point, R_WG=R_WG, primitive=primitive,
                       config=ClearanceConfig(hidden_limit=0.5), seen=seen).tolist() == [False, True]
    # Points out of the image, or behind the camera, were never looked at: not hidden.
    assert not seen.hidden(np.array([[5.0, 0.0, 1.0], [0.0, 0.0, -1.0]]), tolerance=0.01).any()
    # The tolerance: just behind the wall is hidden only beyond it.
    assert seen.hidden(np.array([[0.0, 0.0, 0.505]]), tolerance=0.0)[0]
    assert not seen.hidden(np.array([[0.0, 0.0, 0.505]]), tolerance=0.01)[0]
    assert ClearanceConfig().hidden_limit == 0.5  # on by default
    with pytest.raises(ValueError, match=r"clearance.hidden_limit=0.5: needs seen="):
        blocked(p_W=obs.p_W, point_W=point, R_WG=R_WG, primitive="pushing")


def test_the_hidden_share_moves_with_the_camera_and_the_cloud():
    rng = np.random.default_rng(2)
    obs, point = _wall_seen()
    # Hands tilted across the wall's plane: partly behind it, so the share takes many values.
    R_WG = np.stack([random_rotation(rng) for _ in range(64)])
    ref = hidden_share(seen=SeenSurface.from_observation(obs), point_W=point, R_WG=R_WG, primitive="pushing")
    assert len(np.unique(ref)) > 10 and 0.0 < ref.mean() < 1.0
    for dtype in (np.float32, np.float64):
        X = np.eye(4)
        X[:3, :3], X[:3, 3] = random_rotation(rng), rng.uniform(-1, 1, 3)
        moved, moved_point = _wall_seen(X_WC=X, dtype=dtype)
        share = hidden_share(seen=SeenSurface.from_observation(moved), point_W=moved_point.astype(dtype),
                             R_WG=np.einsum("ij,kjl->kil", X[:3, :3], R_WG).astype(dtype), primitive="pushing")
        # float32 moves a sample by ~1e-7 m: one landing exactly on a cell's edge or the
        # tolerance could change side, so allow that one sample in float32, none in float64.
        one = 1.0 / 192  # the hand's samples: 4^3 per box, 3 boxes
        assert np.abs(share - ref).max() <= (one + 1e-12 if dtype == np.float32 else 1e-12)


def test_the_hidden_space_holds_the_collisions_the_cloud_check_misses(cabinet_view):
    """Random orientations at observed points of a rendered cabinet: where Drake finds the start
    pose in collision and no observed point is inside the hand, the hand is behind what the
    camera saw."""
    scene, state, obs = cabinet_view
    seen = SeenSurface.from_observation(obs)
    config = ClearanceConfig(sweep_pushes=False, hidden_limit=0.5)
    rng = np.random.default_rng(11)
    missed, caught, free, flagged_free = 0, 0, 0, 0
    for _ in range(200):
        k = int(rng.integers(len(obs.p_W)))
        R = random_rotation(rng)
        reason = check_action(scene=scene, state=state, action=Action(p_W=obs.p_W[k], R_WG=R, primitive="pushing"),
                              config=PlannerConfig(approach_samples=2))
        if reason == "point_not_on_object":
            continue
        cloud = blocked(p_W=obs.p_W, point_W=obs.p_W[k], R_WG=R[None], primitive="pushing",
                        config=ClearanceConfig(sweep_pushes=False, hidden_limit=None))[0]
        both = blocked(p_W=obs.p_W, point_W=obs.p_W[k], R_WG=R[None], primitive="pushing", config=config,
                       seen=seen)[0]
        assert both or not cloud  # the hidden check only adds
        if reason == "start_pose_in_collision" and not cloud:
            missed += 1
            caught += int(both)
        elif reason != "start_pose_in_collision":
            free += 1
            flagged_free += int(both)
    assert missed >= 25 and free >= 40  # enough of both, so the test can fail
    assert caught >= 0.9 * missed
    # Free hands behind the object are flagged too (the camera cannot tell them free), but not most.
    assert flagged_free <= 0.35 * free
