"""What a model file leaves unsaid, inferred from its geometry: closed values, front, up, kinds.

The models: tests/cabinet_models.py's cabinet in the conventions real files use, and a +y-up URDF.
"""

import numpy as np
import pytest
from cabinet_models import cabinet_mjcf
from pydrake.math import RigidTransform, RotationMatrix

from eqv_planner.apps.goals import goal_reached
from eqv_planner.apps.pipeline import run
from eqv_planner.apps.scenario import load_scenario
from eqv_planner.perception.observation import CameraConfig, observe, sample_camera_pose
from eqv_planner.sim.objects import FAMILIES, ObjectSpec, build_object, load_object_file, sample_initial_q
from eqv_planner.sim.part_geometry import part_target
from eqv_planner.sim.scene import Scene
from eqv_planner.types import ObjectState


def run_file_scenario(tmp_path, *, file: str, body: str):
    """`eqv-planner run`'s result for scenario s on model `file` (beside it in tmp_path): `body`
    holds its other lines (initial_state, pose, action), as a user writes them."""
    path = tmp_path / "s.yaml"
    path.write_text(f"s:\n  object: {{file: {file}}}\n{body}")
    _, loaded = load_scenario(filename=path, name="s")
    return loaded, run(scenario=loaded, name="s")


def evidence(model, what: str) -> str:
    """The model's line of evidence on `what` ("front", "up")."""
    (line,) = [e for e in model.evidence if e.startswith(what + " ")]
    return line


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("EQV_PLANNER_CACHE", str(tmp_path / "cache"))


def test_a_door_closed_at_the_upper_limit_opens_as_q_falls(tmp_path):
    model = load_object_file(path=cabinet_mjcf(tmp_path / "cab.xml"))
    (door,) = model.movable_parts
    assert (door.kind, door.lower, door.upper, door.opening, door.closed) == ("door", -1.5, 0.0, -1, 0.0)
    assert any(line.startswith("hinge: closed at 0, where it sticks out least") for line in model.evidence)
    assert sample_initial_q(model=model, rng=np.random.default_rng(0), all_closed_prob=1.0) == {"hinge": 0.0}
    q = {"hinge": door.at_opening(0.6)}
    assert q == {"hinge": -0.6} and door.opened_by(-0.6) == 0.6
    assert goal_reached(goal="open_door", amount=0.5, model=model, q=q, q0={"hinge": 0.0}, outcome=None)
    assert not goal_reached(goal="close_door", amount=0.1, model=model, q=q, q0=q, outcome=None)
    # The scene starts it closed, with the file's range as its limits.
    scene = Scene(object_model=model)
    assert scene.object_q() == {"hinge": 0.0}
    # Given, the other end: the scenario's word wins, and says so.
    given = load_object_file(path=tmp_path / "cab.xml", closed={"hinge": "lower"})
    assert (given.movable_parts[0].opening, given.movable_parts[0].closed) == (1, -1.5)
    assert "hinge: closed at -1.5 (given); opens toward 0" in given.evidence


def test_a_closed_value_inside_the_range_cuts_it_to_the_opening_side(tmp_path):
    model = load_object_file(path=cabinet_mjcf(tmp_path / "cab.xml", hinge_range=(-1.5, 0.3)))
    (door,) = model.movable_parts
    assert (door.lower, door.upper, door.opening, door.closed) == (-1.5, 0.0, -1, 0.0)
    assert Scene(object_model=model).joints["hinge"].position_upper_limits()[0] == 0.0


@pytest.mark.parametrize("facing", ["-y", "-x"])
def test_a_file_facing_another_way_is_the_same_object_in_o(tmp_path, facing):
    """Front inferred from the door's motion and seat; then the parts, extents, targets and
    clouds in O are those of the same file written facing +x."""
    ref = load_object_file(path=cabinet_mjcf(tmp_path / "x.xml"))
    model = load_object_file(path=cabinet_mjcf(tmp_path / "t.xml", facing=facing))
    assert evidence(model, "front").startswith(f"front {facing}: votes") and evidence(model, "up").startswith("up +z")
    np.testing.assert_array_equal(ref.R_OBase, np.eye(3))
    np.testing.assert_array_equal(model.size_O, ref.size_O)
    (a,), (b,) = ref.movable_parts, model.movable_parts
    np.testing.assert_allclose(b.axis_O, a.axis_O, atol=1e-15)
    np.testing.assert_allclose(b.p_OAxis, a.p_OAxis, atol=1e-15)
    scenes = [Scene(object_model=m, render=True) for m in (ref, model)]
    targets = [part_target(scene=s, link_name="door", at="handle") for s in scenes]
    np.testing.assert_allclose(targets[1].X_OB_closed @ targets[1].p_B, targets[0].X_OB_closed @ targets[0].p_B,
                               atol=1e-12)
    config = CameraConfig()
    X_OC = sample_camera_pose(scene=scenes[0], config=config, rng=np.random.default_rng(3))
    state = ObjectState(X_WO=RigidTransform(RotationMatrix.MakeZRotation(0.7), [0.6, 0.2, 0.0]))
    clouds = [observe(scene=s, state=state, X_OC=X_OC, config=config, rng=np.random.default_rng(5)).observation
              for s in scenes]
    # The two renders rasterise differently ordered triangles, so depths differ in the last bits
    # and the points drawn from the pixels differ: the clouds are the same surface, not the same
    # samples. Every point of each lies on the other (within 2 mm), on the same part.
    for a, b in ((clouds[0], clouds[1]), (clouds[1], clouds[0])):
        d = np.linalg.norm(a.p_W[:, None, :] - b.p_W[None, :, :], axis=2)
        nearest = d.argmin(axis=1)
        assert np.quantile(d.min(axis=1), 0.99) < 2e-3
        assert np.mean(a.part_id == b.part_id[nearest]) > 0.99


def test_the_same_pull_opens_the_door_whichever_way_the_file_faces(tmp_path):
    """The user's scenario (`at: handle` pull) runs the same in O for both files."""
    results = []
    for facing in ("+x", "-y"):
        cabinet_mjcf(tmp_path / f"cab{facing}.xml", facing=facing)
        scenario = tmp_path / f"s{facing}.yaml"
        scenario.write_text(f"s:\n  object: {{file: cab{facing}.xml}}\n  initial_state: {{mode: closed}}\n"
                            "  pose: {translation: [0.5, 0.3, 0.0], rotation: !Rpy {deg: [0, 0, 40]}}\n"
                            "  action: {primitive: pulling, part: door, at: handle}\n")
        _, loaded = load_scenario(filename=scenario, name="s")
        results.append(run(scenario=loaded, name="s"))
    assert [r.status for r in results] == ["success", "success"]
    assert results[0].outcome["dq"] < -0.05  # it opens as q falls
    assert results[1].outcome["dq"] == results[0].outcome["dq"]


def test_two_side_hinged_doors_about_y_make_a_y_up_file(tmp_path):
    """A URDF in the +y-up convention: hinge axes along y outweigh the z-up default."""
    path = tmp_path / "yup.urdf"
    box = '<collision><origin xyz="{}"/><geometry><box size="{}"/></geometry></collision>'
    inertial = '<inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>'
    doors = ""
    for side, y_hinge in (("left", -0.3), ("right", 0.3)):
        sign = 1 if side == "left" else -1
        doors += (f'<link name="{side}">{inertial}{box.format(f"0 0 {0.15 * sign}", "0.02 0.8 0.3")}</link>'
                  f'<joint name="{side}_hinge" type="revolute"><parent link="body"/><child link="{side}"/>'
                  f'<origin xyz="0.21 0.4 {y_hinge}"/><axis xyz="0 {sign} 0"/>'
                  '<limit lower="0" upper="1.5" effort="10" velocity="1"/></joint>')
    # Front +x, up +y: the carcass stands on y = 0 and its doors close the x = 0.2 face.
    path.write_text(f'<robot name="yup"><link name="body">{inertial}{box.format("0 0.4 0", "0.4 0.8 0.6")}</link>'
                    f"{doors}</robot>")
    model = load_object_file(path=path)
    assert evidence(model, "front").startswith("front +x: votes")
    assert evidence(model, "up").startswith("up +y: 2 hinge axis(es) along it; the carcass stands on the origin's")
    np.testing.assert_allclose(model.size_O, [0.42, 0.6, 0.8], atol=1e-12)  # O: x front, y left, z up
    for part in model.movable_parts:
        assert part.opening == 1 and abs(part.axis_O[2]) == 1.0


def test_a_sliding_door_is_a_slider_and_a_task_on_it_ends_with_a_status(tmp_path):
    for facing in ("+x", "-y"):
        model = load_object_file(path=cabinet_mjcf(tmp_path / f"cab{facing}.xml", facing=facing, slider=True))
        (door,) = model.movable_parts
        assert evidence(model, "front").startswith(f"front {facing}")
        assert door.kind == "slider" and "slide: prismatic, 90° from the front normal: a slider" in model.evidence
        np.testing.assert_allclose(door.axis_O, [0.0, 1.0, 0.0], atol=1e-15)
    scenario = tmp_path / "s.yaml"
    scenario.write_text("s:\n  object: {file: cab-y.xml}\n  action: {primitive: pulling, part: door}\n")
    _, loaded = load_scenario(filename=scenario, name="s")
    result = run(scenario=loaded, name="s")
    assert (result.status, result.success, result.outcome) == ("unsupported_part_kind", False, {})
    assert "action.part='door' is a slider" in result.summary()


def test_a_latch_turning_about_the_front_normal_is_a_knob(tmp_path):
    cabinet_mjcf(tmp_path / "cab.xml", facing="-y", latch=True)
    model = load_object_file(path=tmp_path / "cab.xml")
    assert [(p.joint_name, p.kind) for p in model.movable_parts] == [("hinge", "door"), ("latch_joint", "knob")]
    assert evidence(model, "front").startswith("front -y")
    scenario = tmp_path / "s.yaml"
    scenario.write_text("s:\n  object: {file: cab.xml}\n  action: {primitive: pulling, part: latch}\n")
    _, loaded = load_scenario(filename=scenario, name="s")
    result = run(scenario=loaded, name="s")
    assert result.status == "unsupported_part_kind" and "action.part='latch' is a knob" in result.summary()


def test_a_centre_push_keeps_the_palm_clear_of_a_lever_across_the_door(tmp_path):
    """The lever stands 14 cm out across the panel's centre; the fingers reach 5 cm in front of
    the palm, so a push there meets the lever with the palm. The centre target moves to the
    nearest point of the panel clear of it, and the push from half open closes the door."""
    from eqv_planner.sim.part_geometry import part_boxes_closed

    cabinet_mjcf(tmp_path / "cab.xml", lever=True)
    scene = Scene(object_model=load_object_file(path=tmp_path / "cab.xml"))
    target = part_target(scene=scene, link_name="door", at="center")
    p_O = target.X_OB_closed @ target.p_B
    panel = max(part_boxes_closed(scene=scene, link_name="door")[0], key=lambda b: np.ptp(b.corners_O()[:, 1]))
    centre = panel.corners_O().mean(axis=0)
    assert p_O[0] == panel.corners_O()[:, 0].max()  # on the panel's front face
    assert np.linalg.norm(p_O[1:] - centre[1:]) > 0.05  # off the lever, which crosses the centre
    _, result = run_file_scenario(tmp_path, file="cab.xml", body=(
        "  initial_state: {mode: closed, q: {hinge: -0.6}}\n"
        "  pose: {translation: [0.5, 0.3, 0.0], rotation: !Rpy {deg: [0, 0, 40]}}\n"
        "  action: {primitive: pushing, part: door, at: center}\n"))
    assert result.status == "success" and result.outcome["dq"] > 0.05, result.summary()


def test_overrides_are_checked_where_they_are_given(tmp_path):
    path = cabinet_mjcf(tmp_path / "cab.xml")
    with pytest.raises(ValueError, match=r"closed names \['hinj'\], not joints of the model; joints: \['hinge'\]"):
        load_object_file(path=path, closed={"hinj": "lower"})
    with pytest.raises(ValueError, match=r"closed.hinge=2.0: allowed 'lower', 'upper' or a value in \[-1.5, 0.0\]"):
        load_object_file(path=path, closed={"hinge": 2.0})
    for body, message in (("front: '-w'", r"object.front='-w': allowed \['\+x', '-x'"),
                          ("front: '+z', up: '-z'", r"object.up='-z': must be orthogonal to object.front='\+z'"),
                          ("closed: {hinge: middle}", r"object.closed.hinge='middle': allowed \['lower', 'upper'\]")):
        scenario = tmp_path / "s.yaml"
        scenario.write_text(f"s:\n  object: {{file: cab.xml, {body}}}\n  action: {{part: door}}\n")
        with pytest.raises(ValueError, match=message):
            load_scenario(filename=scenario, name="s")
    scenario.write_text("s:\n  object: {family: safe, front: '+x'}\n  action: {part: door_1}\n")
    with pytest.raises(ValueError, match=r"object.front: applies to a model file \(object.file\), not to family"):
        load_scenario(filename=scenario, name="s")


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_every_procedural_family_written_as_a_file_is_read_as_built(tmp_path, family):
    """Our own objects, whose labels are known, as a user's SDFormat files: discovery finds the
    front (+x), up (+z), closed values (0, the lower limit) and kinds they were built with."""
    for seed in (0, 3):
        built = build_object(spec=ObjectSpec(family, seed))
        path = tmp_path / f"{family}_{seed}.sdf"
        path.write_text(built.sdf)
        model = load_object_file(path=path)
        assert evidence(model, "front").startswith("front +x") and evidence(model, "up").startswith("up +z"), \
            model.evidence
        np.testing.assert_array_equal(model.R_OBase, np.eye(3))
        assert [(p.kind, p.lower, p.upper, p.opening) for p in model.movable_parts] == \
            [(p.kind, p.lower, p.upper, 1) for p in built.movable_parts]


def test_a_pull_at_a_thick_round_handle_reaches_past_its_middle(tmp_path):
    """With the primitives' grasp depth (1.5 cm past the handle's front) the fingertips close on
    the front of a 4 cm round bar and slip off it; a scenario's `at: handle` pull reaches past
    the bar's middle (pipeline.handle_grasp) and opens the door."""
    from eqv_planner.apps.pipeline import handle_grasp, resolve_action
    from eqv_planner.sim.rollout import execute

    cabinet_mjcf(tmp_path / "cab.xml", round_handle=True)
    loaded, result = run_file_scenario(tmp_path, file="cab.xml", body=(
        "  initial_state: {mode: closed}\n"
        "  pose: {translation: [0.5, 0.3, 0.0], rotation: !Rpy {deg: [0, 0, 40]}}\n"
        "  action: {primitive: pulling, part: door, at: handle}\n"))
    assert result.status == "success" and result.outcome["dq"] < -0.05
    scene = Scene(object_model=load_object_file(path=tmp_path / "cab.xml"))
    state = ObjectState(X_WO=RigidTransform(RotationMatrix.MakeZRotation(np.deg2rad(40)), [0.5, 0.3, 0.0]))
    deeper = handle_grasp(scene=scene, config=loaded.action, rollout=loaded.rollout)
    # Past the bar's middle (2 cm behind its front), not through its back (4 cm).
    assert loaded.rollout.primitive.grasp_depth < 0.02 < deeper.primitive.grasp_depth < 0.04
    shallow = execute(scene=scene, action=resolve_action(scene=scene, config=loaded.action, state=state), state=state,
                      config=loaded.rollout)
    assert shallow.valid and not shallow.success
