"""Bring-your-own articulated objects: URDF, SDFormat and MJCF model files as ObjectModels.

    model = build_object(spec=ObjectSpec("file", 0, {"path": "cabinet.urdf"}))
    # the same: load_object_file(path="cabinet.urdf")

The format follows the extension: `.urdf` URDF, `.sdf` SDFormat, `.xml` MJCF (MuJoCo). Spec
params: "path" (required; relative paths resolve against the current directory and are stored
absolute in `model.params`) and "model_name" (optional: picks one model of an SDFormat <world>;
for other files it must name the file's model). The seed is unused: a file is one shape.

Discovery (the file parsed into a scratch MultibodyPlant):
- Object frame O = the base link's frame, where the base is the root of the model's kinematic
  tree (the link the file welds to the world, or the one floating link). The rest of the stack
  takes +x_O as the object's front (handles, front faces): model files should face +x.
- Parts: part 0 is the base; each link moved by a 1-DoF joint is a part, ids 1..n in the file's
  joint order: prismatic -> kind "drawer", revolute or continuous -> kind "door". Links welded to
  a part (fixed joints, MJCF child bodies without joints) belong to it (`PartInfo.welded_links`;
  map bodies with `loading.part_of_body`). Any other joint type (ball, planar, universal, screw,
  floating between links, ...) is a ValueError naming the file and the joint.
- Closed is the lower limit, q grows as the part opens; axis_O and p_OAxis (the joint's child
  frame origin, on the axis of a revolute joint) are in O with every joint closed.
- Limits are the file's. A limit that is missing or infinite (|limit| >= 1e15, e.g. URDF
  continuous joints, SDFormat joints without <limit>) is replaced, keeping a finite one:
  revolute range DEFAULT_REVOLUTE_RANGE = pi/2 rad, prismatic DEFAULT_PRISMATIC_RANGE = 0.3 m,
  so both missing -> [0, range], only the upper missing -> [lower, lower + range], only the lower
  missing -> [upper - range, upper]. The scene's plant gets these limits (closed is a hard stop).
- Damping is the file's (viscous); friction 0 (Drake has no joint friction; URDF friction is
  ignored with Drake's warning); hinge_side None; handle "none" (not known from a file).
- Masses and inertias are the file's (URDF/SDFormat links without <inertial> get Drake's 1 kg
  default; MJCF computes them from geoms when a body has no <inertial>). Contact friction is the
  file's, Drake's default mu = 1 where it gives none.

Meshes: Drake reads .obj, .gltf and .vtk meshes from URDF and SDFormat, and only .obj from MJCF.
Every other mesh (.stl, .ply, .off, .glb, ...; .dae only with pycollada installed) is converted
with trimesh into an .obj in the cache, with the element's scale baked in; the cache key is a
hash of the mesh file's bytes and the scale, so a second load converts nothing. The model file
is then rewritten into the cache with every file reference made absolute (meshes, textures,
includes, MJCF compiler directories), and that copy is what the scene parses
(`model.source_path`). The same rewrite resolves package:// (and SDFormat model://) URIs against
the nearest package.xml above the model file whose <name> is the package, and drops geoms that
an MJCF <worldbody> attaches to the world itself (floors). A file that needs none of this is
parsed where it is. Cache root: $EQV_PLANNER_CACHE, else ~/.cache/eqv_planner (meshes/ and
models/ below it); writes are atomic (temporary file + rename), so parallel workers may share it.

MJCF through Drake 1.51.1's MuJoCo parser: angles are degrees unless <compiler angle="radian">
(as in MuJoCo); a top-level body without <freejoint> is welded to the world (the loader replaces
that weld), a child body without a joint to its parent; <default> classes, <include>, <inertial>
and `range` without `limited` (autolimits) work; <actuator>s become Drake actuators (the scene
feeds them zero). Drake warns about and ignores sites, tendons, equality constraints, sensors,
keyframes, joint stiffness/springref/frictionloss, torsional/rolling friction and <option>.

Not supported (clear errors or Drake's own): xacro, several models per file (except choosing one
of an SDFormat <world> by name; nested SDFormat models make several), meshes inside files that an
include pulls in (not converted), texture references other than URDF <texture filename> and MJCF
<texture file> in a rewritten copy (they stay relative to a directory they are no longer in).
Converted meshes keep geometry only: colour comes from the element's material / rgba.
"""

from __future__ import annotations

import copy
import hashlib
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path
from xml.parsers import expat

import numpy as np
from pydrake.geometry import Role, SceneGraph
from pydrake.multibody.plant import MultibodyPlant

from .loading import free_base, parse_model_file
from .types import ObjectModel, ObjectSpec, PartInfo

FILE_FAMILY = "file"
FILE_PARAMS = ("path", "model_name")
FORMATS = {".urdf": "urdf", ".sdf": "sdf", ".xml": "mjcf"}
DEFAULT_REVOLUTE_RANGE = math.pi / 2  # [rad]
DEFAULT_PRISMATIC_RANGE = 0.3  # [m]
INFINITE_LIMIT = 1e15  # a limit at least this large is "missing"
CACHE_ENV = "EQV_PLANNER_CACHE"
_DRAKE_MESHES = {"urdf": {".obj", ".gltf", ".vtk"}, "sdf": {".obj", ".gltf", ".vtk"}, "mjcf": {".obj"}}
_CONVERSION_VERSION = b"eqv-obj-1"  # part of the mesh cache key: bump when conversion changes
_KIND = {"prismatic": "drawer", "revolute": "door"}


def cache_dir() -> Path:
    """Root of the conversion cache: $EQV_PLANNER_CACHE, else ~/.cache/eqv_planner."""
    return Path(os.environ.get(CACHE_ENV) or Path.home() / ".cache" / "eqv_planner").expanduser()


def load_file_spec(*, spec: ObjectSpec, self_collision_filter: bool = True) -> ObjectModel:
    """build_object's entry for family "file": check the params, then load_object_file."""
    if not isinstance(spec.params, dict):
        raise ValueError(f"params={spec.params!r} is invalid; allowed: a dict name -> value")
    unknown = sorted(set(spec.params) - set(FILE_PARAMS))
    if unknown or "path" not in spec.params:
        raise ValueError(
            f"family 'file': params {sorted(spec.params)} are invalid (unknown {unknown}); "
            f"allowed: 'path' (required) and 'model_name'")
    return load_object_file(path=spec.params["path"], model_name=spec.params.get("model_name"), spec=spec,
                            self_collision_filter=self_collision_filter)


def load_object_file(*, path: str | os.PathLike, model_name: str | None = None, spec: ObjectSpec | None = None,
                     self_collision_filter: bool = True) -> ObjectModel:
    """The ObjectModel of a URDF/SDFormat/MJCF file (see the module docstring for the rules).

    spec: the identity to record (default: ObjectSpec("file", 0, {"path": <absolute path>})).
    Raises ValueError naming the file (and element, joint or value) for anything unsupported.
    """
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise ValueError(f"params['path']={path!r} is invalid; allowed: a model file path (.urdf, .sdf, .xml)")
    if model_name is not None and (not isinstance(model_name, str) or not model_name):
        raise ValueError(f"params['model_name']={model_name!r} is invalid; allowed: a non-empty model name")
    file = Path(os.path.abspath(Path(path).expanduser()))  # relative to the current directory
    fmt = FORMATS.get(file.suffix.lower())
    if fmt is None:
        raise ValueError(f"{file}: unknown model format {file.suffix!r}; allowed extensions: {sorted(FORMATS)}")
    if not file.is_file():
        raise ValueError(f"params['path']={str(path)!r}: model file {file} does not exist")
    source = prepare_model_file(path=file, fmt=fmt, model_name=model_name)

    plant = MultibodyPlant(0.0)
    scene_graph = SceneGraph()
    plant.RegisterAsSourceForSceneGraph(scene_graph)
    instance = parse_model_file(plant=plant, path=source, model_name=model_name)
    name = plant.GetModelInstanceName(instance)
    base = free_base(plant=plant, instance=instance, path=file)
    parts, owner = _discover_parts(plant=plant, instance=instance, base=base, path=file)
    for part in parts[1:]:
        plant.GetJointByName(part.joint_name, instance).set_default_positions([part.lower])
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base, instance))  # W reads as O
    plant.Finalize()
    context = plant.CreateDefaultContext()  # every joint closed
    X_OB = {b: plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(b, instance)) for b in owner}
    parts = [_with_axis(part=p, plant=plant, instance=instance, context=context) for p in parts]
    params = {"path": str(file), "model_name": name}
    return ObjectModel(
        spec=spec or ObjectSpec(FILE_FAMILY, 0, {"path": str(file)}),
        model_name=name, base_link=base, sdf="", parts=tuple(parts),
        size_O=_size_O(plant=plant, scene_graph=scene_graph, instance=instance, X_OB=X_OB, path=file),
        params=params, source_path=str(source), self_collision_filter=self_collision_filter)


# ----- discovery -------------------------------------------------------------------------------

def _discover_parts(*, plant, instance, base: str, path: Path) -> tuple[list[PartInfo], dict[str, str]]:
    """The parts (base first, then movable links in joint order) and link name -> part link name."""
    parent_of: dict[str, tuple[str, object]] = {}  # child link -> (parent link, joint)
    parts = [PartInfo(part_id=0, link_name=base, kind="fixed")]
    for index in plant.GetJointIndices(instance):
        joint = plant.get_joint(index)
        kind = joint.type_name()
        if kind not in ("weld", *_KIND):
            raise ValueError(
                f"{path}: joint {joint.name()!r} has type {kind!r}; allowed: revolute/continuous (a door), "
                f"prismatic (a drawer), fixed (links welded together)")
        parent_of[joint.child_body().name()] = (joint.parent_body().name(), joint)
        if kind == "weld":
            continue
        lower, upper = _limits(joint=joint, kind=kind, path=path)
        parts.append(PartInfo(
            part_id=len(parts), link_name=joint.child_body().name(), kind=_KIND[kind], joint_name=joint.name(),
            joint_kind=kind, lower=lower, upper=upper, damping=float(joint.default_damping_vector()[0])))
    movable = {p.link_name for p in parts}
    owner = {}  # every link -> the link of its part (itself, or the nearest movable/base ancestor)
    for index in plant.GetBodyIndices(instance):
        link = plant.get_body(index).name()
        up = link
        while up not in movable:
            up = parent_of[up][0]
        owner[link] = up
    parts = [replace(p, welded_links=tuple(link for link, up in owner.items() if up == p.link_name != link))
             for p in parts]
    return parts, owner


def _limits(*, joint, kind: str, path: Path) -> tuple[float, float]:
    lo, hi = float(joint.position_lower_limits()[0]), float(joint.position_upper_limits()[0])
    span = DEFAULT_REVOLUTE_RANGE if kind == "revolute" else DEFAULT_PRISMATIC_RANGE
    lo_ok, hi_ok = abs(lo) < INFINITE_LIMIT, abs(hi) < INFINITE_LIMIT
    if not lo_ok and not hi_ok:
        lo, hi = 0.0, span
    elif not hi_ok:
        hi = lo + span
    elif not lo_ok:
        lo = hi - span
    if not hi > lo:
        raise ValueError(f"{path}: joint {joint.name()!r} has limits [{lo}, {hi}]; allowed: lower < upper")
    return lo, hi


def _with_axis(*, part: PartInfo, plant, instance, context) -> PartInfo:
    """axis_O and p_OAxis of a movable part, with every joint closed (W is O here)."""
    if not part.movable:
        return part
    joint = plant.GetJointByName(part.joint_name, instance)
    axis_F = joint.revolute_axis() if part.joint_kind == "revolute" else joint.translation_axis()
    R_OF = joint.frame_on_parent().CalcPoseInWorld(context).rotation()
    p_OM = joint.frame_on_child().CalcPoseInWorld(context).translation()
    axis_O = R_OF.multiply(np.asarray(axis_F, dtype=float))
    return replace(part, axis_O=axis_O / np.linalg.norm(axis_O), p_OAxis=np.asarray(p_OM, dtype=float))


def _size_O(*, plant, scene_graph, instance, X_OB: dict, path: Path) -> np.ndarray:
    """Extents along x_O, y_O, z_O of the closed object's collision geometry (visual if none)."""
    inspector = scene_graph.model_inspector()
    corners = []
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    for role in (Role.kProximity, Role.kIllustration):
        for link, X in X_OB.items():
            frame = plant.GetBodyFrameIdIfExists(plant.GetBodyByName(link, instance).index())
            for gid in inspector.GetGeometries(frame, role) if frame is not None else ():
                obb = inspector.GetObbInGeometryFrame(gid)
                if obb is None:
                    continue
                X_OBox = X @ inspector.GetPoseInFrame(gid) @ obb.pose()
                corners.append((X_OBox @ (signs * obb.half_width()).T).T)
        if corners:
            break
    if not corners:
        raise ValueError(f"{path}: the model has no geometry with a bounded extent (box, mesh, ...)")
    corners = np.concatenate(corners)
    return np.round(corners.max(axis=0) - corners.min(axis=0), 6)


# ----- model file preparation (mesh conversion, rewritten copy) --------------------------------

class _Rewrite:
    """Collects what a model file needs changed; `needed` says whether a copy must be written."""

    def __init__(self, *, path: Path, fmt: str) -> None:
        self.path, self.fmt, self.needed = path, fmt, False

    def mesh(self, *, uri: str, base_dir: Path, scale: np.ndarray, element: str) -> tuple[str, bool]:
        """(absolute path Drake reads, scale_baked) for a mesh reference."""
        src = self.file(uri=uri, base_dir=base_dir, element=element)
        if src.suffix.lower() in _DRAKE_MESHES[self.fmt]:
            return str(src), False
        self.needed = True
        return str(convert_mesh(src=src, scale=scale, element=f"{self.path}: {element}")), True

    def file(self, *, uri: str, base_dir: Path, element: str) -> Path:
        """The absolute path a (mesh, texture, include) reference names; it must exist."""
        if uri.startswith(("package://", "model://")):
            self.needed = True  # Drake knows no such package unless we resolve it
            _, rest = uri.split("://", 1)
            package, _, relative = rest.partition("/")
            target = _package_root(package=package, model_file=self.path, element=element, uri=uri) / relative
        elif uri.startswith("file://"):
            target = Path(uri[len("file://"):])
        elif "://" in uri:
            raise ValueError(f"{self.path}: {element}: URI scheme of {uri!r} is not supported; "
                             f"allowed: relative or absolute paths, file://, package://, model://")
        else:
            target = Path(uri) if os.path.isabs(uri) else base_dir / uri
        if not target.exists():
            raise ValueError(f"{self.path}: {element} names {target}, which does not exist")
        return Path(os.path.abspath(target))


def prepare_model_file(*, path: Path, fmt: str, model_name: str | None = None) -> Path:
    """The file Drake should parse: `path` itself, or its rewritten copy in the cache."""
    try:
        root = _parse_xml(path.read_bytes())
    except expat.ExpatError as err:
        raise ValueError(f"{path}: not well-formed XML: {err}") from None
    rewrite = _Rewrite(path=path, fmt=fmt)
    if fmt == "urdf":
        _rewrite_urdf(root, rewrite)
    elif fmt == "sdf":
        root = _rewrite_sdf(root, rewrite, model_name=model_name)
    else:
        _rewrite_mjcf(root, rewrite)
    if not rewrite.needed:
        return path
    text = ET.tostring(root, encoding="unicode")
    origin = str(path).replace("--", "__")  # "--" may not appear in an XML comment
    text = f'<?xml version="1.0"?>\n<!-- {origin}, rewritten by eqv_planner.sim.objects.external -->\n{text}\n'
    digest = hashlib.sha256(text.encode()).hexdigest()[:20]
    target = cache_dir() / "models" / digest / path.name
    if not target.is_file():  # same digest, same text: written once
        _atomic_write(target, text.encode())
    return target


def _rewrite_urdf(root: ET.Element, rewrite: _Rewrite) -> None:
    base = rewrite.path.parent
    for mesh in root.iter("mesh"):
        uri = mesh.get("filename")
        element = f'<mesh filename="{uri}">'
        if not uri:
            raise ValueError(f"{rewrite.path}: {element} has no filename")
        new, baked = rewrite.mesh(uri=uri, base_dir=base, scale=_scale(mesh.get("scale"), rewrite, element),
                                  element=element)
        mesh.set("filename", new)
        if baked:
            mesh.attrib.pop("scale", None)
    for texture in root.iter("texture"):
        if texture.get("filename"):
            element = f'<texture filename="{texture.get("filename")}">'
            texture.set("filename", str(rewrite.file(uri=texture.get("filename"), base_dir=base, element=element)))


def _rewrite_sdf(root: ET.Element, rewrite: _Rewrite, *, model_name: str | None) -> ET.Element:
    base = rewrite.path.parent
    if model_name is not None:
        root = _sdf_select_model(root, rewrite, model_name=model_name)
    for mesh in root.iter("mesh"):
        uri_el, scale_el = mesh.find("uri"), mesh.find("scale")
        uri = (uri_el.text or "").strip() if uri_el is not None else ""
        element = f"<mesh><uri>{uri}</uri>"
        if not uri:
            raise ValueError(f"{rewrite.path}: {element} has no <uri>")
        scale = _scale(scale_el.text if scale_el is not None else None, rewrite, element)
        new, baked = rewrite.mesh(uri=uri, base_dir=base, scale=scale, element=element)
        uri_el.text = new
        if baked and scale_el is not None:
            mesh.remove(scale_el)
    for include in root.iter("include"):  # another model file or directory
        uri_el = include.find("uri")
        uri = (uri_el.text or "").strip() if uri_el is not None else ""
        element = f"<include><uri>{uri}</uri>"
        if not uri:
            raise ValueError(f"{rewrite.path}: {element} has no <uri>")
        uri_el.text = str(rewrite.file(uri=uri, base_dir=base, element=element))
    return root


def _sdf_select_model(root: ET.Element, rewrite: _Rewrite, *, model_name: str) -> ET.Element:
    """An <sdf> root holding only the model named `model_name` (of a <world>, or the top level)."""
    models = [m for world in root.iter("world") for m in world.findall("model")] + root.findall("model")
    names = [m.get("name") for m in models]
    if model_name not in names:
        raise ValueError(f"{rewrite.path}: model_name={model_name!r} is not a <model> of the file; it holds {names}")
    if len(models) == 1:
        return root
    rewrite.needed = True
    new_root = ET.Element(root.tag, dict(root.attrib))
    new_root.append(copy.deepcopy(models[names.index(model_name)]))
    return new_root


def _rewrite_mjcf(root: ET.Element, rewrite: _Rewrite) -> None:
    here = rewrite.path.parent
    compiler = {}
    for element in root.iter("compiler"):
        compiler.update(element.attrib)
    # MuJoCo: meshdir / texturedir, else assetdir, relative to the model file; absolute names win.
    asset_dir = here / compiler.get("assetdir", "")
    mesh_dir = here / compiler["meshdir"] if "meshdir" in compiler else asset_dir
    texture_dir = here / compiler["texturedir"] if "texturedir" in compiler else asset_dir
    parent = {child: p for p in root.iter() for child in p}
    for asset in root.iter("asset"):
        for mesh in asset.findall("mesh"):
            uri = mesh.get("file")
            if not uri:
                continue  # vertex data inline
            element = f'<mesh file="{uri}">'
            if "name" not in mesh.attrib:  # MuJoCo names it after the file; keep that name
                mesh.set("name", Path(uri).stem)
            scale = _scale(_mjcf_mesh_scale(root, mesh, parent), rewrite, element)
            new, baked = rewrite.mesh(uri=uri, base_dir=mesh_dir, scale=scale, element=element)
            mesh.set("file", new)
            if baked:
                mesh.set("scale", "1 1 1")  # baked in; explicit so <default> scales do not apply again
        for texture in asset.findall("texture"):
            if texture.get("file"):
                element = f'<texture file="{texture.get("file")}">'
                texture.set("file", str(rewrite.file(uri=texture.get("file"), base_dir=texture_dir, element=element)))
    for include in root.iter("include"):
        element = f'<include file="{include.get("file")}">'
        if not include.get("file"):
            raise ValueError(f"{rewrite.path}: {element} has no file")
        include.set("file", str(rewrite.file(uri=include.get("file"), base_dir=here, element=element)))
    for element in root.iter("compiler"):  # absolute, for what included files still name relatively
        for key, value in (("meshdir", mesh_dir), ("texturedir", texture_dir), ("assetdir", asset_dir)):
            if key in element.attrib:
                element.set(key, str(value))
    for worldbody in root.iter("worldbody"):
        # Geoms of <worldbody> itself (floors, walls) would be fixed to the scene's world, not
        # to the object: they are not part of the object.
        for geom in worldbody.findall("geom"):
            worldbody.remove(geom)
            rewrite.needed = True


def _mjcf_mesh_scale(root: ET.Element, mesh: ET.Element, parent: dict) -> str | None:
    """A mesh asset's scale: its own, else its <default> class's (inherited up the classes;
    the top-level <default> is class "main")."""
    if "scale" in mesh.attrib:
        return mesh.get("scale")
    defaults = {d.get("class") or "main": d for d in root.iter("default")}
    d = defaults.get(mesh.get("class", "main"))
    while d is not None and d.tag == "default":
        for m in d.findall("mesh"):
            if "scale" in m.attrib:
                return m.get("scale")
        d = parent.get(d)
    return None


def _scale(text: str | None, rewrite: _Rewrite, element: str) -> np.ndarray:
    if text is None or not text.strip():
        return np.ones(3)
    try:
        values = np.array([float(v) for v in text.split()])
    except ValueError:
        values = np.array([])
    if values.size == 1:
        values = np.repeat(values, 3)
    if values.shape != (3,) or not np.all(np.isfinite(values)) or np.any(values == 0):
        raise ValueError(f"{rewrite.path}: {element} has scale {text!r}; allowed: 1 or 3 finite non-zero numbers")
    return values


def _package_root(*, package: str, model_file: Path, element: str, uri: str) -> Path:
    """The directory of the nearest package.xml above the model file whose <name> is `package`."""
    searched = []
    for directory in model_file.parents:
        manifest = directory / "package.xml"
        if manifest.is_file():
            searched.append(str(manifest))
            try:
                name = (ET.parse(manifest).getroot().findtext("name") or "").strip()
            except ET.ParseError:
                continue
            if name == package:
                return directory
    raise ValueError(
        f"{model_file}: {element}: package {package!r} of {uri!r} not found: no package.xml with "
        f"<name>{package}</name> in a directory above the model file (package.xml files seen: {searched}); "
        f"put the model inside its package or use relative paths")


def convert_mesh(*, src: Path, scale: np.ndarray, element: str = "mesh") -> Path:
    """`src` (any mesh trimesh reads) as an .obj in the cache, `scale` baked in; cached by content."""
    scale = np.asarray(scale, dtype=float)
    key = hashlib.sha256(_CONVERSION_VERSION + src.read_bytes() + repr(scale.tolist()).encode()).hexdigest()[:24]
    target = cache_dir() / "meshes" / f"{key}.obj"
    if target.is_file():
        return target
    import trimesh  # only when something needs converting

    try:
        mesh = trimesh.load(str(src), force="mesh")
    except Exception as err:  # trimesh raises many types for unreadable/unsupported files
        raise ValueError(f"{element}: mesh {src} cannot be converted for Drake: trimesh cannot read it "
                         f"({type(err).__name__}: {err}); allowed: .obj/.gltf/.vtk as they are, or a "
                         f"format trimesh reads (.stl, .ply, .off, .glb, ...)") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError(f"{element}: mesh {src} has no triangles trimesh can read")
    mesh.apply_scale(scale)  # a mirroring scale also flips the faces, so normals stay outward
    _atomic_write(target, _obj_text(mesh.vertices, mesh.faces, mesh.face_normals).encode())
    return target


def _obj_text(vertices: np.ndarray, faces: np.ndarray, normals: np.ndarray) -> str:
    """Wavefront OBJ with one normal per face (flat shading): Drake's VTK renderer needs normals,
    and trimesh's smooth vertex normals need scipy (not a dependency)."""
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in vertices]
    lines += [f"vn {x:.6g} {y:.6g} {z:.6g}" for x, y, z in normals]
    lines += [f"f {a}//{n} {b}//{n} {c}//{n}" for n, (a, b, c) in enumerate(faces + 1, start=1)]
    return "# converted by eqv_planner.sim.objects.external\n" + "\n".join(lines) + "\n"


def _atomic_write(target: Path, data: bytes) -> None:
    """Write via a temporary file in the same directory and rename: readers never see a partial file."""
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _parse_xml(data: bytes) -> ET.Element:
    """ElementTree without namespace processing: Drake accepts `drake:` tags whose prefix the
    file never declares, which ElementTree's own parser rejects; here they stay plain names."""
    builder = ET.TreeBuilder(insert_comments=True)
    parser = expat.ParserCreate()
    parser.StartElementHandler = builder.start
    parser.EndElementHandler = builder.end
    parser.CharacterDataHandler = builder.data
    parser.CommentHandler = builder.comment
    parser.Parse(data, True)
    return builder.close()
