"""Read what a Meshcat HTML export holds; serve a folder on localhost; take a headless-Chromium
screenshot of a page. (Not a conftest.py: tests/data imports its own conftest by name.)"""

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
_COMMAND = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)')


def html_commands(html: str) -> list[dict]:
    """The Meshcat commands (set_object, set_transform, set_property, set_animation, ...) that a
    StaticHtml export replays, decoded from its embedded msgpack messages."""
    out = []
    for m in _COMMAND.finditer(html):
        out.append(msgpack.unpackb(base64.b64decode(m.group(1)), raw=False, strict_map_key=False,
                                   ext_hook=lambda code, data: (code, data)))
    return out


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
