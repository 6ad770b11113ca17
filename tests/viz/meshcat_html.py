"""Read what a Meshcat HTML export holds, or replay more commands in it; serve a folder on
localhost; take a headless-Chromium screenshot of a page. (Not a conftest.py: tests/data imports
its own conftest by name.)"""

import base64
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import msgpack
import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FOV_DEG = 75.0  # vertical field of view of Meshcat's default camera (three.js PerspectiveCamera(75, ...))
ASPECT = 4 / 3  # the screenshots' 800 x 600 window
_COMMAND = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)')


def html_commands(html: str) -> list[dict]:
    """The Meshcat commands (set_object, set_transform, set_property, set_animation, ...) that a
    StaticHtml export replays, decoded from its embedded msgpack messages."""
    out = []
    for m in _COMMAND.finditer(html):
        out.append(msgpack.unpackb(base64.b64decode(m.group(1)), raw=False, strict_map_key=False,
                                   ext_hook=lambda code, data: (code, data)))
    return out


def camera_pose(commands: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """(p_WC, p_WT): where the export's opening camera stands and what it orbits about, in Drake's
    z-up W. Meshcat keeps them in three.js's y-up axes, (x, y, z)_three = (x_W, z_W, -y_W)."""
    position = [c["value"] for c in commands if c.get("type") == "set_property"
                and c["path"] == "/Cameras/default/rotated/<object>" and c["property"] == "position"]
    target = [c["value"] for c in commands if c.get("type") == "set_target"]
    assert position and target, "the export sets no camera"
    return tuple(np.array([v[0], -v[2], v[1]], dtype=float) for v in (position[-1], target[-1]))


def image_coordinates(*, p_WC: np.ndarray, p_WT: np.ndarray, p_W: np.ndarray) -> np.ndarray:
    """(K, 2) where the points p_W (K, 3) appear in an ASPECT window of a camera at p_WC looking at
    p_WT with z_W up: x right, y up, each in units of the frame's half-width / half-height, so a
    point is in the frame where both lie in [-1, 1]. Fails for a point behind the camera."""
    forward = (p_WT - p_WC) / np.linalg.norm(p_WT - p_WC)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    v = np.asarray(p_W, dtype=float) - p_WC
    depth = v @ forward
    assert (depth > 0).all(), "a point lies behind the camera"
    tan_half = np.tan(np.radians(FOV_DEG) / 2)
    return np.column_stack([(v @ right) / depth / (tan_half * ASPECT), (v @ up) / depth / tan_half])


def box_corners_W(*, X_WO: np.ndarray, lo_O, hi_O) -> np.ndarray:
    """The 8 corners of the box [lo_O, hi_O] in O, in W (X_WO 4x4)."""
    lo, hi = np.asarray(lo_O, dtype=float), np.asarray(hi_O, dtype=float)
    p_O = np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    X = np.asarray(X_WO, dtype=float)
    return p_O @ X[:3, :3].T + X[:3, 3]


def assert_opens_on(*, commands: list[dict], p_W: np.ndarray, X_WO: np.ndarray, min_height: float = 0.5) -> None:
    """The export's opening camera frames the object whose geometry holds the points p_W (K, 3):
    it orbits about a point inside the object's box, stands on its opening side (+x_O), and has
    every point in the frame, spanning at least `min_height` of the frame's height."""
    p_WC, p_WT = camera_pose(commands)
    X = np.asarray(X_WO, dtype=float)
    p_O = (np.asarray(p_W, dtype=float) - X[:3, 3]) @ X[:3, :3]
    p_OT = X[:3, :3].T @ (p_WT - X[:3, 3])
    assert (p_O.min(axis=0) <= p_OT).all() and (p_OT <= p_O.max(axis=0)).all(), (p_OT, p_O.min(axis=0), p_O.max(axis=0))
    assert (p_WC - p_WT) @ X[:3, 0] > 0, "the camera is behind the object's opening side"
    uv = image_coordinates(p_WC=p_WC, p_WT=p_WT, p_W=p_W)
    assert np.abs(uv).max() <= 1.0, f"part of the object is outside the frame: {np.abs(uv).max(axis=0)}"
    assert np.ptp(uv[:, 1]) / 2 >= min_height, f"the object spans {np.ptp(uv[:, 1]) / 2:.2f} of the frame's height"


def with_commands(html: str, commands: list[dict]) -> str:
    """The export with `commands` replayed after its own, the way StaticHtml embeds them."""
    lines = []
    for command in commands:
        data = base64.b64encode(msgpack.packb(command, use_bin_type=True)).decode("ascii")
        lines.append(f'fetch("data:application/octet-binary;base64,{data}")\n'
                     "    .then(res => res.arrayBuffer())\n"
                     "    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));")
    end = html.rindex("</body>")
    return html[:end] + "<script>\n" + "\n".join(lines) + "\n</script>\n" + html[end:]


def hidden(html: str, *paths: str) -> str:
    """The export with the scene-tree folders `paths` hidden."""
    return with_commands(html, [{"type": "set_property", "path": p, "property": "visible", "value": False}
                                for p in paths])


def without_line(html: str, marker: str) -> str:
    """The export without the line that holds `marker` (e.g. the legend element)."""
    start = html.index(marker)
    start = html.rfind("\n", 0, start) + 1
    return html[:start] + html[html.index("\n", start) + 1:]


def commands_by_path(commands: list[dict], kind: str) -> dict[str, dict]:
    return {c["path"]: c for c in commands if c.get("type") == kind}


def animation_tracks(commands: list[dict]) -> dict[tuple[str, str], list]:
    """(path, property) -> keyframes [{'time': frame, 'value': ...}] of the exported animation."""
    tracks = {}
    for c in commands:
        if c.get("type") != "set_animation":
            continue
        for clip in c["animations"]:
            for track in clip["clip"]["tracks"]:
                tracks[(clip["path"], track["name"])] = track["keys"]
    return tracks


def screenshot(url: str, out: Path, *, size=(800, 600), budget_ms: int = 6000, attempts: int = 3,
               timeout_s: float = 120.0) -> np.ndarray:
    """Headless Chromium (software WebGL) renders `url`; returns the screenshot as (H, W, 3) uint8.

    Takes 5-10 s here. Chromium has been seen to hang at start-up on CI (no output for 300 s,
    never reproduced locally, even under full CPU load), so each attempt runs in its own process
    group with a fresh profile, is killed as a whole group past `timeout_s`, and is tried again;
    the picture's checks are the caller's and do not change."""
    if CHROMIUM is None:
        pytest.fail("chromium is not installed: run scripts/setup.sh --test (installs Debian's chromium)")
    failures = []
    for attempt in range(attempts):
        profile = out.parent / f"chromium-profile-{out.stem}-{attempt}"
        log = out.parent / f"chromium-{out.stem}-{attempt}.log"
        args = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader", "--disable-dev-shm-usage", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}",
                f"--virtual-time-budget={budget_ms}", f"--screenshot={out}", url]
        # Output to a file, not a pipe: a renderer left behind by a killed browser would hold a
        # pipe open and block the read.
        with open(log, "w") as f:
            proc = subprocess.Popen(args, stdout=f, stderr=subprocess.STDOUT, start_new_session=True)
            try:
                rc = proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                rc = f"killed after {timeout_s:g} s"
            finally:
                try:
                    os.killpg(proc.pid, signal.SIGKILL)  # the browser's helpers too
                except ProcessLookupError:
                    pass
                proc.wait()
        if out.exists():
            break
        failures.append(f"attempt {attempt + 1}: rc {rc}: {log.read_text()[-1500:]}")
    assert out.exists(), "chromium wrote no screenshot:\n" + "\n".join(failures)
    import matplotlib.image

    img = matplotlib.image.imread(str(out))
    return np.round(img[..., :3] * 255).astype(np.uint8) if img.dtype != np.uint8 else img[..., :3]


def attribute(value: dict) -> np.ndarray:
    """A geometry attribute (position, color) of a decoded set_object -> (n, itemSize) float32."""
    code, data = value["array"]
    assert value["type"] == "Float32Array" and code == 23, value["type"]
    return np.frombuffer(data, dtype="<f4").reshape(-1, value["itemSize"])


def geometry_attributes(command: dict) -> dict[str, np.ndarray]:
    return {k: attribute(v) for k, v in command["object"]["geometries"][0]["data"]["attributes"].items()}


def material_rgb(command: dict) -> np.ndarray:
    """The material colour (three.js packs it as 0xRRGGBB) as RGB in [0, 1]."""
    c = int(command["object"]["materials"][0]["color"])
    return np.array([(c >> 16) & 255, (c >> 8) & 255, c & 255]) / 255.0


@pytest.fixture
def serve_dir():
    """serve_dir(folder) -> base URL of an HTTP server on 127.0.0.1 for that folder.

    A separate process, not a thread: Drake's Meshcat must be destroyed on the thread that made
    it, and a garbage collection that happens to run on a server thread would abort the tests."""
    procs = []

    def start(folder: Path) -> str:
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        procs.append(subprocess.Popen([sys.executable, "-m", "http.server", str(port), "--bind", "127.0.0.1",
                                       "--directory", str(folder)], stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL))
        url = f"http://127.0.0.1:{port}"
        for _ in range(100):
            try:
                urllib.request.urlopen(url + "/", timeout=1).close()
                return url
            except OSError:
                time.sleep(0.05)
        raise RuntimeError(f"http.server on port {port} did not start")

    yield start
    for proc in procs:
        proc.terminate()
        proc.wait(timeout=10)
