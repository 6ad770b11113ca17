"""Planning integration: seeded closed-loop goal scenarios with the shipped checkpoint, as users
run them (`task.mode: goal` with the goal runs' defaults: follow-through, a fixed camera) and with
the two shipped extensions that help goal runs: the part-kind prior (task.kind_prior, the shipped
head's chosen {power: 0.125, min_points: 50}) and the memory of failed tries (task.memory {}).
Without them these scenarios reach 12 (the prior alone 13, memory alone 13).

The 16 scenarios: the four goals (open and close, door and drawer), five procedural families
(training and held-out categories) and a model file written for the tests (tests/cabinet_models.py,
facing -y and -x as real files do), upright (z) and rotated in SO(3).

Stated fraction: the learned planner reaches the goal in at least REQUIRED of these with the
shipped models/eqvafford_pushpull_z_part_kind (models/eqvafford_pushpull_z's weights and its
part-kind head). The runs are deterministic and it reaches exactly that many
(REACHED lists them), so this is the measured figure, not a loosened bound. Raise it when a better
checkpoint ships.
"""

import textwrap

import pytest
from cabinet_models import cabinet_mjcf

from eqv_planner.apps.goals import goal_reached
from eqv_planner.apps.pipeline import run
from eqv_planner.apps.scenario import load_scenario, object_spec
from eqv_planner.sim.objects import build_object

Z30, SO3 = "!Rpy {deg: [0, 0, 30]}", "!Uniform {}"
CHEST = "{family: drawer_chest, seed: 0, params: {rows: 1, cols: 1, handle: bar_h}}"
MICROWAVE = "{family: microwave, seed: 0, params: {handle: bar_v}}"
CASES = [  # (object, goal, rotation, initial joints)
    (CHEST, "open_drawer", Z30, "{}"),
    (CHEST, "open_drawer", SO3, "{}"),
    ("{family: drawer_chest, seed: 5}", "open_drawer", "!Rpy {deg: [0, 0, -60]}", "{}"),
    ("{family: drawer_chest, seed: 5}", "open_drawer", SO3, "{}"),
    (MICROWAVE, "open_door", "!Rpy {deg: [0, 0, 45]}", "{}"),
    (MICROWAVE, "open_door", SO3, "{}"),
    ("{family: storage_cabinet, seed: 3}", "open_door", "!Rpy {deg: [0, 0, 10]}", "{}"),
    ("{family: storage_cabinet, seed: 3}", "open_door", SO3, "{}"),
    (CHEST, "close_drawer", Z30, "{drawer_1_joint: 0.2}"),
    (CHEST, "close_drawer", SO3, "{drawer_1_joint: 0.2}"),
    ("{family: table_with_drawers, seed: 2}", "close_drawer", "!Rpy {deg: [0, 0, -30]}", "{drawer_1_joint: 0.2}"),
    (MICROWAVE, "close_door", Z30, "{door_1_joint: 0.9}"),
    (MICROWAVE, "close_door", SO3, "{door_1_joint: 0.9}"),
    ("{family: washing_machine, seed: 0}", "close_door", "!Rpy {deg: [0, 0, 15]}", "{door_2_joint: 0.8}"),
    ("{file: cabinet_-y.xml}", "open_door", Z30, "{}"),
    ("{file: cabinet_-x.xml}", "close_door", SO3, "{hinge: -0.9}"),
]
REACHED = [0, 1, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]  # all but the 4-drawer chest (its carcass is chosen)
REQUIRED = len(REACHED)


def _run(tmp_path, i, obj, goal, rotation, q):
    for facing in ("-y", "-x"):
        cabinet_mjcf(tmp_path / f"cabinet_{facing}.xml", facing=facing)
    path = tmp_path / f"s{i}.yaml"
    path.write_text(textwrap.dedent(f"""
    s:
      object: {obj}
      pose: {{translation: [0.2, -0.3, 0.4], rotation: {rotation}}}
      initial_state: {{mode: closed, q: {q}}}
      task: {{mode: goal, goal: {goal}, max_steps: 6, kind_prior: {{power: 0.125, min_points: 50}}, memory: {{}}}}
      seed: {i}
    """))
    scenario = load_scenario(filename=path)[1]
    return scenario, run(scenario=scenario)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("integration")
    return [_run(tmp, i, *case) for i, case in enumerate(CASES)]


def test_learned_planner_reaches_the_goal_in_the_stated_fraction(results):
    reached = [i for i, (_, r) in enumerate(results) if r.success]
    assert len(reached) >= REQUIRED, [(c[0], c[1], r.status) for c, (_, r) in zip(CASES, results)]


def test_a_reached_goal_is_backed_by_the_joints_and_every_step_ran_a_feasible_plan(results):
    for scenario, r in results:
        executed = [s for s in r.steps if s.outcome is not None]
        for s in executed:  # every executed step ran a planned, feasible action
            assert s.status == "executed" and s.plan.status == "ok" and s.plan.action is not None
        model = build_object(spec=object_spec(scenario.object))
        q0 = {**{p.joint_name: p.closed for p in model.movable_parts}, **r.initial_q}
        holds = [goal_reached(goal=scenario.task.goal, amount=0.0, model=model, q=s.q_after, q0=q0, outcome=s.outcome)
                 for s in executed]
        # The run stops at the first step after which the goal holds, and only there.
        assert r.success == any(holds) and (not r.success or holds.index(True) == len(executed) - 1), holds
