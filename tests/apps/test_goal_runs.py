"""Goal runs that finish the job: follow-through strokes, the camera they keep, what they remember."""

import textwrap

import numpy as np
import pytest

from eqv_planner.apps.goals import moved_its_part
from eqv_planner.apps.pipeline import run
from eqv_planner.apps.scenario import ScenarioError, load_scenario
from eqv_planner.sim.objects import ObjectSpec, build_object
from eqv_planner.sim.rollout import Outcome, RolloutConfig

DRAWER = """
s:
  object: {family: drawer_chest, seed: 0, params: {rows: 1, cols: 1, handle: bar_h}}
  pose: {translation: [0.2, -0.3, 0.4], rotation: !Rpy {deg: [0, 0, 30]}}
  initial_state: {mode: closed}
  task: {mode: goal, goal: open_drawer, max_steps: %d, top_points: 4, proposals: 25%s}
  seed: 0
"""


def _run(tmp_path, *, max_steps=6, extra=""):
    path = tmp_path / "s.yaml"
    path.write_text(textwrap.dedent(DRAWER % (max_steps, extra)))
    return run(scenario=load_scenario(filename=path)[1], name="s")


def test_a_goal_run_follows_through_to_the_goal_in_one_stroke(tmp_path):
    result = _run(tmp_path)
    assert result.success and len(result.steps) == 1, [s.summary("s") for s in result.steps]
    ft = result.steps[0].outcome.follow_through
    assert ft.stop == "goal_reached" and ft.dq_stroke < 0.06 < 0.15 <= result.steps[0].outcome.dq
    assert result.to_dict()["steps"][0]["outcome"]["follow_through"]["stop"] == "goal_reached"


def test_without_follow_through_each_step_is_one_stroke_and_the_camera_stays(tmp_path):
    result = _run(tmp_path, max_steps=2, extra=", follow_through: null")
    executed = [s for s in result.steps if s.outcome is not None]
    assert len(result.steps) == 2 and executed and not result.success
    assert all(s.outcome.follow_through is None and abs(s.outcome.dq) < 0.06 for s in executed)
    # task.camera fixed (the default): the second step sees the object from the first one's camera.
    first, second = (s.observation for s in result.steps)
    assert second.X_OC is first.X_OC
    np.testing.assert_allclose(second.X_WC, first.X_WC, rtol=0, atol=1e-12)  # X_WO X_OC, recomposed


def test_a_per_step_camera_is_drawn_anew(tmp_path):
    result = _run(tmp_path, max_steps=2, extra=", follow_through: null, camera: per_step")
    X = [s.observation.X_WC for s in result.steps]
    assert len(X) == 2 and np.abs(X[0] - X[1]).max() > 0.05


@pytest.mark.parametrize("extra,message", [
    (", camera: head", r"task.camera='head': allowed \['fixed', 'per_step'\]"),
    (", follow_through: {segment: 0}", r"follow_through.segment=0.0: must be a number in \(0.002, 0.1\] m"),
    (", follow_through: {lost_segments: 0}", r"follow_through.lost_segments=0: must be an integer in \[1, 20\]"),
    (", follow_through: {reach: 1}", r"task.follow_through.reach: unknown field"),
])
def test_bad_goal_settings_name_the_field(tmp_path, extra, message):
    path = tmp_path / "bad.yaml"
    path.write_text(textwrap.dedent(DRAWER % (2, extra)))
    with pytest.raises(ScenarioError, match=message):
        load_scenario(filename=path)


def _outcome(**fields) -> Outcome:
    base = dict(valid=True, reason="ok", success=False, primitive="pulling", target_part_id=1, target_link="door_1",
                target_joint="door_1_joint", target_kind="door", distance_to_surface=0.0, dq=0.0, dq_all={},
                motion_cos=None, point_displacement_W=[0.0, 0.0, 0.0], contacts=None, sim_time=1.0, wall_time=0.1)
    return Outcome(**{**base, **fields})


def test_a_try_that_moved_its_part_the_wrong_way_is_a_failed_try():
    model = build_object(spec=ObjectSpec(family="microwave", seed=0, params={"handle": "bar_v"}))
    rollout = RolloutConfig()
    (door,) = model.movable_parts
    opens = door.opening * 0.03
    assert moved_its_part(_outcome(dq=opens), goal="open_door", rollout=rollout, model=model)
    assert not moved_its_part(_outcome(dq=-opens), goal="open_door", rollout=rollout, model=model)
    assert moved_its_part(_outcome(dq=-opens), goal="close_door", rollout=rollout, model=model)
    assert not moved_its_part(_outcome(dq=opens / 100), goal="open_door", rollout=rollout, model=model)
    assert not moved_its_part(_outcome(dq=opens, target_kind="drawer"), goal="open_door", rollout=rollout, model=model)
    assert not moved_its_part(_outcome(dq=opens, valid=False), goal="open_door", rollout=rollout, model=model)


def test_a_follow_through_goes_the_goals_way_only():
    from eqv_planner.apps.goals import goes_its_way

    model = build_object(spec=ObjectSpec(family="storage_cabinet", seed=3))
    door = model.movable_parts[0]
    opens = door.opening * 0.1
    assert goes_its_way(door, opens, goal="open_door") and goes_its_way(door, opens, goal="fully_open_door")
    assert not goes_its_way(door, -opens, goal="open_door")
    assert goes_its_way(door, -opens, goal="close_door") and not goes_its_way(door, opens, goal="close_door")
    assert not goes_its_way(door, opens, goal="open_drawer")


def test_a_goal_run_decides_again_after_a_step_with_no_feasible_action(tmp_path, monkeypatch):
    """A step whose ranked actions are all infeasible ends a primitive run; a goal run looks and
    decides again (new proposals), and the step is one of its max_steps."""
    from eqv_planner.apps import pipeline
    from eqv_planner.decide.planner import PlanResult

    real, calls = pipeline.plan, []

    def first_infeasible(**kw):
        calls.append(1)
        return PlanResult(status="no_feasible_proposal") if len(calls) == 1 else real(**kw)

    monkeypatch.setattr(pipeline, "plan", first_infeasible)
    result = _run(tmp_path)
    assert result.steps[0].status == "no_feasible_proposal" and result.steps[0].outcome is None
    assert len(result.steps) >= 2 and result.steps[1].status == "executed"
    assert result.success  # the drawer opens on the next step, as it does on the first without the patch
