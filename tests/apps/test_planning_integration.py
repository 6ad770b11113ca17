"""Planning integration: seeded closed-loop goal scenarios with the shipped checkpoint.

Stated fraction: the learned planner reaches the goal in at least 4 of these 8 scenarios with
the shipped models/eqvafford_pushpull_z. The runs are deterministic and it reaches 4 (cases 0, 1,
6, 7), so this is the measured figure, not a loosened bound. Raise it when a better checkpoint
ships.
"""

import textwrap

from eqv_planner.apps.pipeline import run
from eqv_planner.apps.scenario import GOALS, load_scenario

CASES = [
    ("drawer_chest", 0, "{rows: 1, cols: 1, handle: bar_h}", "open_drawer", "!Rpy {deg: [0, 0, 30]}"),
    ("drawer_chest", 0, "{rows: 1, cols: 1, handle: bar_h}", "open_drawer", "!Uniform {}"),
    ("drawer_chest", 5, "{}", "open_drawer", "!Rpy {deg: [0, 0, -60]}"),
    ("drawer_chest", 5, "{}", "open_drawer", "!Uniform {}"),
    ("microwave", 0, "{handle: bar_v}", "open_door", "!Rpy {deg: [0, 0, 45]}"),
    ("microwave", 0, "{handle: bar_v}", "open_door", "!Uniform {}"),
    ("storage_cabinet", 3, "{}", "open_door", "!Rpy {deg: [0, 0, 10]}"),
    ("storage_cabinet", 3, "{}", "open_door", "!Uniform {}"),
]
REQUIRED = 4


def _run(tmp_path, i, family, seed, params, goal, rotation):
    path = tmp_path / f"s{i}.yaml"
    path.write_text(textwrap.dedent(f"""
    s:
      object: {{family: {family}, seed: {seed}, params: {params}}}
      pose: {{translation: [0.2, -0.3, 0.4], rotation: {rotation}}}
      initial_state: {{mode: closed}}
      task: {{mode: goal, goal: {goal}, max_steps: 6}}
      seed: {i}
    """))
    return run(scenario=load_scenario(filename=path)[1])


def test_learned_planner_reaches_the_goal_in_the_stated_fraction(tmp_path):
    results = [_run(tmp_path, i, *case) for i, case in enumerate(CASES)]
    reached = sum(r.success for r in results)
    assert reached >= REQUIRED, [(c[0], c[3], r.status) for c, r in zip(CASES, results)]
    for case, r in zip(CASES, results):
        executed = [s for s in r.steps if s.outcome is not None]
        if r.success:  # a reached goal is backed by the joint values after the last step
            assert executed and executed[-1].outcome.valid
            amount = GOALS[case[3]][2]  # default amount: 15 cm for a drawer, 30° for a door
            assert max(executed[-1].q_after.values()) >= amount
        for s in executed:  # every executed step ran a planned, feasible action
            assert s.status == "executed" and s.plan.status == "ok" and s.plan.action is not None
