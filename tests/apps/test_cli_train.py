"""`eqv-planner train` as a user runs it: a YAML config, a kill, --resume."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from eqv_planner.data.collect import CollectConfig
from eqv_planner.data.run import collect

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("train") / "ds"
    collect(config=CollectConfig(observations=6, interactions=16, seed=3), out=out, executor="serial", progress=False)
    return out


def test_resume_after_kill(dataset, tmp_path):
    out = tmp_path / "run"
    config = tmp_path / "cfg.yaml"
    config.write_text(f"data: {dataset}\nsteps: [30, 2, 2, 0]\nbatch_size: 16\nclouds_per_batch: 2\n"
                      "n_points: 256\nval_every: 5\nval_batches: 1\nproposals: 4\ncheckpoint_every_s: 0.0\n"
                      "primitives: [pushing, pulling, pushing-left, pushing-up, pulling-up, pulling-left]\n")
    args = [sys.executable, "-m", "eqv_planner.apps.cli", "train", "--config", str(config), "--out", str(out),
            "--threads", "1"]
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline:
        if (out / "metrics.jsonl").exists() and len((out / "metrics.jsonl").read_text().splitlines()) >= 5:
            break
        time.sleep(0.1)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    killed_at = len((out / "metrics.jsonl").read_text().splitlines())
    assert 5 <= killed_at < 34
    r = subprocess.run(args + ["--resume"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    rows = [json.loads(l) for l in (out / "metrics.jsonl").read_text().splitlines()]
    assert [row["step"] for row in rows] == list(range(1, 35))  # no step lost, none twice
    r = subprocess.run(args[:-2] + ["--out", str(out), "--resume", "--seed", "7"], cwd=ROOT, capture_output=True,
                       text=True)
    assert r.returncode == 2 and "another configuration" in r.stderr and "'seed': (0, 7)" in r.stderr
    # A run started before a config field existed resumes (the field had its default then).
    saved = json.loads((out / "train_config.json").read_text())
    del saved["init_from"], saved["adaptive_seed"]
    (out / "train_config.json").write_text(json.dumps(saved))
    r = subprocess.run(args + ["--resume"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr


def test_bad_train_configs_exit_2_naming_the_file_and_the_field(tmp_path, capsys):
    from eqv_planner.apps.cli import main

    config = tmp_path / "c.yaml"
    for text, message in (("batch_sise: 32\n", f"{config}: train.batch_sise: unknown field; allowed ["),
                          ("affordance_teacher: x.pt\n", f"{config}: train.affordance_teacher='x.pt': this option "
                                                         "was removed"),
                          ("steps: [1, 2]\n", f"{config}: train.steps=[1, 2]: 4 non-negative counts")):
        config.write_text(text)
        assert main(["train", "--config", str(config), "--out", str(tmp_path / "run")]) == 2
        assert message in capsys.readouterr().err
    assert main(["train", "--config", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "run")]) == 2
    assert f"{tmp_path / 'nope.yaml'}: no such file" in capsys.readouterr().err
    # A flag is checked with the rest of the config, naming the field it sets.
    assert main(["train", "--model", "pointnet", "--out", str(tmp_path / "run")]) == 2
    assert "train.model='pointnet': allowed ['eqvafford', 'where2act']" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()  # refused before a run directory is made
