"""Fixtures for the visualisation tests (helpers live in meshcat_html.py)."""

import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from meshcat_html import animation_tracks, commands_by_path, html_commands, screenshot  # noqa: F401  (re-exported)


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
