"""One writer per dataset or run directory: a second writer is refused naming the holder, a lock
left by a killed process never blocks, and collection, merge and training all take it."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from eqv_planner.data.collect import CollectConfig
from eqv_planner.data.merge import merge
from eqv_planner.data.run import collect
from eqv_planner.data.storage import DatasetWriter, read_meta
from eqv_planner.locking import LOCK_NAME, DirectoryLock, DirectoryLocked
from eqv_planner.training.config import TrainConfig
from eqv_planner.training.loop import train

ROOT = Path(__file__).resolve().parents[1]
HOLD = ("import sys, time; from eqv_planner.locking import DirectoryLock; "
        "DirectoryLock(sys.argv[1], what='test').acquire(); print('held', flush=True); time.sleep(120)")


def _holder(directory: Path) -> subprocess.Popen:
    """Another process holding `directory`'s lock (until killed)."""
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(directory)], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def _stop(proc: subprocess.Popen) -> None:
    proc.kill()
    proc.wait(timeout=10)


def test_a_second_holder_is_refused_naming_the_first_and_release_lets_it_in(tmp_path):
    first = DirectoryLock(tmp_path / "ds", what="dataset").acquire()
    record = json.loads((tmp_path / "ds" / LOCK_NAME).read_text())
    assert record["pid"] == os.getpid() and record["host"]
    with pytest.raises(DirectoryLocked, match=rf"dataset {tmp_path / 'ds'} is being written by pid {os.getpid()} on "):
        DirectoryLock(tmp_path / "ds", what="dataset").acquire()
    first.release()
    assert (tmp_path / "ds" / LOCK_NAME).read_text() == ""  # released: no holder on record
    with DirectoryLock(tmp_path / "ds", what="dataset") as second:
        assert second.held and second.previous is None
    assert not second.held


def test_a_lock_left_by_a_killed_process_is_taken_over_and_its_holder_named(tmp_path):
    proc = _holder(tmp_path / "run")
    with pytest.raises(DirectoryLocked, match=rf"pid {proc.pid} on .* since "):
        DirectoryLock(tmp_path / "run", what="training run").acquire()
    _stop(proc)  # SIGKILL: no chance to release
    with DirectoryLock(tmp_path / "run", what="training run") as lock:
        assert lock.previous["pid"] == proc.pid


def test_a_file_is_not_a_directory_to_lock(tmp_path):
    path = tmp_path / "file"
    path.write_text("x")
    with pytest.raises(ValueError, match=rf"dataset directory {path}: exists and is not a directory"):
        DirectoryLock(path, what="dataset").acquire()


def test_collection_merge_and_training_refuse_a_held_directory(tmp_path):
    small = CollectConfig(observations=2, interactions=4, seed=1)
    collect(config=small, out=tmp_path / "src", executor="serial", progress=False)
    held = tmp_path / "held"
    proc = _holder(held)
    try:
        for attempt in (lambda: collect(config=small, out=held, executor="serial", progress=False),
                        lambda: collect(config=small, out=held, executor="serial", progress=False, resume=True),
                        lambda: merge(src=tmp_path / "src", dst=held),
                        lambda: train(config=TrainConfig(data=str(tmp_path / "src")), out=held, progress=False)):
            with pytest.raises(DirectoryLocked, match=rf"is being written by pid {proc.pid} "):
                attempt()
    finally:
        _stop(proc)
    assert sorted(p.name for p in held.iterdir()) == [LOCK_NAME]  # nothing was written


def test_a_failed_resume_leaves_no_directory_behind(tmp_path):
    with pytest.raises(ValueError, match="holds no dataset"):
        DatasetWriter(root=tmp_path / "none", kind="random", config={}, resume=True)
    assert not (tmp_path / "none").exists()


def test_two_collections_started_into_one_directory_at_once_make_one_run(tmp_path):
    """Separate processes through the real CLI: the second is refused (exit 2, the holder named)
    while the first collects, which then finishes alone."""
    out = tmp_path / "ds"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    args = [sys.executable, "-m", "eqv_planner.apps.cli", "collect", "--out", str(out), "--observations", "8",
            "--interactions", "16", "--executor", "serial", "--seed", "2"]
    first = subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not ((out / LOCK_NAME).is_file() and (out / LOCK_NAME).read_text()) and time.monotonic() < deadline:
            time.sleep(0.05)
        second = subprocess.run(args, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
        assert first.poll() is None, "the first collection ended before the second started: make it longer"
        assert second.returncode == 2 and f"is being written by pid {first.pid} " in second.stderr, second.stderr
        assert first.wait(timeout=600) == 0, first.stderr.read()
    finally:
        if first.poll() is None:
            os.killpg(first.pid, signal.SIGKILL)
    meta = read_meta(out)
    assert [r["run"] for r in meta["runs"]] == [0]
    lines = (out / "index.jsonl").read_text().splitlines()
    assert sorted(json.loads(line)["unit"] for line in lines) == list(range(8))
