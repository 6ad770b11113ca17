"""`eqv-planner evaluate --goals`: task-completion rates of goal runs, measured like the single-shot
table (seeded, paired across settings, the benchmark's split or model files).

A goal episode: a shape of the split with a part of the goal's kind, the setting's pose (its own
seed stream, so episode i has the same shape, joints and camera in the object frame in z and in
SO(3)), the parts closed for an open goal, or one part of the goal's kind opened to 30–90 % of
its range for a close goal, then a goal run as `eqv-planner run` does it (pipeline.run_learned: its
fixed camera, follow-through and memory as configured) within max_steps. Success: the goal
holds after a step. Failures are counted by why the run ended without it.
"""

from dataclasses import dataclass
from statistics import median

import numpy as np
from tqdm import tqdm

from eqv_planner.apps.goals import GOALS, moved_its_part
from eqv_planner.apps.pipeline import run_learned
from eqv_planner.apps.scenario import Scenario, TaskConfig
from eqv_planner.data.split import sample_object_pose
from eqv_planner.evaluation.episodes import GOAL_TASKS, POSE_STREAM, part_opened, task_specs
from eqv_planner.evaluation.protocol import EvalConfig, EvalResult, wilson
from eqv_planner.jsonio import write_json_atomic
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.sim.follow_through import FollowThroughConfig
from eqv_planner.sim.objects import build_object
from eqv_planner.sim.rollout import RolloutConfig
from eqv_planner.sim.scene import Scene
from eqv_planner.types import KindPriorConfig, ObjectState

GOAL_STREAM = 7  # the goal episodes' seed stream: apart from the single-shot tasks' draws
SINGLE_SHOT_TASK = {"drawer": "pull drawer", "door": "pull door"}  # whose shapes have a part of the kind


@dataclass(frozen=True)
class GoalRunSettings:
    """How each goal episode runs: within max_steps, with or without follow-through, with a fixed
    or a per-step camera, with or without memory (task.memory's defaults)."""

    max_steps: int = 6
    follow_through: bool = True
    camera: str = "fixed"
    memory: bool = False

    def task(self, goal: str) -> TaskConfig:
        from eqv_planner.decide.memory import MemoryConfig

        return TaskConfig(mode="goal", goal=goal, max_steps=self.max_steps, camera=self.camera,
                          follow_through=FollowThroughConfig() if self.follow_through else None,
                          memory=MemoryConfig() if self.memory else None)


def goal_state(*, model, goal: str, rng: np.random.Generator) -> dict:
    """The episode's joints: all closed for an open goal; for a close goal ("close that door"), one
    part of the goal's kind, drawn, opened to a uniform 30–90 % of its range (the single-shot
    pushes' share), the others closed."""
    kind = GOALS[goal][0]
    q = {p.joint_name: p.closed for p in model.movable_parts}
    if goal.startswith("close"):
        parts = [p for p in model.movable_parts if p.kind == kind]
        if not parts:
            raise ValueError(f"goal {goal!r}: {model.model_name} has no {kind} to close")
        p = parts[int(rng.integers(len(parts)))]
        q[p.joint_name] = part_opened(p, rng)
    return q


def failure_reason(*, run, goal: str, model) -> str:
    """Why a goal run ended without its goal: the first step's status where none executed (no
    camera saw the object, no feasible proposal), "not_far_enough" (a part of the goal's kind
    moved the goal's way, not far enough), "moved_wrong_part", "invalid" (every executed stroke
    was invalid) or "no_motion"."""
    executed = [s for s in run.steps if s.outcome is not None]
    if not executed:
        return run.steps[-1].status
    if any(moved_its_part(s.outcome, goal=goal, rollout=RolloutConfig(), model=model) for s in executed):
        return "not_far_enough"
    if all(not s.outcome.valid for s in executed):
        return "invalid"
    kind = GOALS[goal][0]
    if any(s.outcome.success and s.outcome.target_kind != kind for s in executed):
        return "moved_wrong_part"
    return "no_motion"


def goal_success(*, policy, prior_config: KindPriorConfig | None, task: str, setting: str, split: str,
                 episodes: int, seed: int, settings: GoalRunSettings, files: list[str] | None = None,
                 physics=None, progress: bool = False) -> dict:
    """One goal task's episodes: {"episodes", "successes", "rate", "ci95" (Wilson), "median_steps",
    "median_sim_time", "median_wall_time" (over the successful runs; None without one), "failures"
    (failure_reason, counted)}. prior_config: the part-kind prior, applied on the goal's part kind
    (with its handle power on the pulling goals only), None: none."""
    goal = GOAL_TASKS[task]
    kind, primitive, _ = GOALS[goal]
    prior = None if prior_config is None else KindPrior.of(prior_config, part_kind=kind, handle=primitive == "pulling")
    specs = task_specs(task=SINGLE_SHOT_TASK[kind], split=split, files=files)
    if not specs:
        return {"episodes": 0, "successes": 0, "rate": 0.0, "ci95": [0.0, 1.0], "median_steps": None,
                "median_sim_time": None, "median_wall_time": None, "failures": {}}
    scenes, done, failures = {}, [], {}
    index = list(GOAL_TASKS).index(task)
    for i in tqdm(range(episodes), disable=not progress, desc=task, unit="run"):
        rng = np.random.default_rng([seed, GOAL_STREAM, index, i])
        spec = specs[int(rng.integers(len(specs)))]
        if spec not in scenes:
            scenes.clear()  # one renderer at a time
            scenes[spec] = Scene(object_model=build_object(spec=spec), physics=physics, render=True)
        scene = scenes[spec]
        q0 = goal_state(model=scene.object_model, goal=goal, rng=rng)
        pose_rng = np.random.default_rng([seed, GOAL_STREAM, index, i, POSE_STREAM])
        state = ObjectState(X_WO=sample_object_pose(setting=setting, rng=pose_rng), q=q0)
        scenario = Scenario(task=settings.task(goal), seed=int(rng.integers(1 << 31)))
        run = run_learned(scenario=scenario, model=scene.object_model, scene=scene, state=state,
                          loaded=(policy, prior))
        if run.done:
            done.append((len(run.steps), sum(s.outcome.sim_time for s in run.steps if s.outcome),
                         sum(sum(s.timings.values()) for s in run.steps)))
        else:
            reason = failure_reason(run=run, goal=goal, model=scene.object_model)
            failures[reason] = failures.get(reason, 0) + 1
    low, high = wilson(len(done), episodes)
    med = (lambda k: float(median(d[k] for d in done)) if done else None)
    return {"episodes": episodes, "successes": len(done), "rate": len(done) / max(episodes, 1), "ci95": [low, high],
            "median_steps": med(0), "median_sim_time": med(1), "median_wall_time": med(2),
            "failures": dict(sorted(failures.items()))}


def evaluate_goals(*, config: EvalConfig, settings: GoalRunSettings | None = None, out: str | None = None,
                   progress: bool = True) -> EvalResult:
    """`evaluate --goals`: each goal task of config.tasks (None: all of GOAL_TASKS) in config's
    setting, split (or files), episodes and seed, the runs as `settings` says; the result's
    `goals` holds goal_success's figures per task (its `success` stays empty), also written to
    `out` as JSON."""
    import time
    from dataclasses import asdict

    from eqv_planner.decide.policy import Policy

    settings = settings or GoalRunSettings()
    t0 = time.perf_counter()
    policy = Policy.from_checkpoint(config.checkpoint)
    policy.check_kind_prior(config.kind_prior, field="evaluate.kind_prior")
    result = EvalResult.of(config=config, model=policy.model.kind)
    result.goal_runs = asdict(settings)
    for task in config.tasks or GOAL_TASKS:
        result.goals[task] = goal_success(
            policy=policy, prior_config=config.kind_prior, task=task, setting=config.setting, split=config.split_name,
            episodes=config.episodes, seed=config.seed, settings=settings,
            files=list(config.files) if config.files else None, physics=config.physics, progress=progress)
    result.wall_time = time.perf_counter() - t0
    if out:
        write_json_atomic(out, asdict(result))
    return result
