"""Model files (URDF, SDFormat, MJCF) as objects: discovery, mesh conversion, real rollouts.

The models live in tests/data/models (text only); the MJCF's STL meshes are written at test
time into tmp_path, and the conversion cache is per test ($EQV_PLANNER_CACHE in tmp_path).
"""

import math
import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh
from actions import handle_action, random_pose
from pydrake.geometry import Role
from pydrake.math import RigidTransform
from pydrake.multibody.tree import BodyIndex

from eqv_planner.apps.pipeline import rotation_from_approach
from eqv_planner.sim.objects import ObjectSpec, build_object, external, sample_initial_q
from eqv_planner.sim.objects.loading import part_of_body
from eqv_planner.sim.rollout import execute
from eqv_planner.sim.scene import Scene
from eqv_planner.types import Action, ObjectState

MODELS = Path(__file__).resolve().parents[2] / "data" / "models"
URDF = MODELS / "drawer_cabinet.urdf"
SDF = MODELS / "floating_door.sdf"


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch) -> Path:
    monkeypatch.setenv("EQV_PLANNER_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.fixture
def mjcf(tmp_path) -> Path:
    """door_box.xml beside the unit-cube STL its assets scale (meshdir="meshes")."""
    shutil.copy(MODELS / "door_box.xml", tmp_path / "door_box.xml")
    (tmp_path / "meshes").mkdir()
    trimesh.creation.box(extents=(1.0, 1.0, 1.0)).export(tmp_path / "meshes" / "unit_box.stl")
    return tmp_path / "door_box.xml"


def file_spec(path, **params) -> ObjectSpec:
    return ObjectSpec(family="file", seed=0, params={"path": str(path), **params})


def check_rollouts(scene: Scene, *, seed: int, min_pull_dq: float) -> None:
    """Pull the handle (opens), push the closed part (stays), push the open part (closes), and
    push/pull the carcass's -y side (labelled fixed, fails), all at a random SO(3) pose."""
    (part,) = scene.object_model.movable_parts
    X_WO = random_pose(seed)
    closed = ObjectState(X_WO=X_WO)
    out = execute(scene=scene, action=handle_action(scene, closed, part.link_name, "pulling"), state=closed)
    assert out.valid and out.success, out
    assert out.target_link == part.link_name and out.target_kind == part.kind and out.target_part_id == 1
    assert out.dq > min_pull_dq and out.motion_cos > 0.9
    assert out.contacts.target_contact

    out = execute(scene=scene, action=handle_action(scene, closed, part.link_name, "pushing", at="center"),
                  state=closed)
    assert out.valid and not out.success, out  # closed is the lower limit: a hard stop
    assert abs(out.dq) < 1e-3

    opened = ObjectState(X_WO=X_WO, q={part.joint_name: part.lower + 0.6 * (part.upper - part.lower)})
    out = execute(scene=scene, action=handle_action(scene, opened, part.link_name, "pushing", at="center"),
                  state=opened)
    assert out.valid and out.success, out
    assert out.dq < -0.03

    p_O = np.array([0.0, -scene.object_model.size_O[1] / 2, 0.2])  # outer face of the -y side
    R_OG = rotation_from_approach(approach=np.array([0.0, 1.0, 0.0]), closing=np.array([0.0, 0.0, 1.0]))
    for primitive in ("pushing", "pulling"):
        action = Action(p_W=X_WO @ p_O, R_WG=X_WO.rotation().matrix() @ R_OG, primitive=primitive)
        out = execute(scene=scene, action=action, state=closed)
        assert out.valid and not out.success, out
        assert out.target_kind == "fixed" and out.target_part_id == 0
        assert all(abs(v) < 1e-3 for v in out.dq_all.values())


# ----- URDF: cabinet with a drawer; welds its root to the world ----------------------------------

def test_urdf_drawer_discovery():
    model = build_object(spec=file_spec(URDF))
    assert model.sdf == "" and model.source_path == str(URDF)  # box geometry: parsed where it is
    assert model.model_name == "drawer_cabinet" and model.base_link == "carcass"
    assert model.params == {"path": str(URDF), "model_name": "drawer_cabinet"}
    base, drawer = model.parts
    assert (base.part_id, base.kind, base.welded_links) == (0, "fixed", ("carcass_top",))
    assert (drawer.part_id, drawer.kind, drawer.joint_name, drawer.joint_kind) == (1, "drawer", "drawer_joint", "prismatic")
    np.testing.assert_allclose(drawer.axis_O, [1.0, 0.0, 0.0])
    np.testing.assert_allclose(drawer.p_OAxis, [0.2, 0.0, 0.2])
    assert (drawer.lower, drawer.upper, drawer.damping, drawer.friction) == (0.0, 0.3, 2.0, 0.0)
    assert drawer.hinge_side is None and drawer.handle == "none"
    np.testing.assert_allclose(model.size_O, [0.444, 0.5, 0.4])  # handle bar front at x = 0.244


def test_urdf_world_weld_is_replaced_by_the_object_pose():
    model = build_object(spec=file_spec(URDF))
    scene = Scene(object_model=model)
    assert not scene.plant.HasJointNamed("world_to_carcass")
    assert world_attachments(scene) == [("object_pose", "carcass")]  # the scene's frame_O only
    X_WO = random_pose(1)
    scene.reset(state=ObjectState(X_WO=X_WO), X_WF=RigidTransform(), q_gripper=np.zeros(8))
    assert scene.X_WB("carcass").IsNearlyEqualTo(X_WO, 1e-12)
    assert scene.X_WB("carcass_top").IsNearlyEqualTo(X_WO @ RigidTransform([0.0, 0.0, 0.39]), 1e-12)
    assert scene.object_q() == {"drawer_joint": 0.0}
    # Every body maps to its part, welded children included (see loading.part_of_body).
    mapping = part_of_body(plant=scene.plant, instance=scene.object_instance, model=model)
    assert body_names(scene, mapping) == {"carcass": 0, "carcass_top": 0, "drawer": 1}


def body_names(scene: Scene, mapping: dict[int, int]) -> dict[str, int]:
    return {scene.plant.get_body(BodyIndex(b)).name(): part for b, part in mapping.items()}


def world_attachments(scene: Scene) -> list[tuple[str, str]]:
    """(parent frame, child body) of every joint that attaches the object to the world."""
    plant, world = scene.plant, scene.plant.world_body().index()
    joints = (plant.get_joint(i) for i in plant.GetJointIndices(scene.object_instance))
    return [(j.frame_on_parent().name(), j.child_body().name()) for j in joints if j.parent_body().index() == world]


def test_urdf_self_collision_is_filtered():
    def filtered(model) -> bool:
        # carcass_top and drawer: not joined by a joint, so only our filter separates them.
        scene = Scene(object_model=model)
        plant, inspector = scene.plant, scene.scene_graph.model_inspector()
        top, drawer = (inspector.GetGeometries(plant.GetBodyFrameIdOrThrow(plant.GetBodyByName(name).index()),
                                               Role.kProximity) for name in ("carcass_top", "drawer"))
        return all(inspector.CollisionFiltered(g, h) for g in top for h in drawer)

    assert filtered(build_object(spec=file_spec(URDF)))
    assert not filtered(build_object(spec=file_spec(URDF), self_collision_filter=False))


def test_urdf_drawer_rollouts():
    check_rollouts(Scene(object_model=build_object(spec=file_spec(URDF))), seed=2, min_pull_dq=0.03)


# ----- MJCF: box with a hinged door, every geometry an STL mesh ----------------------------------

def test_mjcf_stl_door_discovery(mjcf, cache):
    model = build_object(spec=file_spec(mjcf))
    assert model.model_name == "door_box" and model.base_link == "carcass"
    base, door = model.parts
    assert (door.kind, door.joint_name, door.joint_kind) == ("door", "door_hinge", "revolute")
    np.testing.assert_allclose(door.axis_O, [0.0, 0.0, -1.0])
    np.testing.assert_allclose(door.p_OAxis, [0.16, -0.2, 0.2])
    assert door.lower == 0.0 and door.upper == pytest.approx(math.radians(100))  # MJCF's default: degrees
    assert door.damping == 0.5 and door.welded_links == ("door_trim",)
    np.testing.assert_allclose(model.size_O, [0.364, 0.4, 0.4], atol=1e-6)
    # The STL became .obj files in the cache (one per distinct scale: 5 for 6 assets), and the
    # model parsed is a rewritten copy there naming them by absolute path.
    source = Path(model.source_path)
    assert source.is_relative_to(cache / "models") and source.name == "door_box.xml"
    objs = sorted((cache / "meshes").glob("*.obj"))
    assert len(objs) == 5
    text = source.read_text()
    assert ".stl" not in text and all(str(obj) in text for obj in objs)
    assert 'name="floor"' not in text  # a <worldbody> geom is not part of the object
    # The bar's scale (0.014 0.014 0.2) is baked into its .obj.
    bar = [o for o in objs if np.allclose(np.ptp(trimesh.load(o, force="mesh").vertices, axis=0), [0.014, 0.014, 0.2])]
    assert len(bar) == 1
    # ... and the <default class="post"> scale into the posts'.
    assert any(np.allclose(np.ptp(trimesh.load(o, force="mesh").vertices, axis=0), [0.03, 0.01, 0.01]) for o in objs)


def test_mjcf_converted_meshes_are_reused(mjcf, cache, monkeypatch):
    first = build_object(spec=file_spec(mjcf))
    stamps = {p: p.stat().st_mtime_ns for p in (cache / "meshes").glob("*.obj")}
    source_stamp = Path(first.source_path).stat().st_mtime_ns

    def no_conversion(*args, **kwargs):
        raise AssertionError("a cached mesh was converted again")

    monkeypatch.setattr(trimesh, "load", no_conversion)
    second = build_object(spec=file_spec(mjcf))
    assert second.source_path == first.source_path
    assert Path(second.source_path).stat().st_mtime_ns == source_stamp
    assert {p: p.stat().st_mtime_ns for p in (cache / "meshes").glob("*.obj")} == stamps


def test_mjcf_stl_door_scene_and_rollouts(mjcf):
    scene = Scene(object_model=build_object(spec=file_spec(mjcf)))
    # The floor geom was dropped and the MJCF's world weld replaced by the object pose.
    world_frame = scene.plant.GetBodyFrameIdOrThrow(scene.plant.world_body().index())
    assert not scene.scene_graph.model_inspector().GetGeometries(world_frame, Role.kProximity)
    assert world_attachments(scene) == [("object_pose", "carcass")]
    mapping = part_of_body(plant=scene.plant, instance=scene.object_instance, model=scene.object_model)
    assert body_names(scene, mapping) == {"carcass": 0, "door": 1, "door_trim": 1}
    check_rollouts(scene, seed=3, min_pull_dq=0.05)


def test_missing_mesh_names_file_and_element(mjcf):
    (mjcf.parent / "meshes" / "unit_box.stl").unlink()
    with pytest.raises(ValueError, match=r'door_box\.xml: <mesh file="unit_box\.stl"> names .*meshes/unit_box\.stl, '
                                         r"which does not exist"):
        build_object(spec=file_spec(mjcf))


def test_unreadable_mesh_names_file_and_element(mjcf):
    (mjcf.parent / "meshes" / "unit_box.stl").write_bytes(b"\x00\x01 not a mesh")
    with pytest.raises(ValueError, match=r'door_box\.xml: <mesh file="unit_box\.stl">: mesh .*unit_box\.stl'):
        build_object(spec=file_spec(mjcf))


# ----- SDFormat: floating base, revolute door without limits ---------------------------------

def test_sdf_floating_door_gets_default_limits():
    model = build_object(spec=file_spec(SDF))
    assert model.model_name == "locker" and model.base_link == "body" and model.source_path == str(SDF)
    (door,) = model.movable_parts
    assert (door.kind, door.joint_kind, door.damping) == ("door", "revolute", 0.3)
    assert (door.lower, door.upper) == (0.0, external.DEFAULT_REVOLUTE_RANGE)
    np.testing.assert_allclose(door.axis_O, [0.0, 0.0, 1.0])
    np.testing.assert_allclose(door.p_OAxis, [0.16, 0.2, 0.2])
    scene = Scene(object_model=model)
    assert world_attachments(scene) == [("object_pose", "body")]
    joint = scene.joints["door_hinge"]  # the plant enforces the defaults: closed is a hard stop
    assert (joint.position_lower_limits()[0], joint.position_upper_limits()[0]) == (0.0, math.pi / 2)
    with pytest.raises(ValueError, match=r"state.q\['door_hinge'\]=2.0: outside the joint's limits"):
        scene.reset(state=ObjectState(q={"door_hinge": 2.0}), X_WF=RigidTransform(), q_gripper=np.zeros(8))
    # A hair past a limit (as a simulation leaves a joint at its stop) is the limit.
    for value, limit in ((-7.8e-7, 0.0), (math.pi / 2 + 1.4e-7, math.pi / 2)):
        scene.reset(state=ObjectState(q={"door_hinge": value}), X_WF=RigidTransform(), q_gripper=np.zeros(8))
        assert scene.object_q()["door_hinge"] == limit


def test_sdf_floating_door_rollouts():
    check_rollouts(Scene(object_model=build_object(spec=file_spec(SDF))), seed=4, min_pull_dq=0.05)


def test_sdf_world_needs_a_model_name(tmp_path):
    locker = SDF.read_text().split("<sdf version=\"1.9\">", 1)[1].rsplit("</sdf>", 1)[0]
    world = tmp_path / "room.sdf"
    world.write_text(f'<?xml version="1.0"?>\n<sdf version="1.9"><world name="room">'
                     f'<model name="crate"><link name="crate_body"/></model>{locker}</world></sdf>')
    with pytest.raises(ValueError, match=r"holds models \['crate', 'locker'\]"):
        build_object(spec=file_spec(world))
    model = build_object(spec=file_spec(world, model_name="locker"))
    assert model.model_name == "locker" and len(model.movable_parts) == 1
    with pytest.raises(ValueError, match=r"model_name='shelf' is not a <model> of the file; it holds \['crate', 'locker'\]"):
        build_object(spec=file_spec(world, model_name="shelf"))


# ----- rules and errors ------------------------------------------------------------------------

def write_urdf(path: Path, *, joint: str, extra: str = "") -> Path:
    path.write_text(f"""<?xml version="1.0"?>
<robot name="probe" xmlns:drake="http://drake.mit.edu">
  <link name="base"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
  <link name="lid"><collision><geometry><box size="0.02 0.2 0.2"/></geometry></collision></link>
  {joint}
  {extra}
</robot>""")
    return path


def test_unsupported_joint_names_file_and_joint(tmp_path):
    path = write_urdf(tmp_path / "planar.urdf", joint='<joint name="lid_slide" type="planar">'
                      '<parent link="base"/><child link="lid"/><axis xyz="0 0 1"/></joint>')
    with pytest.raises(ValueError, match=r"planar\.urdf: joint 'lid_slide' has type 'planar'; allowed: revolute"):
        build_object(spec=file_spec(path))


def test_nonzero_lower_limit_is_closed(tmp_path, rng):
    path = write_urdf(tmp_path / "offset.urdf", joint='<joint name="lid_slide" type="prismatic">'
                      '<parent link="base"/><child link="lid"/><origin xyz="0.11 0 0"/><axis xyz="1 0 0"/>'
                      '<limit lower="0.05" upper="1e30" effort="0" velocity="1"/></joint>')
    model = build_object(spec=file_spec(path))
    (lid,) = model.movable_parts
    assert (lid.lower, lid.upper) == (0.05, 0.05 + external.DEFAULT_PRISMATIC_RANGE)  # infinite upper -> default
    np.testing.assert_allclose(lid.p_OAxis, [0.16, 0.0, 0.0])  # the child frame, closed
    scene = Scene(object_model=model)
    scene.reset(state=ObjectState(), X_WF=RigidTransform(), q_gripper=np.zeros(8))
    assert scene.object_q() == {"lid_slide": 0.05}
    assert sample_initial_q(model=model, rng=rng, all_closed_prob=1.0) == {"lid_slide": 0.05}
    draws = [sample_initial_q(model=model, rng=rng, all_closed_prob=0.0)["lid_slide"] for _ in range(50)]
    assert min(draws) == 0.05 and all(0.05 <= q <= 0.35 for q in draws)


def test_package_uris_resolve_against_package_xml(tmp_path, cache):
    package = tmp_path / "my_cabinets"
    (package / "urdf").mkdir(parents=True)
    (package / "meshes").mkdir()
    (package / "package.xml").write_text("<package format='2'><name>my_cabinets</name></package>")
    trimesh.creation.box(extents=(0.02, 0.2, 0.2)).export(package / "meshes" / "lid.ply")
    # An undeclared drake: prefix is fine for Drake's URDF parser, so it must be for ours too.
    lid = ('<link name="lid"><collision><geometry><mesh filename="package://my_cabinets/meshes/lid.ply"/></geometry>'
           '<drake:proximity_properties><drake:mu_dynamic value="0.8"/></drake:proximity_properties></collision></link>')
    text = write_urdf(tmp_path / "unused.urdf", joint="").read_text()
    text = text.replace(' xmlns:drake="http://drake.mit.edu"', "").replace(
        '<link name="lid"><collision><geometry><box size="0.02 0.2 0.2"/></geometry></collision></link>', lid)
    joint = ('<joint name="lid_hinge" type="continuous"><parent link="base"/><child link="lid"/>'
             '<origin xyz="0.11 0 0"/><axis xyz="0 0 1"/></joint>')
    path = package / "urdf" / "box.urdf"
    path.write_text(text.replace("</robot>", joint + "</robot>"))
    model = build_object(spec=file_spec(path))
    (hinge,) = model.movable_parts
    assert (hinge.lower, hinge.upper) == (0.0, math.pi / 2)  # continuous: no limits -> default
    assert Path(model.source_path).is_relative_to(cache)
    assert "package://" not in Path(model.source_path).read_text()
    Scene(object_model=model)

    path.write_text(path.read_text().replace("package://my_cabinets/", "package://other_cabinets/"))
    with pytest.raises(ValueError, match=r"package 'other_cabinets' of 'package://other_cabinets/meshes/lid\.ply' "
                                         r"not found"):
        build_object(spec=file_spec(path))


def test_relative_path_is_stored_absolute(tmp_path, monkeypatch):
    monkeypatch.chdir(MODELS.parent)
    model = build_object(spec=file_spec("models/floating_door.sdf"))
    assert model.params["path"] == str(SDF) and model.spec.params["path"] == "models/floating_door.sdf"


@pytest.mark.parametrize("params, message", [
    ({}, r"params \[\] are invalid .*allowed: 'path' \(required\) and 'model_name'"),
    ({"path": str(URDF), "scale": 2.0}, r"unknown \['scale'\]"),
    ({"path": "nowhere/cabinet.urdf"}, r"model file .*nowhere/cabinet\.urdf does not exist"),
    ({"path": str(MODELS / "drawer_cabinet.dae")}, r"unknown model format '\.dae'; allowed extensions"),
    ({"path": str(URDF), "model_name": "other"}, r"model_name='other' is not in the file; it holds \['drawer_cabinet'\]"),
])
def test_bad_file_params_raise(params, message):
    with pytest.raises(ValueError, match=message):
        build_object(spec=ObjectSpec(family="file", seed=0, params=params))


def test_a_tree_with_two_roots_is_an_error(tmp_path):
    path = write_urdf(tmp_path / "two.urdf", joint="")
    with pytest.raises(ValueError, match=r"links without a parent joint are \['base', 'lid'\]"):
        build_object(spec=file_spec(path))


def test_converted_meshes_render(mjcf):
    """Drake's VTK renderer needs normals in an .obj: the converted meshes carry them."""
    from pydrake.geometry import ClippingRange, DepthRange, DepthRenderCamera, RenderCameraCore
    from pydrake.math import RollPitchYaw
    from pydrake.systems.sensors import CameraInfo

    scene = Scene(object_model=build_object(spec=file_spec(mjcf)), render=True)
    core = RenderCameraCore(scene.renderer_name, CameraInfo(64, 48, np.pi / 3), ClippingRange(0.01, 10.0),
                            RigidTransform())
    camera = DepthRenderCamera(core, DepthRange(0.02, 9.0))
    # 1.5 m in front of the door (+x_O), looking back along -x_O (camera +z), at mid-height.
    X_WC = RigidTransform(RollPitchYaw(-np.pi / 2, 0.0, np.pi / 2), [1.5, 0.0, 0.2])
    query = scene.scene_graph.get_query_output_port().Eval(scene.sg_context)
    depth = np.asarray(query.RenderDepthImage(camera, query.inspector().world_frame_id(), X_WC).data).squeeze()
    assert depth[24, 32] == pytest.approx(1.5 - 0.17, abs=2e-3)  # the door's front face
