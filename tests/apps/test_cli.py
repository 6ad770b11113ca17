"""The real CLI in a subprocess, as users run it."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from eqv_planner.apps.scenario import scenario_names

ROOT = Path(__file__).resolve().parents[2]
SCENARIO_FILES = sorted((ROOT / "scenarios").glob("*.yaml"))


def cli(*args, cwd=ROOT):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.run(
        [sys.executable, "-m", "eqv_planner.apps.cli", *map(str, args)], cwd=cwd, env=env, capture_output=True,
        text=True, timeout=300,
    )


def test_the_examples_cover_every_task():
    names = {p.stem for p in SCENARIO_FILES}
    assert {"pull_drawer", "push_drawer", "pull_door", "push_door"} <= names
    for path in SCENARIO_FILES:
        assert {"z", "so3"} <= set(scenario_names(filename=path)), path


@pytest.mark.parametrize("path", SCENARIO_FILES, ids=lambda p: p.stem)
def test_every_scenario_file_runs_and_succeeds(path, tmp_path):
    out = tmp_path / "result.json"
    proc = cli("run", path, "--out", out)
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stdout.splitlines() if ": SUCCESS" in line or ": FAILURE" in line]
    assert len(lines) == len(scenario_names(filename=path)), proc.stdout
    data = json.loads(out.read_text())
    assert data["success"] is True and data["status"] == "success"
    for run in data["runs"]:
        assert run["success"] is True and run["status"] == "success"
        o = run["outcome"]
        assert o["valid"] and o["target_kind"] in ("door", "drawer")
        assert abs(o["dq"]) > 0.01
        expected_sign = 1 if run["action"]["primitive"] == "pulling" else -1
        assert o["dq"] * expected_sign > 0
        assert set(run["timings"]) >= {"build_object", "build_scene", "resolve_action", "execute", "total"}
    # The SO(3) copy of a scenario moves the part exactly as the upright one does.
    by_name = {r["scenario"]: r for r in data["runs"]}
    assert abs(by_name["z"]["outcome"]["dq"] - by_name["so3"]["outcome"]["dq"]) < 2e-5


def test_single_scenario_result_has_top_level_fields(tmp_path):
    out = tmp_path / "r.json"
    proc = cli("run", ROOT / "scenarios/pull_drawer.yaml", "--scenario", "so3", "--out", out)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(out.read_text())
    assert data["scenario"] == "so3" and data["success"] is True and data["status"] == "success"
    assert data["outcome"]["target_joint"] == "drawer_1_joint"


def test_failed_action_still_exits_zero(tmp_path):
    path = tmp_path / "fail.yaml"
    path.write_text(
        "carcass:\n"
        "  object: {family: drawer_chest, seed: 0, params: {rows: 1, cols: 1, handle: bar_h}}\n"
        "  action: {primitive: pulling, part: base_link, at: center}\n"
    )
    out = tmp_path / "r.json"
    proc = cli("run", path, "--out", out)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(out.read_text())
    assert data["success"] is False and data["status"] in ("failure", "start_pose_in_collision", "point_not_on_object")


@pytest.mark.parametrize(
    "text, message",
    [
        ("s:\n  objct: {}\n", "scenario 's': objct: unknown field; allowed ['action', "),
        ("s:\n  action: {primitive: shove, part: drawer_1}\n", "action.primitive='shove'"),
        ("s:\n  object: {family: sofa}\n  action: {part: drawer_1}\n", "sofa"),
        ("s:\n  object: {family: drawer_chest, params: {rows: 99}}\n  action: {part: drawer_1}\n", "rows"),
        ("s:\n  object: {family: drawer_chest, params: {rows: 1, cols: 1}}\n  action: {part: drawer_9}\n",
         "drawer_9"),
        ("s:\n  object: {family: drawer_chest, params: {rows: 1, cols: 1}}\n"
         "  initial_state: {q: {drawer_1_joint: 5.0}}\n  action: {part: drawer_1}\n", "outside its limits"),
    ],
)
def test_bad_input_exits_nonzero_with_a_message(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    proc = cli("run", path)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr


def test_missing_file_and_unknown_scenario(tmp_path):
    proc = cli("run", tmp_path / "nope.yaml")
    assert proc.returncode == 2 and "does not exist" in proc.stderr
    proc = cli("run", ROOT / "scenarios/pull_drawer.yaml", "--scenario", "nope")
    assert proc.returncode == 2 and "valid names are ['z', 'so3']" in proc.stderr


def test_bench_rollout_prints_json_lines():
    proc = cli("bench", "rollout", "--trials", "3")
    assert proc.returncode == 0, proc.stderr
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    for row in rows:
        assert {"bench", "metric", "value", "unit"} <= set(row)
    headline = [r for r in rows if r["metric"] == "trials_per_s_per_core"]
    assert {(r["workload"], r["config"]) for r in headline} == {
        (w, c) for w in ("random_where2act", "pull_handle") for c in ("default", "fine", "slow")
    }
    assert all(r["value"] > 0 for r in headline)


def test_bench_rejects_bad_arguments():
    proc = cli("bench", "rollout", "--configs", "fine")
    assert proc.returncode == 2 and "'default' first" in proc.stderr
    proc = cli("bench", "rollout", "--trials", "1")
    assert proc.returncode == 2 and "--trials=1" in proc.stderr


def test_dataset_summary_and_show():
    proc = cli("dataset", "summary")
    assert proc.returncode == 0, proc.stderr
    assert "total" in proc.stdout and "600" in proc.stdout and "dishwasher" in proc.stdout
    proc = cli("dataset", "show", "--split", "train", "--index", "3", "--observe", "--setting", "z")
    assert proc.returncode == 0, proc.stderr
    assert "train[3]: family=" in proc.stdout and "observation (z, seed 0): ok" in proc.stdout
    proc = cli("dataset", "show", "--split", "test_cats", "--index", "5000")
    assert proc.returncode == 2 and "index=5000" in proc.stderr


def test_a_reader_that_closes_the_pipe_ends_the_command_quietly():
    """`eqv-planner dataset summary | head -1`: the reader has gone before the first write. The
    command ends with 0 and no traceback (a script under `set -o pipefail` goes on)."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run([sys.executable, "-m", "eqv_planner.apps.cli", "dataset", "summary"], cwd=ROOT,
                              stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=120)
    finally:
        os.close(write_end)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


def test_bench_observe_prints_json_lines():
    proc = cli("bench", "observe", "--views", "2", "--n-points", "256")
    assert proc.returncode == 0, proc.stderr
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    ms = [r for r in rows if r["metric"] == "ms_per_observation"]
    assert {(r["width"], r["height"], r["n_points"]) for r in ms} == {(640, 480, 256), (320, 240, 256)}
    assert all(r["value"] > 0 and r["unit"] == "ms" for r in ms)


def test_bench_collect_prints_rates_and_the_scaling_ratio():
    proc = cli("bench", "collect", "--observations", "2", "--interactions", "4")
    assert proc.returncode == 0, proc.stderr
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    rates = {r["workers"]: r["value"] for r in rows if r["metric"] == "interactions_per_hour"}
    assert set(rates) == {1, 2} and all(v > 0 for v in rates.values())
    (ratio,) = [r for r in rows if r["metric"] == "scaling_ratio"]
    assert ratio["value"] == pytest.approx(rates[2] / rates[1], rel=0.01)
    assert all({"bench", "metric", "value", "unit"} <= set(r) for r in rows)


def test_bench_model_prints_the_side_by_side_figures():
    proc = cli("bench", "model", "--repeats", "2")
    assert proc.returncode == 0, proc.stderr
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    fwd = {(r["model"], r["n_points"]) for r in rows if r["metric"] == "forward_ms"}
    assert fwd == {(m, n) for m in ("eqvafford", "baseline", "published_layout") for n in (1024, 2048)}
    assert {r["model"] for r in rows if r["metric"] == "train_step_s"} == {"eqvafford", "baseline"}
    assert all(r["value"] > 0 for r in rows)


def test_bench_decide_prints_latencies():
    proc = cli("bench", "decide", "--repeats", "1")
    assert proc.returncode == 0, proc.stderr
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    decision = [r for r in rows if r["metric"] == "decision_ms"]
    assert {(r["n_points"], r["m"], r["k"]) for r in decision} == {(n, m, 100) for n in (1024, 2048) for m in (1, 10)}
    for r in decision:
        assert r["value"] >= r["infer_ms"] > 0
    clearance = [r for r in rows if r["metric"] == "clearance_ms"]
    assert {(r["n_points"], r["primitive"], r["k"]) for r in clearance} == {
        (n, p, 100) for n in (1024, 2048) for p in ("pushing", "pulling")}
    prior = [r for r in rows if r["metric"] == "kind_prior_ms"]
    shipped = (ROOT / "models/eqvafford_pushpull_z_part_kind/checkpoint.pt").is_file()
    assert {r["n_points"] for r in prior} == ({1024, 2048} if shipped else set())
    assert len(rows) == len(decision) + len(clearance) + len(prior) and all(r["value"] > 0 for r in clearance + prior)


@pytest.mark.parametrize("args, message", [
    (["train", "--out", "{tmp}/run", "--threads", "-1"], "argument --threads: '-1': must be an integer >= 0"),
    (["collect", "--out", "{tmp}/ds", "--seed", "-1"], "argument --seed: '-1': must be an integer >= 0"),
    (["run", "scenarios/pull_door.yaml", "--meshcat", "--hold", "-5"],
     "argument --hold: '-5': must be a finite number of seconds >= 0"),
    (["run", "scenarios/pull_door.yaml", "--meshcat", "--hold", "nan"],
     "argument --hold: 'nan': must be a finite number of seconds >= 0"),
    (["show", "family", "safe", "--hold", "inf"], "argument --hold: 'inf': must be a finite number of seconds >= 0"),
])
def test_bad_flag_values_exit_2_naming_the_flag_and_write_nothing(tmp_path, args, message):
    proc = cli(*[a.format(tmp=tmp_path) for a in args])
    assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", [["collect", "--observations", "1", "--out"], ["train", "--out"]])
def test_an_output_directory_that_is_a_file_is_named_and_left_alone(tmp_path, command):
    target = tmp_path / "notes.txt"
    target.write_text("mine\n")
    proc = cli(*command, target)
    assert proc.returncode == 2 and f"directory {target}: exists and is not a directory" in proc.stderr, proc.stderr
    assert target.read_text() == "mine\n" and list(tmp_path.iterdir()) == [target]


def test_a_collection_config_with_a_negative_seed_is_refused_before_anything_is_written(tmp_path):
    config = tmp_path / "c.yaml"
    config.write_text("seed: -1\n")
    proc = cli("collect", "--config", config, "--out", tmp_path / "ds")
    assert proc.returncode == 2 and "collect.seed=-1: must be an integer >= 0" in proc.stderr, proc.stderr
    assert not (tmp_path / "ds").exists()


def _laughs() -> str:
    """A billion laughs in YAML flow style: nine anchors, each a list of nine of the one before
    (9^9 strings once expanded), as one flow list whose last item is the bomb itself (&i)."""
    items = ['&a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    items += [f"&{c} [" + ", ".join([f"*{p}"] * 9) + "]" for p, c in zip("abcdefgh", "bcdefghi")]
    return "[" + ", ".join(items) + "]"


def _cli_bounded(*args, cwd):
    """The CLI with its address space capped (4 GiB): an input that expands fails, not the machine."""
    import resource

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))

    return subprocess.run([sys.executable, "-m", "eqv_planner.apps.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=300, preexec_fn=cap)


@pytest.mark.parametrize("name, text, command, field", [
    ("s.yaml", "s:\n  object: {family: microwave}\n  lol: " + _laughs() + "\n", ["run"],
     "scenario 's': lol: unknown field"),
    ("s.yaml", "s:\n  object: {family: microwave}\n  task: {mode: goal, goal: " + _laughs() + "}\n", ["run"], "goal"),
    ("s.yaml", "s: " + _laughs() + "\n", ["run"], "scenario 's': expected a mapping of Scenario fields, got list"),
    ("s.yaml", "s:\n  object: {family: microwave}\n  pose: {translation: " + _laughs() + "}\n", ["run"],
     "scenario 's': pose.translation=[['lol', "),
    ("s.yaml", "s:\n  object: {family: microwave}\n  initial_state: {q: {hinge: " + _laughs() + "}}\n", ["run"],
     "scenario 's': initial_state.q.hinge=[['lol', "),
    ("c.yaml", "lol: " + _laughs() + "\n", ["collect", "--out", "ds", "--config"], "collect.lol: unknown field"),
    ("c.yaml", "seed: " + _laughs() + "\n", ["collect", "--out", "ds", "--config"], "seed"),
    ("t.yaml", "steps: " + _laughs() + "\n", ["train", "--out", "run", "--config"], "t.yaml"),
])
def test_a_yaml_bomb_is_a_clear_error(tmp_path, name, text, command, field):
    (tmp_path / name).write_text(text)
    proc = _cli_bounded(*command, name, cwd=tmp_path)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert proc.stderr.startswith(f"eqv-planner: error: {name}: ") and field in proc.stderr, proc.stderr[:2000]
    assert len(proc.stderr) < 2000  # the message shows none of the expansion
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]  # refused before anything was written
