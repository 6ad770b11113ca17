"""Goal semantics on parts of every size: a part smaller than a goal's default amount takes a share
of its range; a task's own amount is taken as given, and refused where no part can reach it."""

import textwrap

import pytest
from cabinet_models import cabinet_mjcf

from eqv_planner.apps.goals import GOALS, SMALL_PART_CLOSE, SMALL_PART_OPEN, goal_reached, goal_threshold
from eqv_planner.apps.pipeline import run
from eqv_planner.apps.scenario import ScenarioError, load_scenario
from eqv_planner.sim.objects import ObjectSpec, build_object, load_object_file


@pytest.fixture(scope="module")
def small_door(tmp_path_factory):
    """A model file's door that turns 0.4 rad (23°), less than open_door's default 30°."""
    path = cabinet_mjcf(tmp_path_factory.mktemp("goals") / "small.xml", hinge_range=(-0.4, 0.0))
    model = load_object_file(path=path)
    (door,) = [p for p in model.movable_parts if p.kind == "door"]
    assert door.upper - door.lower == pytest.approx(0.4, abs=1e-9)
    return path, model, door


def _at(door, opened: float) -> dict:
    return {door.joint_name: door.at_opening(opened)}


def test_a_door_smaller_than_the_default_opens_to_a_share_of_its_range(small_door):
    _, model, door = small_door
    q0 = _at(door, 0.0)
    need = SMALL_PART_OPEN * 0.4
    assert goal_threshold(goal="open_door", amount=0.0, part=door) == pytest.approx(need, rel=1e-9)
    assert goal_reached(goal="open_door", amount=0.0, model=model, q=_at(door, need + 1e-3), q0=q0, outcome=None)
    assert not goal_reached(goal="open_door", amount=0.0, model=model, q=_at(door, need - 1e-3), q0=q0,
                            outcome=None)
    # Closing it "within 5°" would hold at 3° open: it is asked within a tenth of its range.
    shut = SMALL_PART_CLOSE * 0.4
    assert shut < GOALS["close_door"][2]
    opened = _at(door, 0.3)
    assert not goal_reached(goal="close_door", amount=0.0, model=model, q=_at(door, shut + 1e-3), q0=opened,
                            outcome=None)
    assert goal_reached(goal="close_door", amount=0.0, model=model, q=_at(door, shut - 1e-3), q0=opened, outcome=None)
    # A task's own amount is taken as given.
    assert goal_threshold(goal="open_door", amount=0.1, part=door) == 0.1
    assert goal_threshold(goal="fully_open_door", amount=0.5, part=door) == pytest.approx(0.2, rel=1e-9)


def test_parts_as_large_as_the_benchmarks_keep_the_goals_defaults(tmp_path):
    """The benchmark's doors and drawers (none of its 2,238 is small) and a door just too large to
    be small, 0.6 rad, whose tenth of its range (0.06 rad) would ask more of a close goal than 5°."""
    parts = [*build_object(spec=ObjectSpec(family="microwave", seed=0)).movable_parts,
             *build_object(spec=ObjectSpec(family="drawer_chest", seed=0)).movable_parts,
             *load_object_file(path=cabinet_mjcf(tmp_path / "c.xml", hinge_range=(-0.6, 0.0))).movable_parts]
    assert {p.kind for p in parts} == {"door", "drawer"}
    for part in parts:
        for goal in (f"open_{part.kind}", f"close_{part.kind}"):
            assert goal_threshold(goal=goal, amount=0.0, part=part) == GOALS[goal][2], (part.link_name, goal)


@pytest.mark.parametrize("goal,amount,error", [
    ("open_door", 0.6, r"task.amount=0.6: open_door asks a door open by 0.6 rad and the doors of .* open 0.4 rad at "
                       r"most; allowed \(0, 0.4\]"),
    ("close_door", 0.4, r"task.amount=0.4: close_door asks a door within 0.4 rad of closed and the doors of .* open "
                        r"0.4 rad at most, so it holds from any start; allowed \(0, 0.4\)"),
    ("open_drawer", 0.0, r"task.goal='open_drawer': .* has no drawer; its movable parts are \['door'\]")])
def test_a_goal_that_is_no_task_on_the_object_is_refused_naming_the_field(small_door, tmp_path, goal, amount, error):
    path, _, _ = small_door
    scenario = tmp_path / "s.yaml"
    scenario.write_text(textwrap.dedent(f"""
    s:
      object: {{file: {path}}}
      task: {{mode: goal, goal: {goal}, amount: {amount}}}
    """))
    with pytest.raises(ScenarioError, match=error):
        run(scenario=load_scenario(filename=scenario)[1])
