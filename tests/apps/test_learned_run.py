"""Learned scenario runs with the shipped checkpoint: observe -> decide -> plan -> execute."""

import textwrap

import numpy as np
import pytest

from eqv_planner.apps.pipeline import run
from eqv_planner.apps.scenario import ScenarioError, load_scenario

BASE = """
s:
  object: {family: drawer_chest, seed: 0, params: {rows: 1, cols: 1, handle: bar_h}}
  pose: {translation: %s, rotation: !Rpy {deg: %s}}
  initial_state: {mode: closed}
  task: {mode: %s, goal: open_drawer, primitive: pulling, max_steps: 2, top_points: 4, proposals: 25}
  seed: 5
"""


def _untimed(x):
    """x without wall-clock fields (timings differ run to run; everything else must not)."""
    if isinstance(x, dict):
        return {k: _untimed(v) for k, v in x.items() if "time" not in k and k != "timings"}
    if isinstance(x, list):
        return [_untimed(v) for v in x]
    return x


def _scenario(tmp_path, *, translation="[0.3, 0.1, 0.0]", rpy="[0, 0, 30]", mode="goal"):
    path = tmp_path / "s.yaml"
    path.write_text(textwrap.dedent(BASE % (translation, rpy, mode)))
    return load_scenario(filename=path)[1]


def test_learned_run_reports_every_step_and_is_deterministic(tmp_path):
    a = run(scenario=_scenario(tmp_path))
    b = run(scenario=_scenario(tmp_path))
    assert a.steps and 1 <= len(a.steps) <= 2
    for step in a.steps:
        assert {"observe", "infer", "plan"} <= set(step.timings)
        assert step.observation.n_points == 2048
        assert len(step.top_actions) == 5 and step.plan.status in ("ok", "no_feasible_proposal")
        assert [r.score for r in step.top_actions] == sorted((r.score for r in step.top_actions), reverse=True)
    # same seed, same run (timings aside)
    assert _untimed([s.to_dict() for s in a.steps]) == _untimed([s.to_dict() for s in b.steps])
    assert a.status in ("success", "failure", "no_feasible_proposal")


def test_the_run_json_holds_each_step_as_it_ran(tmp_path):
    """RunResult.to_dict (what the CLI writes) holds every stage that ran, with the typed values."""
    r = run(scenario=_scenario(tmp_path))
    d = r.to_dict()
    assert [s["step"] for s in d["steps"]] == list(range(len(r.steps)))
    for step, s in zip(r.steps, d["steps"]):
        assert s["status"] == step.status and s["timings"] == step.timings
        assert s["observation"] == {"n_points": 2048, "X_WC": step.observation.X_WC.tolist()}
        assert s["top_actions"] == [{"score": t.score, "affordance": t.affordance, "p_W": t.action.p_W.tolist()}
                                    for t in step.top_actions]
        assert s["plan"]["status"] == step.plan.status and len(s["plan"]["rejected"]) == len(step.plan.rejected)
        assert s["plan"]["action"] == (None if step.plan.action is None else {
            "p_W": step.plan.action.p_W.tolist(), "R_WG": step.plan.action.R_WG.tolist(), "primitive": "pulling"})
        assert "kind_prior_applied" not in s  # no prior in this task
        executed = step.status == "executed"
        assert executed == (step.outcome is not None) == ("outcome" in s) == ("q_after" in s)
        if executed:
            assert s["outcome"] == step.outcome.to_dict() and s["q_after"] == step.q_after
    last = [s for s in r.steps if s.outcome is not None]
    if last:
        assert d["outcome"] == last[-1].outcome.to_dict()
        assert d["action"]["p_W"] == last[-1].plan.action.p_W.tolist()


def test_a_rotated_scenario_gives_the_rotated_plan(tmp_path):
    """Same scene in two poses related by g (SO(3)): the camera is drawn in the object frame, so
    the learned decision moves with the object."""

    A = run(scenario=_scenario(tmp_path, mode="primitive"))
    B = run(scenario=_scenario(tmp_path, translation="[-0.5, 0.8, 1.1]", rpy="[70, -40, 155]", mode="primitive"))
    X_A, X_B = np.array(A.X_WO), np.array(B.X_WO)
    g = X_B @ np.linalg.inv(X_A)
    pa, pb = A.steps[0].top_actions, B.steps[0].top_actions
    for x, y in zip(pa, pb):
        np.testing.assert_allclose(g[:3, :3] @ x.action.p_W + g[:3, 3], y.action.p_W, atol=1e-5)
        assert abs(x.score - y.score) < 1e-3
    assert A.steps[0].plan.status == B.steps[0].plan.status
    if A.steps[0].plan.action is not None:
        Ra, Rb = A.steps[0].plan.action.R_WG, B.steps[0].plan.action.R_WG
        # float32 scores of nearby proposals can tie to 1e-6 and swap ranks, so the chosen one may
        # be a neighbour: same score to 1e-3, rotation within 3°.
        angle = np.arccos(np.clip((np.trace((g[:3, :3] @ Ra).T @ Rb) - 1) / 2, -1, 1))
        assert np.rad2deg(angle) < 3.0, np.rad2deg(angle)
        assert abs(A.steps[0].plan.score - B.steps[0].plan.score) < 1e-3
        assert A.success == B.success


def test_bad_learned_scenarios(tmp_path):
    path = tmp_path / "bad.yaml"
    for body, message in [
        ("task: {mode: dream}", "task.mode='dream'"),
        ("task: {mode: goal, goal: fly}", "task.goal='fly'"),
        ("task: {mode: primitive}\n  checkpoint: nope.pt", "checkpoint="),
        ("task: {mode: primitive, proposals: 0}", "task.proposals=0"),
        ("task: {mode: goal, goal: open_door, kind_prior: {power: -1}}",
         r"task.kind_prior.power=-1.0: must be a finite number > 0"),
        ("task: {mode: goal, goal: open_door, kind_prior: {power: 0}}", r"task.kind_prior.power=0.0: must be"),
        ("task: {mode: primitive, kind_prior: {power: 0.25}}", "task.kind_prior=.*: needs a goal's part kind"),
        ("task: {mode: goal, goal: any, kind_prior: {}}", "task.goal='any'"),
        ("task: {mode: goal, goal: open_door, kind_prior: {min_points: -3}}",
         "task.kind_prior.min_points=-3: must be an integer >= 0"),
        ("task: {mode: goal, goal: open_door, kind_prior: {handle_power: -1}}",
         "task.kind_prior.handle_power=-1.0: must be a finite number >= 0"),
        ("task: {mode: goal, goal: close_door, kind_prior: {handle_power: 0.5}}",
         "task.kind_prior.handle_power=0.5: for a pulling goal only .*got task.goal='close_door'"),
        ("task: {mode: goal, goal: open_door, kind_prior: {power: 0.5, gate: 3}}", r"task.kind_prior.gate: unknown field; allowed \['handle_power', 'min_points', 'power'\]"),
        # The flat form names the nested one, with the values given.
        ("task: {mode: goal, goal: open_door, kind_prior: 0.25}",
         r"task.kind_prior=0.25: the part-kind prior is one object, task.kind_prior; write "
         r"task: {kind_prior: {power: 0.25}}"),
        ("task: {mode: goal, goal: open_door, kind_prior: 0.125, kind_prior_min_points: 50, handle_prior: 1.0}",
         r"task.kind_prior=0.125, task.kind_prior_min_points=50, task.handle_prior=1.0: .* write "
         r"task: {kind_prior: {power: 0.125, min_points: 50, handle_power: 1.0}}"),
        ("task: {mode: goal, goal: open_door, handle_prior: 0.5}",
         r"task.handle_prior=0.5: .* write task: {kind_prior: {power: 0.125, handle_power: 0.5}}"),
        ("task: {mode: goal, goal: open_door, kind_prior: 0}", "task.kind_prior=0: .* leave it out for no prior"),
    ]:
        path.write_text(f"s:\n  object: {{family: safe}}\n  {body}\n")
        with pytest.raises(ScenarioError, match=message.replace("(", r"\(").replace("{", r"\{")):
            load_scenario(filename=path)


def test_the_scenario_prior_reaches_the_policy_as_one_object_with_the_goals_part_kind():
    from eqv_planner.learning.part_kind import KindPrior

    root = __import__("pathlib").Path(__file__).resolve().parents[2] / "scenarios/learned"
    _, door = load_scenario(filename=root / "open_door.yaml", name="train_so3_handle_prior")
    assert door.task.part_kind_prior() == KindPrior(part_kind="door", power=0.125, min_points=50, handle_power=1.0)
    _, closing = load_scenario(filename=root / "close_door.yaml", name="train_so3_kind_prior")
    assert closing.task.part_kind_prior() == KindPrior(part_kind="door", power=0.125, min_points=50)
    _, plain = load_scenario(filename=root / "open_door.yaml", name="train_so3")
    assert plain.task.kind_prior is None and plain.task.part_kind_prior() is None


@pytest.mark.parametrize("path", sorted((__import__("pathlib").Path(__file__).resolve().parents[2]
                                         / "scenarios/learned").glob("*.yaml")), ids=lambda p: p.stem)
def test_learned_example_scenarios_run_through_the_cli(path, tmp_path):
    """Every scenario of each example file loads; the file's first one runs through the CLI (the
    planning-integration suite runs the goals at length; test_cli runs whole files)."""
    import subprocess
    import sys

    from eqv_planner.apps.scenario import scenario_names

    names = scenario_names(filename=path)
    for name in names:
        assert load_scenario(filename=path, name=name)[1].task.mode == "goal"
    out = tmp_path / "r.json"
    proc = subprocess.run([sys.executable, "-m", "eqv_planner.apps.cli", "run", str(path), "--scenario", names[0],
                           "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    r = __import__("json").loads(out.read_text())
    assert isinstance(r["success"], bool) and r["scenario"] == names[0]
    assert r["steps"] and r["status"] in ("success", "failure", "no_feasible_proposal", "object_not_in_view")
    assert f"{names[0]} step 0:" in proc.stdout


def test_the_readme_main_job_reaches_its_goal(tmp_path):
    """scenarios/learned/open_drawer_so3.yaml (the README's main command), with the shipped
    checkpoint, opens the drawer by 15 cm within the 8 steps it allows."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "scenarios/learned/open_drawer_so3.yaml"
    result = run(scenario=load_scenario(filename=path)[1], name="so3")
    assert result.success and result.status == "success"
    assert result.steps[-1].status == "executed" and max(result.steps[-1].q_after.values()) >= 0.15


PRIOR_HEAD = __import__("pathlib").Path(__file__).resolve().parents[2] / \
    "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"


def _prior_run(tmp_path, translation, rpy, task_fields):
    """BASE's open_drawer goal, one step, posed as given, with `task_fields` (YAML) added."""
    path = tmp_path / "p.yaml"
    path.write_text(textwrap.dedent(BASE % (translation, rpy, "goal")).replace(
        "max_steps: 2", f"max_steps: 1, {task_fields}"))
    return run(scenario=load_scenario(filename=path)[1])


def _assert_top_actions_move_with_the_object(A, B):
    g = np.array(B.X_WO) @ np.linalg.inv(np.array(A.X_WO))
    for x, y in zip(A.steps[0].top_actions, B.steps[0].top_actions):
        np.testing.assert_allclose(g[:3, :3] @ x.action.p_W + g[:3, 3], y.action.p_W, atol=1e-5)
        assert abs(x.affordance - y.affordance) < 1e-3


@pytest.mark.skipif(not PRIOR_HEAD.is_file(), reason="no shipped part-kind head")
def test_a_kind_prior_run_ranks_by_the_weighted_map_and_moves_with_the_object(tmp_path):
    """task.kind_prior: the shipped head's checkpoint by default; its top actions are ranked by the
    map x P(drawer)^power and move with the object (the head is invariant)."""
    def prior_run(translation, rpy, power, min_points=0):
        return _prior_run(tmp_path, translation, rpy, f"kind_prior: {{power: {power}, min_points: {min_points}}}")

    A = prior_run("[0.3, 0.1, 0.0]", "[0, 0, 30]", 0.25)
    B = prior_run("[-0.5, 0.8, 1.1]", "[70, -40, 155]", 0.25)
    _assert_top_actions_move_with_the_object(A, B)
    # The recorded affordance is the weighted one: a stronger prior changes it.
    C = prior_run("[0.3, 0.1, 0.0]", "[0, 0, 30]", 4.0)
    assert A.steps[0].top_actions[0].affordance != C.steps[0].top_actions[0].affordance
    assert A.steps[0].kind_prior_applied is True
    # Gated off (no cloud of 2048 points has 10**6 of a kind), the same power leaves the map alone.
    D = prior_run("[0.3, 0.1, 0.0]", "[0, 0, 30]", 4.0, min_points=10 ** 6)
    assert D.steps[0].kind_prior_applied is False
    assert D.steps[0].top_actions[0].affordance != C.steps[0].top_actions[0].affordance
    path = tmp_path / "nohead.yaml"
    path.write_text(textwrap.dedent(BASE % ("[0, 0, 0]", "[0, 0, 0]", "goal")).replace(
        "max_steps: 2", "max_steps: 1, kind_prior: {power: 0.25}") + "  checkpoint: %s\n" % (
        PRIOR_HEAD.parent.parent / "eqvafford_pushpull_z/checkpoint.pt"))
    with pytest.raises(ValueError, match=r"task.kind_prior.power=0.25: this 'eqvafford' checkpoint \(.*\) has no part-kind head"):
        run(scenario=load_scenario(filename=path)[1])


@pytest.mark.skipif(not PRIOR_HEAD.is_file(), reason="no shipped part-kind head")
def test_a_handle_prior_run_ranks_by_p_handle_too_and_moves_with_the_object(tmp_path):
    """task.kind_prior.handle_power on a pulling goal: the shipped head's P(handle) weights the map
    as well, and the top actions still move with the object."""
    def prior_run(translation, rpy, handle):
        return _prior_run(tmp_path, translation, rpy,
                          f"kind_prior: {{power: 0.125, min_points: 50, handle_power: {handle}}}")

    A = prior_run("[0.3, 0.1, 0.0]", "[0, 0, 30]", 1.0)
    B = prior_run("[-0.5, 0.8, 1.1]", "[70, -40, 155]", 1.0)
    _assert_top_actions_move_with_the_object(A, B)
    # Without the handle's factor (0: off) the recorded map is another one.
    C = prior_run("[0.3, 0.1, 0.0]", "[0, 0, 30]", 0.0)
    assert A.steps[0].top_actions[0].affordance != C.steps[0].top_actions[0].affordance


def test_a_goal_run_does_not_repeat_a_failed_try(tmp_path):
    """A door the policy fails to open: without memory (task.memory: null, the default) a later
    step pulls where an earlier one failed (it moved the door the wrong way), the same point and
    approach again; with it no step chooses an action next to a failed try, and the steps that
    passed some over say how many."""
    from eqv_planner.apps.goals import moved_its_part
    from eqv_planner.decide.memory import FailedTries, MemoryConfig
    from eqv_planner.sim.objects import ObjectSpec, build_object
    from eqv_planner.sim.rollout import RolloutConfig

    model = build_object(spec=ObjectSpec(family="microwave", seed=0, params={"handle": "bar_v"}))

    def repeats(result) -> int:
        tries = [(s.plan.action, moved_its_part(s.outcome, goal="open_door", rollout=RolloutConfig(),
                                                   model=model))
                 for s in result.steps if s.outcome]
        count = 0
        for i, (action, _) in enumerate(tries):
            failed = FailedTries(MemoryConfig())
            for earlier, moved in tries[:i]:
                if not moved:
                    failed.add(earlier)
            count += failed.near(action)
        return count

    results = {}
    for memory in ("null", "{}"):
        path = tmp_path / f"m{len(results)}.yaml"
        path.write_text(textwrap.dedent(f"""
            s:
              object: {{family: microwave, seed: 0, params: {{handle: bar_v}}}}
              pose: {{translation: [0.2, -0.3, 0.4], rotation: !Rpy {{deg: [0, 0, 45]}}}}
              initial_state: {{mode: closed}}
              task: {{mode: goal, goal: open_door, max_steps: 4, top_points: 4, proposals: 25, memory: {memory}}}
              seed: 4
            """))
        results[memory] = run(scenario=load_scenario(filename=path)[1], name="s")
    assert repeats(results["null"]) >= 1 and all(s.avoided == 0 for s in results["null"].steps)
    assert repeats(results["{}"]) == 0 and any(s.avoided > 0 for s in results["{}"].steps)
    assert [s.to_dict()["avoided"] for s in results["{}"].steps if s.plan] == [s.avoided for s in results["{}"].steps
                                                                              if s.plan]
