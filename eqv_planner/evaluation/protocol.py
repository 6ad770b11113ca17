"""`eqv-planner evaluate`: task success rate in Drake (episodes.py) and, given a held-out set,
the critic's F1 and the map's and part-kind head's figures on it (heldout.py).

EvalConfig says what to measure, validated once; evaluate runs it and returns an EvalResult,
whose fields are the result JSON's.
"""

import time
from dataclasses import asdict, dataclass, field

import numpy as np

from eqv_planner.data.dataset import Dataset
from eqv_planner.data.split import SETTINGS
from eqv_planner.decide.clearance import ClearanceConfig
from eqv_planner.decide.policy import Policy
from eqv_planner.evaluation.episodes import GOAL_TASKS, TASKS, decided_episodes, episode_outcome, task_specs
from eqv_planner.evaluation.heldout import feature_spreads, held_out_figures
from eqv_planner.jsonio import write_json_atomic
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.sim.rollout import execute
from eqv_planner.sim.scene import FRICTION_RANGE, PhysicsConfig
from eqv_planner.types import KindPriorConfig

SPLITS = {"train-cats": "test_shapes", "test-cats": "test_cats"}  # EvalConfig.split -> split.SPLITS names
# split.SPLITS names taken as they are: the benchmark's two, and the training shapes.
SPLIT_NAMES = ("test_shapes", "test_cats", "train")
PROTOCOLS = ("deployed", "paper")  # EvalConfig.protocol
# EvalConfig.benchmark -> every surface's Coulomb friction (None: the model files' own): v2 is Where2Act's.
BENCHMARKS = {"v1": None, "v2": 4.0}


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a rate."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass(frozen=True)
class EvalConfig:
    """What `eqv-planner evaluate` measures.

    checkpoint: the model's checkpoint. setting: the objects' poses, z or so3. split: train-cats
    (the training categories' test shapes) or test-cats (split.SPLITS names are taken too).
    episodes: per task (0: the held-out figures alone, which need `data`). seed: the episodes'
    and the held-out poses' draws. tasks: a subset of TASKS, in this order (None: all four, the
    protocol's table). data: a held-out dataset of this split for the critic's F1, the map's
    statistics and the part-kind head's recall (collected in either setting: each cloud is moved
    to a pose drawn for the setting). files: model files (URDF/SDFormat/MJCF) to draw shapes
    from instead of the split.

    Stated changes of the protocol, tabulated apart: clearance, the proposals are checked
    against the observed cloud first (`eqv_planner.decide.clearance`) and the best clear one is
    executed, the best of all where none is clear (counted as `no_clear_proposal` when it
    fails); kind_prior, the map is weighted by the checkpoint's part-kind head before the top
    point is taken: its power, min_points and handle_power, applied by each task to its own part
    kind and with the handle power on pulls only (pushes do not grasp; task_kind_prior).

    protocol: "deployed" (what the planner does: the top point over the whole cloud) or "paper"
    (Where2Act's, which the paper follows: the top point among the observed points of the task's
    part kind, by their ground-truth labels; episodes where none is in view use all points, and
    are counted). Both count a success only on a part of the task's kind; report tabulates them
    apart, the paper's for the model alone (no stated change).

    benchmark: whose physics the episodes execute under, BENCHMARKS: "v1" (the model files' own
    friction, 1 unless a family overrides it) or "v2" (Where2Act's: Coulomb 4 on every gripper and
    object surface). The episodes and the decisions are the same in both; report tabulates a v1 run
    of a v2 report's model as its robustness row.

    A diagnostic, never the protocol (report refuses it): friction, every gripper and object surface's Coulomb
    friction (PhysicsConfig.friction): the episodes and the decisions stay the same, only their
    execution changes."""

    checkpoint: str
    setting: str = "z"
    split: str = "train-cats"
    episodes: int = 200
    seed: int = 0
    tasks: tuple[str, ...] | None = None
    data: str | None = None
    files: tuple[str, ...] | None = None
    clearance: ClearanceConfig | None = None
    kind_prior: KindPriorConfig | None = None
    protocol: str = "deployed"
    friction: float | None = None
    benchmark: str = "v1"
    goals: bool = False  # goal runs' task completion (apps.goal_eval) in place of the single-shot tasks

    def __post_init__(self) -> None:
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731 (frozen)
        set_("checkpoint", str(self.checkpoint))
        if self.setting not in SETTINGS:
            raise ValueError(f"evaluate.setting={self.setting!r}: allowed {list(SETTINGS)}")
        if self.split_name not in SPLIT_NAMES:
            raise ValueError(f"evaluate.split={self.split!r}: allowed {list(SPLITS)}")
        for name in ("episodes", "seed"):
            value = getattr(self, name)
            if not (type(value) is int and value >= 0):
                raise ValueError(f"evaluate.{name}={value!r}: must be an integer >= 0")
        if self.episodes == 0 and not self.data:
            raise ValueError("evaluate.episodes=0: must be >= 1 (0: the held-out figures alone, which need "
                             "evaluate.data)")
        if self.tasks is not None:
            tasks = list(self.tasks) if isinstance(self.tasks, (list, tuple)) else self.tasks
            names = GOAL_TASKS if self.goals else TASKS
            if not (isinstance(tasks, list) and tasks and all(t in names for t in tasks)
                    and len(set(tasks)) == len(tasks)):
                raise ValueError(f"evaluate.tasks={tasks!r}: expected distinct names from {list(names)}")
            set_("tasks", tuple(tasks))
        if self.files is not None:
            if isinstance(self.files, str) or not self.files:
                raise ValueError(f"evaluate.files={self.files!r}: expected a non-empty list of model files")
            set_("files", tuple(str(f) for f in self.files))
        for name, kind in (("clearance", ClearanceConfig), ("kind_prior", KindPriorConfig)):
            value = getattr(self, name)
            if value is not None and not isinstance(value, kind):
                raise ValueError(f"evaluate.{name}={value!r}: expected a {kind.__name__} or None")
        if self.protocol not in PROTOCOLS:
            raise ValueError(f"evaluate.protocol={self.protocol!r}: allowed {list(PROTOCOLS)}")
        if self.benchmark not in BENCHMARKS:
            raise ValueError(f"evaluate.benchmark={self.benchmark!r}: allowed {list(BENCHMARKS)}")
        if self.goals and (self.paper or self.data or self.clearance is not None):
            raise ValueError("evaluate.goals: goal runs run as the planner does (the deployed protocol, no clearance "
                             "check) and have no held-out figures; drop --protocol paper, --clearance and --data")
        if self.goals and not self.episodes:
            raise ValueError("evaluate.episodes=0: goal runs need episodes (>= 1)")
        if self.paper and (self.clearance is not None or self.kind_prior is not None):
            raise ValueError("evaluate.protocol='paper': the paper's protocol is the model alone; drop the clearance "
                             "check and the kind prior (stated changes of the deployed protocol)")
        self._check_friction()

    def _check_friction(self) -> None:
        if self.friction is None:
            return
        if not self.episodes:
            raise ValueError(f"evaluate.friction={self.friction}: changes how episodes execute, and "
                             "evaluate.episodes=0 runs none")
        try:
            PhysicsConfig(friction=self.friction)
        except ValueError:
            raise ValueError(f"evaluate.friction={self.friction!r}: must be a number in [{FRICTION_RANGE[0]}, "
                             f"{FRICTION_RANGE[1]}] (every gripper and object surface's Coulomb friction)") from None

    @property
    def paper(self) -> bool:
        """Whether the top point is taken among the ground-truth points of the task's part kind."""
        return self.protocol == "paper"

    @property
    def split_name(self) -> str:
        """The split's split.SPLITS name."""
        return SPLITS.get(self.split, self.split)

    @property
    def physics(self) -> PhysicsConfig | None:
        """The episodes' scenes' physics: the benchmark's (None: the model files' own), or the
        diagnostic's friction."""
        friction = BENCHMARKS[self.benchmark] if self.friction is None else self.friction
        return None if friction is None else PhysicsConfig(friction=friction)


@dataclass
class EvalResult:
    checkpoint: str
    model: str
    setting: str
    split: str
    episodes: int
    seed: int
    success: dict = field(default_factory=dict)  # task -> {"successes", "episodes", "rate", "ci95", "outcomes"}
    f1: dict = field(default_factory=dict)  # task -> {"f1", "ci95", "positives", "negatives", "units", "auc", ...}
    data: str | None = None  # the held-out set behind f1 and affordance
    affordance: dict = field(default_factory=dict)  # primitive -> affordance_map_stats' figures
    wall_time: float = 0.0
    protocol: str = "deployed"  # EvalConfig.protocol
    clearance: dict | None = None  # ClearanceConfig's fields when proposals were checked against the cloud
    kind_prior: float | None = None  # the part-kind prior's power where the map was weighted by it
    kind_prior_min_points: int = 0  # ... applied where the head found this many points of the kind
    handle_prior: float = 0.0  # ... and the pulls' map also weighted by P(handle)^this (0: not)
    part_kind: dict = field(default_factory=dict)  # part_kind_figures on the held-out set (a head's checkpoint)
    feature_spread: dict = field(default_factory=dict)  # heldout.feature_spreads: level -> spread over points
    friction: float | None = None  # a diagnostic run's PhysicsConfig.friction (None: the benchmark's physics)
    benchmark: str = "v1"  # EvalConfig.benchmark (files written before it: v1)
    # evaluate --goals: goal task -> apps.goal_eval.goal_success's figures, and how the runs ran
    goals: dict = field(default_factory=dict)
    goal_runs: dict | None = None

    @classmethod
    def of(cls, *, config: EvalConfig, model: str) -> "EvalResult":
        """An empty result of `config` for a model of kind `model`: the settings, no figures yet."""
        prior = config.kind_prior
        return cls(checkpoint=config.checkpoint, model=model, setting=config.setting, split=config.split,
                   episodes=config.episodes, seed=config.seed, protocol=config.protocol, data=config.data,
                   clearance=None if config.clearance is None else asdict(config.clearance),
                   kind_prior=None if prior is None else prior.power,
                   kind_prior_min_points=0 if prior is None else prior.min_points,
                   handle_prior=0.0 if prior is None else prior.handle_power, friction=config.friction,
                   benchmark=config.benchmark)


def task_kind_prior(prior: KindPriorConfig | None, *, task: str) -> KindPrior | None:
    """The evaluation's part-kind prior as `task` applies it: on the task's part kind, with its
    handle power on pulls only (pushes do not grasp). None: no prior."""
    if prior is None:
        return None
    primitive, kind = TASKS[task]
    return KindPrior.of(prior, part_kind=kind, handle=primitive == "pulling")


def task_success(*, policy: Policy, config: EvalConfig, task: str, proposals: int = 100,
                 progress: bool = False) -> dict:
    """One task's episodes under `config` (its split or files, setting, episodes, seed and stated
    changes), each decided by `policy` (proposals per point) and executed: {"successes",
    "episodes", "rate", "ci95" (Wilson), "outcomes" (episode_outcome's reasons, counted), and
    under the paper's protocol "oracle_fallback" (episodes with no point of the task's part kind
    in view)}."""
    primitive, kind = TASKS[task]
    specs = task_specs(task=task, split=config.split_name, files=list(config.files) if config.files else None)
    if not specs:
        return {"successes": 0, "episodes": 0, "rate": 0.0, "ci95": [0.0, 1.0]}
    successes, outcomes = 0, {}  # outcomes: why episodes end as they do (diagnostics)
    fallback = 0

    def count(reason: str) -> None:
        outcomes[reason] = outcomes.get(reason, 0) + 1

    episodes = config.episodes
    for d in decided_episodes(policy=policy, specs=specs, setting=config.setting, task=task, episodes=episodes,
                              seed=config.seed, proposals=proposals, clearance=config.clearance,
                              kind_prior=task_kind_prior(config.kind_prior, task=task),
                              oracle_points=config.paper, physics=config.physics, progress=progress):
        ep = d.episode
        if d.ranked is None:
            count(f"observation_{ep.observed.status}")
            continue  # counted as a failure: the policy had nothing to act on
        fallback += int(d.oracle_fallback)
        best = d.ranked[0]
        outcome = execute(scene=ep.scene, action=best.action, state=ep.state)
        reason = episode_outcome(best=best, outcome=outcome, kind=kind)
        successes += int(reason == "success")
        count(reason)
    low, high = wilson(successes, episodes)
    return {"successes": successes, "episodes": episodes, "rate": successes / max(episodes, 1), "ci95": [low, high],
            "outcomes": dict(sorted(outcomes.items())),
            **({"oracle_fallback": fallback} if config.paper else {})}


def _check_data_split(config: EvalConfig) -> None:
    """The held-out set holds clouds of config's split only (read before the episodes, which take
    minutes)."""
    splits = {e.split for e in Dataset(config.data).entries}
    if splits != {config.split_name}:
        raise ValueError(f"evaluate.data={config.data}: holds clouds of split {sorted(splits)}, not of "
                         f"evaluate.split={config.split} ({config.split_name!r}); collect one held-out set per split "
                         "(configs/heldout.yaml)")


def evaluate(*, config: EvalConfig, out: str | None = None, progress: bool = True) -> EvalResult:
    """Run `config`: each task's episodes (task_success), then the held-out figures where
    config.data is given (held_out_figures); the result is also written to `out` as JSON."""
    if config.data:
        _check_data_split(config)
    t0 = time.perf_counter()
    policy = Policy.from_checkpoint(config.checkpoint)
    policy.check_kind_prior(config.kind_prior, field="evaluate.kind_prior")
    result = EvalResult.of(config=config, model=policy.model.kind)
    for task in (config.tasks or TASKS) if config.episodes else ():
        result.success[task] = task_success(policy=policy, config=config, task=task, progress=progress)
    if config.data:
        result.f1, result.affordance, result.part_kind = held_out_figures(
            policy=policy, data=config.data, setting=config.setting, seed=config.seed, part_kind=True,
            progress=progress)
        result.feature_spread = feature_spreads(policy=policy, data=config.data, setting=config.setting,
                                                seed=config.seed)
    result.wall_time = time.perf_counter() - t0
    if out:
        write_json_atomic(out, asdict(result))
    return result
