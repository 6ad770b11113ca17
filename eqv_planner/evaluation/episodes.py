"""The protocol's episodes: which shapes a task draws from, how episode i is drawn, the
policy's decision in it and how an executed episode ends.

Tasks (the paper's): push door, pull door, push drawer, pull drawer. An episode: a shape of the
split with a part of the task's kind, the setting's pose, a joint state where the task is
possible (push: those parts opened to 30–90 % of their range; pull: Where2Act's rule),
observe, affordance over all points (no labels), the top point, K proposals scored, the best
executed; success by the one rule, on a part of the task's kind. Episodes are paired across
settings: episode i has the same shape, joint state and camera pose in the object frame in z and
in SO(3); only the object's pose in the world differs (its own seed stream). The rendered clouds
then differ by round-off only, but the subsample of their points, and the draws after it (the
proposal seed), follow the pixel count, which round-off can change by a pixel: paired, not
identical. The columns differ by what the model does with a rotated object far more than by which
episodes were drawn (unpaired, cells of 200 episodes scatter by ±3 points alone).
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from eqv_planner.data.split import load_split, sample_object_pose
from eqv_planner.decide.clearance import ClearanceConfig
from eqv_planner.decide.policy import Policy
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.perception.observation import CameraConfig, ObserveResult, observe_with_retries
from eqv_planner.sim.objects import ObjectSpec, build_object, sample_initial_q
from eqv_planner.sim.scene import PhysicsConfig, Scene
from eqv_planner.types import PART_KINDS, ObjectState

TASKS = {"push door": ("pushing", "door"), "pull door": ("pulling", "door"),
         "push drawer": ("pushing", "drawer"), "pull drawer": ("pulling", "drawer")}
# `evaluate --goals`'s tasks -> the scenario goals they run (apps.goal_eval).
GOAL_TASKS = {"open drawer": "open_drawer", "open door": "open_door", "close drawer": "close_drawer",
              "close door": "close_door", "fully open drawer": "fully_open_drawer",
              "fully open door": "fully_open_door"}
# The object pose's seed stream within an episode (settings are paired by it). Not 0: numpy
# seeds [s, t, i, 0] and [s, t, i] alike, which would be the main stream again.
POSE_STREAM = 1


def part_opened(part, rng: np.random.Generator) -> float:
    """The joint value of `part` opened to a uniform 30–90 % of its range: where the protocol's
    pushes (and goal runs' close goals) start."""
    return part.at_opening(rng.uniform(0.3, 0.9) * (part.upper - part.lower))


def task_specs(*, task: str, split: str, files: list[str] | None = None) -> list[ObjectSpec]:
    """The shapes a task's episodes draw from: the split's (split.SPLITS names), or the model
    files', that have a part of the task's kind."""
    kind = TASKS[task][1]
    pool = ([ObjectSpec(family="file", seed=0, params={"path": str(Path(f).resolve())}) for f in files]
            if files else load_split().specs(split))
    return [s for s in pool if any(p.kind == kind for p in build_object(spec=s).parts)]


@dataclass
class Episode:
    """One drawn episode: its scene and state, what observing it gave (the last attempt's
    result), and its random stream, where the decision's seed is drawn next."""

    index: int
    scene: Scene
    state: ObjectState
    observed: ObserveResult
    rng: np.random.Generator


def task_episodes(*, specs: list[ObjectSpec], setting: str, task: str, episodes: int, seed: int,
                  progress: bool = False, physics: PhysicsConfig | None = None):
    """The protocol's episodes of a task, drawn as task_success draws them. Yields Episode, one
    per index; one scene is kept at a time.
    physics: the scenes' (None: the benchmark's, PhysicsConfig()); it changes no draw, so the
    episodes, and what the camera sees, are the same under any physics."""
    primitive, kind = TASKS[task]
    camera = CameraConfig()
    scenes: dict = {}
    for i in tqdm(range(episodes), disable=not progress, desc=task, unit="ep"):
        rng = np.random.default_rng([seed, list(TASKS).index(task), i])
        spec = specs[int(rng.integers(len(specs)))]
        if spec not in scenes:
            scenes.clear()  # keep memory flat: one renderer at a time
            scenes[spec] = Scene(object_model=build_object(spec=spec), physics=physics, render=True)
        scene = scenes[spec]
        model = scene.object_model
        q = sample_initial_q(model=model, rng=rng)
        if primitive == "pushing":
            for p in model.movable_parts:
                if p.kind == kind:
                    q[p.joint_name] = part_opened(p, rng)
        # The pose has a stream of its own: episode i then has the same shape, joint state and
        # camera (object frame) in every setting, and the object is elsewhere.
        pose_rng = np.random.default_rng([seed, list(TASKS).index(task), i, POSE_STREAM])
        state = ObjectState(X_WO=sample_object_pose(setting=setting, rng=pose_rng), q=q)
        result = observe_with_retries(scene=scene, state=state, config=camera, rng=rng)
        yield Episode(index=i, scene=scene, state=state, observed=result, rng=rng)


def episode_outcome(*, best, outcome, kind: str) -> str:
    """How an executed episode ends: "success" (by the one rule, on a part of the task's kind),
    "no_clear_proposal" (the clearance check found none), the trial's invalid reason,
    "moved_wrong_kind" or "no_motion". best: the executed policy.RankedAction."""
    if outcome.success and outcome.target_kind == kind:
        return "success"
    if best.clear is False:
        return "no_clear_proposal"
    if not outcome.valid:
        return outcome.reason
    return "moved_wrong_kind" if outcome.success else "no_motion"


@dataclass
class Decided:
    """One episode and the policy's decision in it. ranked: policy.decide's RankedActions, best
    first; None where the observation failed (nothing to act on). oracle_fallback: oracle points
    were asked for and none of the task's part kind was in view, so all points were used."""

    episode: Episode
    ranked: list | None
    oracle_fallback: bool = False


def decided_episodes(*, policy: Policy, specs: list[ObjectSpec], setting: str, task: str, episodes: int, seed: int,
                     proposals: int = 100, clearance: ClearanceConfig | None = None,
                     kind_prior: KindPrior | None = None, oracle_points: bool = False,
                     physics: PhysicsConfig | None = None, progress: bool = False):
    """task_success's episodes (task_episodes) and its decision in each, before any execution:
    yields Decided. The decision's seed is the episode stream's next draw, so whoever replays the
    protocol's decisions, with or without executing them, gets the same ones."""
    primitive, kind = TASKS[task]
    for ep in task_episodes(specs=specs, setting=setting, task=task, episodes=episodes, seed=seed,
                            progress=progress, physics=physics):
        if not ep.observed.ok:
            yield Decided(episode=ep, ranked=None)
            continue
        observation = ep.observed.observation
        candidates = observation.part_kind == PART_KINDS.index(kind) if oracle_points else None
        fallback = candidates is not None and not candidates.any()
        ranked = policy.decide(observation=observation, primitive=primitive, proposals=proposals,
                               seed=int(ep.rng.integers(1 << 31)), candidates=None if fallback else candidates,
                               clearance=clearance, kind_prior=kind_prior)
        yield Decided(episode=ep, ranked=ranked, oracle_fallback=fallback)
