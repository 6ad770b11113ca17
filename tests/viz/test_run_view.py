"""`eqv-planner run --meshcat / --html`: what the views hold, where they open, that a browser
shows the object large with the legend over the page, and that the live server is on localhost only."""

import json
import socket
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from meshcat_html import (  # noqa: F401
    animation_tracks,
    assert_opens_on,
    commands_by_path,
    geometry_attributes,
    hidden,
    html_commands,
    material_rgb,
    screenshot,
    without_line,
)
from pydrake.math import RigidTransform
from pydrake.multibody.tree import BodyIndex

from eqv_planner.apps.cli import main
from eqv_planner.apps.pipeline import run
from eqv_planner.apps.scenario import load_scenario
from eqv_planner.sim.objects import build_object
from eqv_planner.sim.scene import Scene
from eqv_planner.types import Action, ObjectState
from eqv_planner.viz import RunViz, open_meshcat
from eqv_planner.viz.camera import corners_W, geometry_corners_B
from eqv_planner.viz.draw import colormap
from eqv_planner.viz.legend import AFFORDANCE, ELEMENT_ID, SCORE
from eqv_planner.viz.run_view import action_waypoints_W
from eqv_planner.viz.show import object_spec

REPO = Path(__file__).resolve().parents[2]
MAIN_JOB = REPO / "scenarios/learned/open_drawer_so3.yaml"  # the README's main job
PUSH = REPO / "scenarios/push_drawer.yaml"
CLOUD = "observation/cloud (affordance 0 purple to 1 yellow)"
PROPOSALS = "proposals (critic score 0 red to 1 green)"


@pytest.fixture(scope="module")
def learned_export(tmp_path_factory):
    """The README main job through the real CLI, with --html and --out."""
    out = tmp_path_factory.mktemp("learned")
    html, result = out / "run.html", out / "run.json"
    assert main(["run", str(MAIN_JOB), "--html", str(html), "--out", str(result)]) == 0
    return html.read_text(), json.loads(result.read_text())


def test_learned_run_html_holds_every_step(learned_export):
    html, result = learned_export
    commands = html_commands(html)
    objects = commands_by_path(commands, "set_object")
    steps = result["steps"]
    assert len(steps) >= 2  # the main job takes several steps: the view must show each of them
    for step in steps:
        base = f"/eqv/step_{step['step']:02d}"
        cloud = geometry_attributes(objects[f"{base}/{CLOUD}"])
        assert cloud["position"].shape == (step["observation"]["n_points"], 3)
        # The cloud is coloured by the predicted affordance: at the top points, the colour of
        # their affordance on the named colour map; over the cloud, many colours.
        for top in step["top_actions"]:
            i = np.argmin(np.linalg.norm(cloud["position"] - np.array(top["p_W"]), axis=1))
            np.testing.assert_allclose(cloud["color"][i], colormap([top["affordance"]], name=AFFORDANCE.cmap)[0],
                                       atol=1 / 255)
        assert len(np.unique(np.round(cloud["color"], 3), axis=0)) > 20
        # Proposals coloured by score; the planner's rejections in their own folder, with reasons.
        top = [p for p in objects if p.startswith(f"{base}/{PROPOSALS}/top/")]
        assert 1 <= len(top) <= 20
        for path in top:
            score = float(path.rsplit("_score_", 1)[1])
            np.testing.assert_allclose(material_rgb(objects[path]), colormap([score], name=SCORE.cmap)[0],
                                       atol=2 / 255 + 0.01)
        rejected = [p for p in objects if p.startswith(f"{base}/{PROPOSALS}/rejected/")]
        assert len(rejected) == len(step["plan"]["rejected"])
        for path, rej in zip(sorted(rejected), step["plan"]["rejected"]):
            assert path.endswith(rej["reason"])
        # The chosen action and its waypoints (start pose -> contact -> stroke end).
        if step["status"] == "executed":
            a = step["plan"]["action"]
            action = Action(p_W=np.array(a["p_W"]), R_WG=np.array(a["R_WG"]), primitive=a["primitive"])
            line = geometry_attributes(objects[f"{base}/chosen/path/line"])["position"]
            np.testing.assert_allclose(line, action_waypoints_W(action=action, config=RunViz(meshcat=None)
                                                                .primitive_config), atol=1e-6)
            assert f"{base}/chosen/gripper" in objects and f"{base}/chosen/frame G (x red, y green, z blue)/z" in objects
            point = commands_by_path(commands, "set_transform")[f"{base}/chosen/point"]
            np.testing.assert_allclose(np.reshape(point["matrix"], (4, 4))[3, :3], action.p_W, atol=1e-9)
    # No legend stands in the scene: the folders name the scales, and the page lays them over its corner.
    assert not [p for p in objects if "legend" in p.lower()]
    assert not [p for p, c in objects.items() if p.startswith("/eqv/")
                and any(g["type"] == "BoxGeometry" for g in c["object"].get("geometries", []))]
    assert html.count(f'<div id="{ELEMENT_ID}"') == 1
    assert "affordance (viridis)" in html and "critic score (RdYlGn)" in html


def _object_corners_W(*, obj: dict, X_WO) -> np.ndarray:
    """The corners of the boxes of the object's drawn geometry, closed, at X_WO (4x4)."""
    scene = Scene(object_model=build_object(spec=object_spec(meta={"object": obj})))
    scene.reset(state=ObjectState(X_WO=RigidTransform(np.asarray(X_WO))), X_WF=RigidTransform(), q_gripper=np.zeros(8))
    plant = scene.plant
    corners_B = geometry_corners_B(plant=plant, scene_graph=scene.scene_graph, instances=[scene.object_instance])
    X_WB = {i: plant.EvalBodyPoseInWorld(scene.plant_context, plant.get_body(BodyIndex(i))).GetAsMatrix4()
            for i in corners_B}
    return corners_W(corners_B=corners_B, X_WB=X_WB)


def test_learned_run_html_opens_on_the_object(learned_export):
    html, result = learned_export
    assert_opens_on(commands=html_commands(html), p_W=_object_corners_W(obj=result["object"], X_WO=result["X_WO"]),
                    X_WO=result["X_WO"])


def test_learned_run_html_plays_the_executed_motion(learned_export):
    html, result = learned_export
    tracks = animation_tracks(html_commands(html))
    model = result["object"]["model_name"]
    drawer = tracks[(f"/drake/scene/{model}/drawer_1", ".position")]
    hand = tracks[("/drake/scene/eqv_gripper/hand", ".position")]
    assert len(drawer) == len(hand) > 30 * len(result["steps"])  # 30 fps over every step
    # The drawer opens over the run: from closed to past the goal (the goal's amount is 0.1 m).
    p = np.array([k["value"] for k in drawer])
    assert np.linalg.norm(p[-1] - p[0]) > 0.09
    # Each step's folder is visible during its own part of the playback, one at a time.
    visible = {path: keys for (path, prop), keys in tracks.items() if prop == ".visible"}
    assert sorted(visible) == [f"/eqv/step_{s['step']:02d}" for s in result["steps"]]
    last_frame = drawer[-1]["time"]
    for frame in range(0, last_frame + 1, 5):
        shown = 0
        for keys in visible.values():
            state = [k["value"] for k in keys if k["time"] <= frame]
            shown += bool(state and state[-1])
        assert shown == 1, frame


def _explicit_run(*, meshcat, html=None):
    name, scenario = load_scenario(filename=PUSH, name="z")
    viz = RunViz(meshcat=meshcat, html=html)
    result = run(scenario=scenario, name=name, viz=viz)
    return result, viz, viz.finish()


def test_live_view_has_the_expected_scene_paths():
    meshcat = open_meshcat()
    result, viz, html = _explicit_run(meshcat=meshcat)
    assert result.success and html is None
    model = result.object["model_name"]
    for path in [f"/drake/scene/{model}/base_link", f"/drake/scene/{model}/drawer_1", "/drake/scene/eqv_gripper/hand",
                 "/eqv/step_00/chosen/gripper", "/eqv/step_00/chosen/point", "/eqv/step_00/chosen/path/line",
                 "/eqv/step_00/chosen/frame G (x red, y green, z blue)/x"]:
        assert meshcat.HasPath(path), path
    assert not meshcat.HasPath("/eqv/step_00/observation")  # an explicit action observes nothing
    assert viz.recorder.duration > 0.5
    # The live page opens on the object too (the export replays the same scene state).
    assert_opens_on(commands=html_commands(meshcat.StaticHtml()),
                    p_W=_object_corners_W(obj=result.object, X_WO=result.X_WO), X_WO=result.X_WO)


def _listening_addresses(port: int) -> set[str]:
    """Local IPv4 addresses with a TCP socket listening on `port` (from /proc/net/tcp)."""
    out = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        addr, p = local.split(":")
        if int(p, 16) == port and state == "0A":  # 0A: LISTEN
            out.add(socket.inet_ntoa(bytes.fromhex(addr)[::-1]))
    return out


def _other_ipv4() -> str | None:
    """A non-loopback IPv4 address of this machine, if it has one."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        s.connect(("10.255.255.255", 1))  # no packet is sent; this only picks the outgoing interface
        addr = s.getsockname()[0]
    except OSError:
        return None
    finally:
        s.close()
    return None if addr.startswith("127.") else addr


def test_live_server_answers_on_localhost_only():
    meshcat = open_meshcat()
    port = meshcat.port()
    assert meshcat.web_url() == f"http://localhost:{port}"
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=5) as reply:
        assert reply.status == 200 and b"meshcat" in reply.read().lower()
    assert _listening_addresses(port) == {"127.0.0.1"}
    other = _other_ipv4()
    if other is not None:
        with pytest.raises((urllib.error.URLError, ConnectionError, OSError)):
            urllib.request.urlopen(f"http://{other}:{port}/", timeout=3)


def _changed(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pixels where two screenshots differ by more than 30 of 255 in some channel."""
    return np.abs(a.astype(int) - b.astype(int)).max(axis=2) > 30


def test_browser_shows_the_object_large_and_the_legend_over_the_page(learned_export, tmp_path, serve_dir):
    """Headless Chromium opens variants of the README main job's export from a localhost server.

    The object's share of the frame: the pixels where the object alone (the export with /eqv and
    the gripper hidden, the legend removed) differs from the empty scene (everything hidden) seen
    from the same camera, i.e. its silhouette. From the robot's camera it was 4.5%; the opening
    view must give at least 15%, around the frame's centre. The legend: adding it to the empty
    scene changes pixels only in the page's bottom-left corner, and those show both scales' ends."""
    html, _ = learned_export
    plain = without_line(html, f'<div id="{ELEMENT_ID}"')
    pages = {"object": hidden(plain, "/eqv", "/drake/scene/eqv_gripper"), "empty": hidden(plain, "/eqv", "/drake"),
             "legend": hidden(html, "/eqv", "/drake")}
    for name, page in pages.items():
        (tmp_path / f"{name}.html").write_text(page)
    url = serve_dir(tmp_path)
    shots = {name: screenshot(f"{url}/{name}.html", tmp_path / f"{name}.png") for name in pages}
    height, width = shots["empty"].shape[:2]

    silhouette = _changed(shots["object"], shots["empty"])
    assert silhouette.mean() >= 0.15, silhouette.mean()
    rows, cols = np.nonzero(silhouette)
    assert abs(cols.mean() / width - 0.5) < 0.15 and abs(rows.mean() / height - 0.5) < 0.15, (cols.mean(), rows.mean())

    legend = _changed(shots["legend"], shots["empty"])
    rows, cols = np.nonzero(legend)
    assert legend.mean() > 0.01, legend.mean()
    assert cols.max() < 0.4 * width and rows.min() > 0.6 * height, (cols.max(), rows.min())
    corner = shots["legend"][rows.min():rows.max() + 1, :cols.max() + 1].reshape(-1, 3).astype(int)
    for scale in (AFFORDANCE, SCORE):
        for rgb in colormap([scale.vmin, scale.vmax], name=scale.cmap):
            assert np.abs(corner - np.round(rgb * 255)).max(axis=1).min() <= 12, (scale.cmap, rgb)


def test_cli_view_errors(capsys, tmp_path):
    assert main(["run", str(PUSH), "--meshcat", "--hold", "0"]) == 2  # two scenarios in the file
    assert "pass --scenario NAME" in capsys.readouterr().err
    assert main(["run", str(PUSH), "--scenario", "z", "--html", str(tmp_path / "x.png")]) == 2
    assert "must end in .html" in capsys.readouterr().err
    assert main(["run", str(PUSH), "--scenario", "z", "--hold", "3"]) == 2
    assert "--hold 3.0: applies to --meshcat only" in capsys.readouterr().err


def test_cli_html_one_file_per_scenario(tmp_path):
    assert main(["run", str(PUSH), "--html", str(tmp_path / "push.html")]) == 0
    assert sorted(p.name for p in tmp_path.glob("*.html")) == ["push.so3.html", "push.z.html"]


def test_visualisation_off_adds_nothing(drawer_scene):
    """Without a Meshcat the scene's diagram has no visualiser (collection never makes one)."""
    names = {type(s).__name__ for s in drawer_scene.diagram.GetSystems()}
    assert not any("Meshcat" in n for n in names), names
    assert drawer_scene.visualizer is None
