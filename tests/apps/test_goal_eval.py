"""`eqv-planner evaluate --goals`: task completion of goal runs, in the single-shot table's shape,
tabulated by `report`."""

import json
from pathlib import Path

import numpy as np
import pytest

from eqv_planner.apps.cli import main
from eqv_planner.apps.goal_eval import goal_state
from eqv_planner.apps.goals import goal_reached
from eqv_planner.evaluation.episodes import GOAL_TASKS
from eqv_planner.sim.objects import ObjectSpec, build_object

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "models/eqvafford_pushpull_z/checkpoint.pt"
FIGURES = {"episodes", "successes", "rate", "ci95", "median_steps", "median_sim_time", "median_wall_time",
           "failures"}


def test_goal_runs_through_the_cli_write_the_goals_map_and_report_tabulates_it(tmp_path, capsys):
    out = tmp_path / "goals.json"
    assert main(["evaluate", "--goals", "--checkpoint", str(SHIPPED), "--episodes", "2", "--tasks", "open drawer",
                 "--max-steps", "2", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "goal runs: within 2 steps, follow-through on, fixed camera, memory off" in printed
    saved = json.loads(out.read_text())
    assert saved["success"] == {} and list(saved["goals"]) == ["open drawer"]
    g = saved["goals"]["open drawer"]
    assert set(g) == FIGURES and g["episodes"] == 2
    assert g["successes"] + sum(g["failures"].values()) == 2  # every run is a success or has a reason
    assert (g["median_steps"] is None) == (g["successes"] == 0)
    if g["successes"]:
        assert 1 <= g["median_steps"] <= 2 and g["median_sim_time"] > 0
    assert saved["goal_runs"] == {"max_steps": 2, "follow_through": True, "camera": "fixed", "memory": False}
    assert main(["report", str(out), "--out", str(tmp_path / "r")]) == 0
    md = (tmp_path / "r.md").read_text()
    assert "## Goal task completion" in md
    assert f"| open drawer | – / – | – / – | {100 * g['rate']:.1f} / – | – / – |" in md
    assert "eqvafford/z/train_cats/goals" in json.loads((tmp_path / "r.json").read_text())


@pytest.mark.parametrize("args,message", [
    (["--max-steps", "3"], "--max-steps: apply to goal runs only"),
    (["--goals", "--tasks", "pull door"], r"evaluate.tasks=\['pull door'\]: expected distinct names from"),
    (["--goals", "--protocol", "paper"], "evaluate.goals: goal runs run as the planner does"),
    (["--goals", "--max-steps", "0"], "--max-steps=0: must be >= 1"),
])
def test_bad_goal_evaluations_exit_2_naming_the_flag(args, message, capsys):
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", *args]) == 2
    assert __import__("re").search(message, capsys.readouterr().err)


def test_goal_episodes_start_closed_or_open_as_the_goal_asks():
    model = build_object(spec=ObjectSpec(family="storage_cabinet", seed=3))
    rng = np.random.default_rng(0)
    opened = goal_state(model=model, goal="close_door", rng=rng)
    closed = goal_state(model=model, goal="open_door", rng=rng)
    shares = {}
    for p in model.movable_parts:
        assert closed[p.joint_name] == p.closed
        shares[p.link_name] = p.opened_by(opened[p.joint_name]) / (p.upper - p.lower)
    doors = [p.link_name for p in model.movable_parts if p.kind == "door"]
    assert len(doors) >= 2  # so the test can tell one opened door from all of them
    (opened_door,) = [name for name, share in shares.items() if share > 0]
    assert opened_door in doors and 0.3 <= shares[opened_door] <= 0.9
    with pytest.raises(ValueError, match="has no door to close"):
        goal_state(model=build_object(spec=ObjectSpec(family="storage_cabinet", seed=2)), goal="close_door", rng=rng)
    assert set(GOAL_TASKS.values()) <= {"open_drawer", "open_door", "close_drawer", "close_door",
                                        "fully_open_drawer", "fully_open_door"}


def test_fully_open_is_a_share_of_each_parts_range():
    model = build_object(spec=ObjectSpec(family="drawer_chest", seed=0, params={"rows": 1, "cols": 1}))
    (drawer,) = model.movable_parts
    q0 = {drawer.joint_name: drawer.closed}
    at = lambda share: {drawer.joint_name: drawer.at_opening(share * (drawer.upper - drawer.lower))}  # noqa: E731
    assert goal_reached(goal="fully_open_drawer", amount=0.9, model=model, q=at(0.9), q0=q0, outcome=None)
    assert not goal_reached(goal="fully_open_drawer", amount=0.9, model=model, q=at(0.85), q0=q0, outcome=None)
    assert goal_reached(goal="fully_open_drawer", amount=0.5, model=model, q=at(0.6), q0=q0, outcome=None)
