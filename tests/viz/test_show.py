"""`eqv-planner show dataset|family`: what the exported views hold, where they open, the live
view's paths, and the errors for bad input."""

import itertools

import numpy as np
import pytest
from meshcat_html import (
    assert_opens_on,
    box_corners_W,
    commands_by_path,
    geometry_attributes,
    html_commands,
    material_rgb,
)
from pydrake.math import RigidTransform, RotationMatrix

from eqv_planner.apps.cli import main
from eqv_planner.data.collect import CollectConfig
from eqv_planner.data.dataset import Dataset
from eqv_planner.data.run import collect
from eqv_planner.sim.objects import ObjectSpec, build_object
from eqv_planner.sim.scene import Scene
from eqv_planner.types import ObjectState
from eqv_planner.viz import open_meshcat
from eqv_planner.viz.draw import FAILURE, INVALID, SUCCESS, gripper_segments
from eqv_planner.viz.legend import ELEMENT_ID
from eqv_planner.viz.show import CARCASS_RGB, GRID_GAP, grid_layout, object_spec, part_colors, show_dataset, show_family

LABELS = {"p": ("success", SUCCESS), "n": ("failure", FAILURE), "x": ("invalid", INVALID)}
CLOUD = "/eqv/observation/cloud (carcass grey, each movable part a colour)"


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    """Two observed units with 8 labelled interactions each, from the real collector."""
    out = tmp_path_factory.mktemp("show") / "ds"
    config = CollectConfig(observations=2, interactions=8, seed=3, split="train", settings=["z"])
    collect(config=config, out=out, workers=1, executor="serial", progress=False)
    ds = Dataset(out)
    assert len(ds.entries) == 2
    return ds


def _matrix(command: dict) -> np.ndarray:
    return np.asarray(command["matrix"], dtype=float).reshape(4, 4).T  # three.js: column-major


@pytest.mark.parametrize("index", [0, 1])
def test_dataset_html_holds_cloud_markers_and_object(dataset, tmp_path, capsys, index):
    html = tmp_path / "unit.html"
    assert main(["show", "dataset", str(dataset.root), "--index", str(index), "--html", str(html)]) == 0
    entry = dataset.entries[index]
    unit = dataset.load(entry)
    obs, inter = unit.observation, unit.interactions
    out = capsys.readouterr().out.splitlines()
    counts = {name: entry.labels.count(c) for c, (name, _) in LABELS.items()}
    assert out[0].endswith(f"{counts['success']} success, {counts['failure']} failure, {counts['invalid']} invalid")
    assert f"{entry.family} seed {entry.seed}" in out[0] and out[1] == f"wrote {html}"

    commands = html_commands(html.read_text())
    objects = commands_by_path(commands, "set_object")
    transforms = commands_by_path(commands, "set_transform")
    # The cloud: every observed point, coloured by part (carcass grey, movable parts not).
    cloud = geometry_attributes(objects[CLOUD])
    np.testing.assert_allclose(cloud["position"], obs.p_W, atol=1e-5)
    np.testing.assert_allclose(cloud["color"], part_colors(obs.part_id), atol=1 / 255)
    assert obs.movable.any() and (obs.part_id == 0).any()
    off_grey = np.abs(cloud["color"] - CARCASS_RGB).max(axis=1)
    assert (off_grey[obs.movable] > 0.1).all() and (off_grey[~obs.movable] < 1 / 255).all()
    # One marker per interaction, in its label's folder and colour, at the stored gripper pose.
    markers = sorted((p for p in objects if p.startswith("/eqv/interactions/")), key=lambda p: p.split("/")[-1])
    assert [int(p.split("/")[-1][:3]) for p in markers] == list(range(entry.n))
    for k, path in enumerate(markers):
        folder, color = LABELS[entry.labels[k]]
        assert path.split("/")[3] == folder, path
        np.testing.assert_allclose(material_rgb(objects[path]), [color.r(), color.g(), color.b()], atol=1 / 255)
        start, end = gripper_segments(RigidTransform(RotationMatrix(inter["R_WG"][k]), inter["p_W"][k]))
        position = geometry_attributes(objects[path])["position"]
        np.testing.assert_allclose(position[0::2], start.T, atol=1e-5)
        np.testing.assert_allclose(position[1::2], end.T, atol=1e-5)
    # The object, rebuilt from the meta: at X_WO, each part where the observed joint state puts it.
    model = obs.meta["object"]["model_name"]
    assert any(p.startswith(f"/drake/scene/{model}/base_link/") for p in objects)
    scene = Scene(object_model=build_object(spec=ObjectSpec(family=entry.family, seed=entry.seed)))
    scene.reset(state=ObjectState(X_WO=RigidTransform(obs.X_WO), q=obs.meta["q"]), X_WF=RigidTransform(),
                q_gripper=np.zeros(8))
    for part in scene.object_model.parts:
        X_WB = _matrix(transforms[f"/drake/scene/{model}/{part.link_name}"])
        np.testing.assert_allclose(X_WB, scene.X_WB(part.link_name).GetAsMatrix4(), atol=1e-9)
    properties = {(c["path"], c["property"]): c["value"] for c in commands if c["type"] == "set_property"}
    assert properties[("/drake/scene/eqv_gripper", "visible")] is False  # parked at the origin: hidden
    # It opens on the object (its closed box: the observed parts may stand out of it), and the page
    # names the markers' colours in its corner.
    size = scene.object_model.size_O
    assert_opens_on(commands=commands, X_WO=obs.X_WO, p_W=box_corners_W(
        X_WO=obs.X_WO, lo_O=[-size[0] / 2, -size[1] / 2, 0.0], hi_O=[size[0] / 2, size[1] / 2, size[2]]))
    text = html.read_text()
    assert text.count(f'<div id="{ELEMENT_ID}"') == 1
    assert all(f"</span> {name}</span>" in text for name, _ in LABELS.values())


def test_dataset_labels_cover_all_three_colours(dataset):
    """The fixture's units hold successes, failures and invalid trials, so the colour check above
    sees every colour."""
    assert set("".join(e.labels for e in dataset.entries)) == {"p", "n", "x"}


def test_object_spec_rebuilds_the_observed_shape():
    plain = build_object(spec=ObjectSpec(family="oven", seed=3))
    meta = {"object": {"family": "oven", "seed": 3, "params": plain.params, "model_name": plain.model_name}}
    assert object_spec(meta=meta) == ObjectSpec(family="oven", seed=3)  # same model name as collected
    # With overrides the meta holds only the resolved values: they rebuild the same geometry.
    original = build_object(spec=ObjectSpec(family="drawer_chest", seed=1, params={"rows": 2, "handle": "knob"}))
    meta = {"object": {"family": "drawer_chest", "seed": 1, "params": original.params,
                       "model_name": original.model_name}}
    rebuilt = build_object(spec=object_spec(meta=meta))
    assert rebuilt.sdf.replace(rebuilt.model_name, "M") == original.sdf.replace(original.model_name, "M")


def test_family_html_one_folder_per_shape_without_overlap(tmp_path, capsys):
    html = tmp_path / "family.html"
    assert main(["show", "family", "drawer_chest", "--rows", "2", "--cols", "3", "--seed", "4",
                 "--html", str(html)]) == 0
    assert capsys.readouterr().out.splitlines()[0].startswith("drawer_chest: 6 shapes (seeds 4..9), 2 x 3")
    commands = html_commands(html.read_text())
    folders = {p.split("/")[3] for p in commands_by_path(commands, "set_object") if p.startswith("/drake/family/")}
    assert folders == {f"drawer_chest_{s}" for s in range(4, 10)}
    transforms = commands_by_path(commands, "set_transform")
    boxes = []
    for seed in range(4, 10):
        model = build_object(spec=ObjectSpec(family="drawer_chest", seed=seed))
        X_WO = _matrix(transforms[f"/drake/family/{model.model_name}/base_link"])
        np.testing.assert_allclose(X_WO[:3, :3], np.eye(3), atol=1e-12)  # all face +x_W
        # Closed: every part where the closed object at this pose has it.
        scene = Scene(object_model=model)
        scene.reset(state=ObjectState(X_WO=RigidTransform(X_WO)), X_WF=RigidTransform(), q_gripper=np.zeros(8))
        for part in model.movable_parts:
            np.testing.assert_allclose(_matrix(transforms[f"/drake/family/{model.model_name}/{part.link_name}"]),
                                       scene.X_WB(part.link_name).GetAsMatrix4(), atol=1e-9)
        p = X_WO[:3, 3]
        half_x, half_y = model.size_O[:2] / 2
        boxes.append((p + [-half_x, -half_y, 0], p + [half_x, half_y, model.size_O[2]]))
    for (lo_a, hi_a), (lo_b, hi_b) in itertools.combinations(boxes, 2):
        gap = np.maximum(lo_a - hi_b, lo_b - hi_a)[1:]  # y and z
        assert gap.max() >= GRID_GAP - 1e-9, (lo_a, hi_a, lo_b, hi_b)
    # It opens on the whole grid, from in front (every shape faces +x_W).
    corners = np.concatenate([box_corners_W(X_WO=np.eye(4), lo_O=lo, hi_O=hi) for lo, hi in boxes])
    assert_opens_on(commands=commands, p_W=corners, X_WO=np.eye(4))
    assert ELEMENT_ID not in html.read_text()  # nothing to explain: no legend


def test_grid_layout_rows_top_down_last_row_on_the_floor():
    sizes = np.array([[0.5, 1.0, 2.0], [0.5, 0.4, 0.3], [0.5, 0.6, 0.8], [0.5, 0.2, 0.5]])
    p = grid_layout(sizes_O=sizes, rows=2, cols=2)
    assert p[2, 2] == p[3, 2] == 0.0 and p[0, 2] == p[1, 2] == pytest.approx(0.8 + GRID_GAP)
    # Column 0 is as wide as its widest shape (1.0): column 1's centre sits past it and the gap.
    assert p[1, 1] - p[0, 1] == pytest.approx(1.0 / 2 + GRID_GAP + 0.4 / 2)
    assert p[0, 1] == p[2, 1] and (p[:, 0] == 0).all()


def test_live_views_have_the_expected_paths(dataset):
    meshcat = open_meshcat()
    summary = show_family(meshcat=meshcat, family="microwave", rows=1, cols=2, seed=7)
    assert summary.counts == {"shapes": 2}
    assert summary.paths == ("/drake/family/microwave_7", "/drake/family/microwave_8")
    for path in summary.paths:
        assert meshcat.HasPath(path) and meshcat.HasPath(f"{path}/base_link"), path

    meshcat = open_meshcat()
    summary = show_dataset(meshcat=meshcat, path=dataset.root, index=1)
    entry = dataset.entries[1]
    assert sum(summary.counts.values()) == entry.n
    model = dataset.load(entry).observation.meta["object"]["model_name"]
    assert CLOUD in summary.paths and f"/drake/scene/{model}" in summary.paths
    assert len([p for p in summary.paths if p.startswith("/eqv/interactions/")]) == entry.n
    for path in summary.paths:
        assert meshcat.HasPath(path), path
    assert meshcat.HasPath(f"/drake/scene/{model}/base_link")


def test_cli_errors(dataset, tmp_path, capsys):
    html = str(tmp_path / "x.html")
    assert main(["show", "family", "sofa", "--html", html]) == 2
    err = capsys.readouterr().err
    assert "family='sofa' is unknown" in err and "'drawer_chest'" in err and "'wardrobe'" in err
    for flag, value in (("--rows", "0"), ("--cols", "11")):
        assert main(["show", "family", "oven", flag, value, "--html", html]) == 2
        assert f"{flag[2:]}={value}: must be an integer in 1..10" in capsys.readouterr().err
    assert main(["show", "dataset", str(dataset.root), "--index", "2", "--html", html]) == 2
    assert "index=2" in (err := capsys.readouterr().err) and "has 2 units (allowed 0..1)" in err
    assert main(["show", "dataset", str(tmp_path), "--html", html]) == 2
    assert "is not a dataset" in capsys.readouterr().err
    assert main(["show", "family", "oven", "--rows", "1", "--cols", "1", "--html", str(tmp_path / "x.png")]) == 2
    assert "must end in .html" in capsys.readouterr().err
    assert main(["show", "family", "oven", "--html", html, "--hold", "3"]) == 2
    assert "--hold 3.0: applies to the live view only" in capsys.readouterr().err
    assert not (tmp_path / "x.html").exists()


def test_cli_live_view_prints_its_url(capsys):
    assert main(["show", "family", "safe", "--rows", "1", "--cols", "1", "--hold", "0"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("safe: 1 shape (seeds 0..0)") and out[1].startswith("Meshcat: http://localhost:")
