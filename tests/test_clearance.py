"""The observed-cloud clearance check: the gripper's boxes from its SDFormat, synthetic walls,
invariance to a rigid motion, agreement with Drake's own start-pose check on a rendered cloud."""

import numpy as np
import pytest

from eqv_planner.clearance import ClearanceConfig, blocked, gripper_boxes_G
from eqv_planner.objects import ObjectSpec, build_object
from eqv_planner.observation import CameraConfig, observe, sample_camera_pose
from eqv_planner.planner import PlannerConfig, check_action
from eqv_planner.rollout import Action
from eqv_planner.sampling import random_rotation, where2act_rotation
from eqv_planner.scene import ObjectState, Scene


def _wall(z=0.0, half=0.3, step=0.005):
    """A grid of points on the plane z = `z` (a wall facing -z), 5 mm apart."""
    u = np.arange(-half, half + 1e-9, step)
    x, y = np.meshgrid(u, u)
    return np.stack([x.ravel(), y.ravel(), np.full(x.size, z)], axis=1)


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
        assert blocked(p_W=wall, point_W=point, R_WG=np.concatenate([head_on, along]), primitive=primitive).tolist() \
            == [False, True]


def test_only_a_push_is_swept_up_to_its_contact():
    # A second wall 3 cm in front of the target: clear of the start pose (5 cm back) but in a
    # push's path to contact.
    cloud = np.concatenate([_wall(), _wall(z=-0.03, half=0.04)])
    R = np.eye(3)[None]
    assert blocked(p_W=cloud, point_W=np.zeros(3), R_WG=R, primitive="pushing")[0]
    assert not blocked(p_W=cloud, point_W=np.zeros(3), R_WG=R, primitive="pushing",
                       config=ClearanceConfig(sweep_pushes=False))[0]
    assert not blocked(p_W=cloud, point_W=np.zeros(3), R_WG=R, primitive="pulling")[0]
    # The target's own surface is what a push arrives at: never an obstacle of the sweep.
    assert not blocked(p_W=_wall(), point_W=np.zeros(3), R_WG=R, primitive="pushing")[0]


def test_a_rigid_motion_of_everything_changes_no_verdict():
    rng = np.random.default_rng(0)
    cloud = np.concatenate([_wall(), _wall(z=-0.03, half=0.04)])
    # Approaches within 60 deg of head-on, from a point off the small wall's edge.
    R_WG = np.stack([R for R in (random_rotation(rng) for _ in range(2000)) if R[2, 2] > 0.5][:64])
    point = np.array([0.07, 0.0, 0.0])
    ref = blocked(p_W=cloud, point_W=point, R_WG=R_WG, primitive="pushing")
    assert 0 < ref.sum() < len(ref)  # both verdicts occur, so the comparison can fail
    for dtype in (np.float32, np.float64):
        R, p = random_rotation(rng), rng.uniform(-1, 1, 3)
        moved = blocked(p_W=(cloud @ R.T + p).astype(dtype), point_W=(R @ point + p).astype(dtype),
                        R_WG=np.einsum("ij,kjl->kil", R, R_WG).astype(dtype), primitive="pushing")
        assert np.array_equal(moved, ref)


@pytest.mark.parametrize("field,value", [("margin", -0.001), ("margin", float("nan")), ("margin", "0.01"),
                                         ("sweep_margin", 0.2), ("tip_tolerance", -1.0), ("sweep_pushes", "yes"),
                                         ("fallback_points", 0), ("fallback_points", True), ("fallback_points", 1.5)])
def test_bad_config_names_the_field(field, value):
    with pytest.raises(ValueError, match=f"clearance.{field}="):
        ClearanceConfig(**{field: value})


@pytest.fixture(scope="module")
def cabinet_view():
    scene = Scene(object_model=build_object(spec=ObjectSpec(family="storage_cabinet", seed=3)), render=True)
    state = ObjectState(q={p.joint_name: 0.5 * p.upper for p in scene.object_model.movable_parts})
    rng = np.random.default_rng(7)
    camera = CameraConfig(width=320, height=240, n_points=2048)
    result = observe(scene=scene, state=state, X_OC=sample_camera_pose(scene=scene, config=camera, rng=rng),
                     config=camera, rng=rng)
    assert result.ok
    return scene, state, result.observation


# Drake's verdicts: a pull's start pose (the cloud check's only test for pulls), a push's start
# pose and approach. Pushes get Where2Act's into-the-surface orientations only: most random ones
# collide. Drake's approach check stops 1 cm before contact and the sweep ignores the last 2 cm,
# so a push may be flagged a little more often than Drake finds it blocked.
CASES = {"pulling": (ClearanceConfig(margin=0.0), PlannerConfig(approach_samples=2), ("start_pose_in_collision",),
                     0.05),
         "pushing": (ClearanceConfig(), PlannerConfig(), ("start_pose_in_collision", "approach_in_collision"), 0.1)}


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
