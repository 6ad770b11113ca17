"""`eqv-planner evaluate` and `report` in process: the flags fill EvalConfig (recorded by
task_success_calls), bad input exits with 2 and a message naming the field or flag."""

import dataclasses
import json
from pathlib import Path

import pytest

from eqv_planner.apps.cli import main
from eqv_planner.decide.clearance import ClearanceConfig
from eqv_planner.evaluation.protocol import EvalConfig
from eqv_planner.sim.scene import PhysicsConfig

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "models/eqvafford_pushpull_z/checkpoint.pt"


def test_clearance_through_the_cli_reaches_the_episodes_and_is_recorded(tmp_path, task_success_calls):
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--clearance",
                 "--out", str(tmp_path / "checked.json")]) == 0
    assert [kw["config"].clearance for kw in task_success_calls] == [ClearanceConfig()] * 4
    saved = json.loads((tmp_path / "checked.json").read_text())
    assert saved["clearance"] == dataclasses.asdict(ClearanceConfig())
    assert sum(sum(s["outcomes"].values()) for s in saved["success"].values()) == 4


def test_the_hidden_space_flags_need_clearance_and_are_recorded(tmp_path, task_success_calls, capsys):
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--clearance", "--hidden-limit", "0.5",
                 "--hidden-tolerance", "0.02", "--out", str(tmp_path / "hidden.json")]) == 0
    assert [kw["config"].clearance for kw in task_success_calls] == \
        [ClearanceConfig(hidden_limit=0.5, hidden_tolerance=0.02)] * 4
    saved = json.loads((tmp_path / "hidden.json").read_text())
    assert saved["clearance"]["hidden_limit"] == 0.5 and saved["clearance"]["hidden_tolerance"] == 0.02
    task_success_calls.clear()
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--clearance", "--hidden-limit", "off",
                 "--out", str(tmp_path / "cloud.json")]) == 0
    assert [kw["config"].clearance for kw in task_success_calls] == [ClearanceConfig(hidden_limit=None)] * 4
    for args, message in ((["--hidden-limit", "0.5"], "--hidden-limit 0.5: needs --clearance"),
                          (["--clearance", "--hidden-limit", "off", "--hidden-tolerance", "0.02"],
                           "--hidden-tolerance 0.02: the hidden-space check is off"),
                          (["--clearance", "--hidden-limit", "x"], "--hidden-limit x: expected a fraction"),
                          (["--clearance", "--hidden-limit", "1.5"], "clearance.hidden_limit=1.5: must be a fraction")):
        assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", *args]) == 2
        assert message in capsys.readouterr().err


def test_a_task_subset_through_the_cli(tmp_path, task_success_calls, capsys):
    """--tasks evaluates those tasks alone, and report leaves the others' cells empty."""
    out = tmp_path / "pulls.json"
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--clearance",
                 "--tasks", "pull door, pull drawer", "--out", str(out)]) == 0
    assert [(kw["task"], kw["config"].clearance) for kw in task_success_calls] == \
        [(t, ClearanceConfig()) for t in ("pull door", "pull drawer")]
    saved = json.loads(out.read_text())
    assert list(saved["success"]) == ["pull door", "pull drawer"] and "grasp_margin" not in saved["clearance"]
    assert main(["report", str(out), "--out", str(tmp_path / "R")]) == 0
    checked = (tmp_path / "R.md").read_text().split("## Task success rate, proposals checked")[1].split("##")[0]
    eqv_z = {row.split(" | ")[0][2:]: row.split(" | ")[3] for row in checked.splitlines() if row.startswith("| pu")}
    assert eqv_z["push door"] == eqv_z["push drawer"] == "– / –"  # not evaluated
    assert all(eqv_z[t] in ("0.0 / –", "100.0 / –") for t in ("pull door", "pull drawer"))
    for args, message in ((["--tasks", "pull doors"], "evaluate.tasks=['pull doors']: expected distinct names"),
                          (["--tasks", "pull door,pull door"], "expected distinct names"),
                          (["--tasks", "pull door,"], "evaluate.tasks=['pull door', '']: expected distinct names")):
        assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", *args]) == 2
        assert message in capsys.readouterr().err
    # The grasp check is not part of clearance: its flag is gone.
    with pytest.raises(SystemExit):
        main(["evaluate", "--checkpoint", str(SHIPPED), "--clearance", "--grasp-margin", "0.01"])
    assert "unrecognized arguments: --grasp-margin" in capsys.readouterr().err


def test_the_friction_diagnostic_through_the_cli(tmp_path, task_success_calls, capsys):
    """--friction reaches every episode's scene as PhysicsConfig(friction=MU); the result says so,
    report refuses it (it is not the benchmark's physics), and a bad MU is refused naming the field."""
    out = tmp_path / "mu4.json"
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--tasks", "pull drawer",
                 "--friction", "4", "--out", str(out)]) == 0
    assert "friction diagnostic" in capsys.readouterr().out
    assert [(kw["task"], kw["config"].physics) for kw in task_success_calls] == [("pull drawer", PhysicsConfig(friction=4.0))]
    assert json.loads(out.read_text())["friction"] == 4.0
    assert main(["report", str(out), "--out", str(tmp_path / "R")]) == 2
    assert "is a friction diagnostic (evaluate --friction 4.0" in capsys.readouterr().err
    assert not (tmp_path / "R.md").exists()
    for value in ("0", "11", "nan"):
        assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--friction", value]) == 2
        assert f"evaluate.friction={float(value)}: must be a number in [0.05, 10.0]" in capsys.readouterr().err
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "0", "--data", str(tmp_path),
                 "--friction", "4"]) == 2
    assert "evaluate.friction=4.0: changes how episodes execute, and evaluate.episodes=0 runs none" in capsys.readouterr().err
    assert len(task_success_calls) == 1  # refused before any episode


def test_benchmark_v2_executes_every_episode_at_where2acts_friction(tmp_path, task_success_calls, capsys):
    out = tmp_path / "v2.json"
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--tasks", "pull drawer",
                 "--benchmark", "v2", "--out", str(out)]) == 0
    assert "benchmark v2: every gripper and object surface at Coulomb friction 4.0" in capsys.readouterr().out
    assert [kw["config"].physics for kw in task_success_calls] == [PhysicsConfig(friction=4.0)]
    assert json.loads(out.read_text())["benchmark"] == "v2"
    # A diagnostic's friction replaces the benchmark's, and the output says which ran.
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--tasks", "pull drawer",
                 "--benchmark", "v2", "--friction", "1"]) == 0
    printed = capsys.readouterr().out
    assert "friction diagnostic: every gripper and object surface at Coulomb friction 1.0" in printed
    assert "benchmark v2:" not in printed and task_success_calls[-1]["config"].physics == PhysicsConfig(friction=1.0)
    assert EvalConfig(checkpoint="c.pt").physics is None  # v1: the model files' own friction, as before
    assert EvalConfig(checkpoint="c.pt", benchmark="v2", friction=1.0).physics == PhysicsConfig(friction=1.0)
    with pytest.raises(ValueError, match=r"evaluate.benchmark='v3': allowed \['v1', 'v2'\]"):
        EvalConfig(checkpoint="c.pt", benchmark="v3")


def test_bad_input_exits_2_naming_the_field_and_a_programming_error_is_a_traceback(tmp_path, monkeypatch, capsys):
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--setting", "xy"]) == 2
    assert "eqv-planner: error: evaluate.setting='xy': allowed ['z', 'so3']" in capsys.readouterr().err
    assert main(["evaluate", "--checkpoint", str(tmp_path / "none.pt"), "--episodes", "1"]) == 2
    assert "none.pt" in capsys.readouterr().err
    import eqv_planner.evaluation.protocol as protocol

    def broken(**kw):
        return {}["a key the code forgot"]

    monkeypatch.setattr(protocol, "evaluate", broken)
    with pytest.raises(KeyError, match="a key the code forgot"):
        main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1"])
