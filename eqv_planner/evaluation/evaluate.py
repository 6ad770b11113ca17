"""`eqv-planner evaluate`: critic F1 on held-out interactions and task success rate in Drake.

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

The critic's F1 is paired the same way: one held-out set per split, each cloud moved (camera
with it) to a pose drawn for the setting, so both settings score the same trials; negatives are
weighted to a 1:1 balance (not subsampled) and the interval resamples clouds.
"""

import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from eqv_planner.data.dataset import Dataset
from eqv_planner.data.split import SETTINGS, load_split, sample_object_pose
from eqv_planner.decide.clearance import ClearanceConfig
from eqv_planner.decide.policy import Policy
from eqv_planner.jsonio import write_json_atomic
from eqv_planner.learning.common import score_actions
from eqv_planner.learning.metrics import auc, balanced_f1, confusion_counts
from eqv_planner.learning.part_kind import (
    KindPrior,
    confusion,
    handle_precision_recall,
    recall,
)
from eqv_planner.perception.observation import (
    CameraConfig,
    ObserveResult,
    observe_with_retries,
)
from eqv_planner.sim.objects import ObjectSpec, build_object, sample_initial_q
from eqv_planner.sim.part_geometry import handle_points
from eqv_planner.sim.rollout import execute
from eqv_planner.sim.scene import FRICTION_RANGE, PhysicsConfig, Scene
from eqv_planner.types import PART_KINDS, PRIMITIVES, ObjectState

TASKS = {"push door": ("pushing", "door"), "pull door": ("pulling", "door"),
         "push drawer": ("pushing", "drawer"), "pull drawer": ("pulling", "drawer")}
KIND_CHAR = {"door": "d", "drawer": "r"}
CLI_SPLITS = {"train-cats": "test_shapes", "test-cats": "test_cats"}  # --split's names -> split.SPLITS names
# The object pose's seed stream within an episode (settings are paired by it). Not 0: numpy
# seeds [s, t, i, 0] and [s, t, i] alike, which would be the main stream again.
POSE_STREAM = 1


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a rate."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


@dataclass
class EvalResult:
    checkpoint: str
    model: str
    setting: str
    split: str
    episodes: int
    seed: int
    success: dict = field(default_factory=dict)  # task -> {"successes", "episodes", "rate", "ci95"}
    f1: dict = field(default_factory=dict)  # task -> {"f1", "ci95", "positives", "negatives", "units"}
    data: str | None = None  # the held-out set behind f1 and affordance
    affordance: dict = field(default_factory=dict)  # primitive -> affordance_map_stats' figures
    wall_time: float = 0.0
    oracle_points: bool = False  # a diagnostic run (task_success), not the protocol
    clearance: dict | None = None  # ClearanceConfig's fields when proposals were checked against the cloud
    kind_prior: float | None = None  # the part-kind prior's power where the map was weighted by it
    kind_prior_min_points: int = 0  # ... applied where the head found this many points of the kind
    handle_prior: float = 0.0  # ... and the pulls' map also weighted by P(handle)^this (0: not)
    part_kind: dict = field(default_factory=dict)  # part_kind_figures on the held-out set (a head's checkpoint)
    friction: float | None = None  # a diagnostic run's PhysicsConfig.friction (None: the benchmark's physics)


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
    """The protocol's episodes of a task, drawn as task_success draws them (experiments that
    replay them call this too). Yields Episode, one per index; one scene is kept at a time.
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
                    q[p.joint_name] = p.lower + rng.uniform(0.3, 0.9) * (p.upper - p.lower)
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
    yields Decided. The decision's seed is the episode stream's next draw, so experiments that
    replay the protocol's decisions, with or without executing them, call this too."""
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


def task_success(*, policy: Policy, split: str, setting: str, task: str, episodes: int, seed: int,
                 proposals: int = 100, progress: bool = False, files: list[str] | None = None,
                 oracle_points: bool = False, clearance: ClearanceConfig | None = None,
                 kind_prior: float | None = None, kind_prior_min_points: int = 0, handle_prior: float = 0.0,
                 physics: PhysicsConfig | None = None) -> dict:
    """files: evaluate on these model files (bring your own objects) instead of the split.
    oracle_points: a diagnostic, never the protocol: the top point is taken among the observed
    points of the task's part kind (ground-truth labels), so the success rate tells the affordance
    map's cost apart from the proposals' and the critic's. Episodes where no such point is seen
    use all points.
    clearance: the proposals are checked against the observed cloud first (`eqv_planner.decide.clearance`),
    a stated change of the protocol: the best clear one is executed, the best of all where none is
    clear (counted as `no_clear_proposal` in outcomes when it fails).
    kind_prior: a power X; the map is multiplied by the policy's part-kind head's P(the task's part
    kind)^X before the top point is taken (learning/part_kind.KindPrior), another stated change;
    kind_prior_min_points its gate (KindPrior.min_points); handle_prior a power Y of the head's
    P(handle) on the pulls' map as well (KindPrior.handle_power; pushes do not grasp).
    physics: a diagnostic, never the protocol: the scenes' physics (e.g. PhysicsConfig(friction=4),
    Where2Act's friction); the episodes and the policy's decisions stay the same, only their
    execution changes."""
    primitive, kind = TASKS[task]
    prior = None if kind_prior is None else KindPrior(
        part_kind=kind, power=kind_prior, min_points=kind_prior_min_points,
        handle_power=handle_prior if primitive == "pulling" else 0.0)
    specs = task_specs(task=task, split=split, files=files)
    if not specs:
        return {"successes": 0, "episodes": 0, "rate": 0.0, "ci95": [0.0, 1.0]}
    successes, outcomes = 0, {}  # outcomes: why episodes end as they do (diagnostics)
    fallback = 0  # oracle_points episodes with no point of the task's part kind in view

    def count(reason: str) -> None:
        outcomes[reason] = outcomes.get(reason, 0) + 1

    for d in decided_episodes(policy=policy, specs=specs, setting=setting, task=task, episodes=episodes, seed=seed,
                              proposals=proposals, clearance=clearance, kind_prior=prior, oracle_points=oracle_points,
                              physics=physics, progress=progress):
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
            "outcomes": dict(sorted(outcomes.items())), **({"oracle_fallback": fallback} if oracle_points else {})}


HELD_OUT_STREAM = 2  # a held-out unit's pose stream: [seed, run, unit, 2] is no episode's [seed, task, i, 1]


def held_out_units(*, data: str | Path | Dataset, setting: str, seed: int = 0, max_units: int | None = None):
    """A held-out dataset's units as the model meets them in `setting`: each unit's object, and
    its camera with it, is moved to a pose drawn for the setting, seeded by the unit's identity
    (run, unit: not by the order in which workers finished), so z and SO(3) score the same trials
    (paired, like task_success's episodes); labels stand, as the physics is gravity-free. One set
    serves both settings, collected in either. Units in (run, unit) order, the first max_units.
    Yields (entry, observation, interactions with R_WG (K, 3, 3) and p_W (K, 3) moved along)."""
    if setting not in SETTINGS:
        raise ValueError(f"setting={setting!r}: allowed {list(SETTINGS)}")
    ds = data if isinstance(data, Dataset) else Dataset(data)
    for entry in sorted(ds.entries, key=lambda e: (e.run, e.unit))[:max_units]:
        unit = ds.load(entry)
        rng = np.random.default_rng([seed, entry.run, entry.unit, HELD_OUT_STREAM])
        X_WO = sample_object_pose(setting=setting, rng=rng)
        observation = unit.observation.reposed(X_WO=X_WO.GetAsMatrix4())
        X_new_old = observation.X_WO @ np.linalg.inv(unit.observation.X_WO)
        R, p = X_new_old[:3, :3], X_new_old[:3, 3]
        inter = dict(unit.interactions)
        inter["R_WG"] = np.einsum("ij,kjl->kil", R, inter["R_WG"])
        inter["p_W"] = inter["p_W"] @ R.T + p
        yield entry, observation, inter


def _task_trials(policy: Policy, enc, entry, inter) -> dict:
    """One held-out unit's valid trials per task it has any of: (critic scores (n,), success (n,) bool)."""
    out = {}
    for task, (primitive, kind) in TASKS.items():
        sel = np.flatnonzero(inter["valid"] & (inter["primitive"] == PRIMITIVES.index(primitive))
                             & np.array([c == KIND_CHAR[kind] for c in entry.kinds]))
        if sel.size == 0:
            continue
        s = score_actions(policy.model, enc, point_index=inter["point_index"][sel], R_WG=inter["R_WG"][sel],
                          primitive=primitive)
        out[task] = (s, inter["success"][sel].astype(bool))
    return out


def _auc_summary(trials: list, *, seed: int, resamples: int) -> dict:
    """AUC over a task's units' trials, with a 95 % interval from resampling units."""
    if not trials:
        return {"auc": None, "auc_ci95": None}
    s = np.concatenate([t[0] for t in trials])
    y = np.concatenate([t[1] for t in trials])
    value = auc(s, y)
    if value is None:
        return {"auc": None, "auc_ci95": None}
    rng = np.random.default_rng([seed, 1])
    boot = []
    for pick in rng.integers(len(trials), size=(resamples, len(trials))):
        a = auc(np.concatenate([trials[i][0] for i in pick]), np.concatenate([trials[i][1] for i in pick]))
        if a is not None:
            boot.append(a)
    ci = [float(np.quantile(boot, 0.025)), float(np.quantile(boot, 0.975))] if boot else None
    return {"auc": value, "auc_ci95": ci}


def _f1_summary(counts: dict, *, seed: int, resamples: int) -> dict:
    """Per task, from its units' counts: balanced F1 and a 95 % interval from resampling units."""
    rng = np.random.default_rng(seed)
    out = {}
    for task, rows in counts.items():
        c = np.array(rows, dtype=float).reshape(-1, 4)
        tp, pos, fp, neg = c.sum(0)
        if pos == 0 or neg == 0:
            out[task] = {"f1": None, "ci95": None, "positives": int(pos), "negatives": int(neg), "units": len(c)}
            continue
        boot = c[rng.integers(len(c), size=(resamples, len(c)))].sum(1)  # (resamples, 4)
        boot = boot[(boot[:, 1] > 0) & (boot[:, 3] > 0)]  # F1 is undefined on a resample without both classes
        f1s = balanced_f1(*boot.T)
        out[task] = {"f1": float(balanced_f1(tp, pos, fp, neg)),
                     "ci95": [float(np.quantile(f1s, 0.025)), float(np.quantile(f1s, 0.975))] if len(f1s) else None,
                     "positives": int(pos), "negatives": int(neg), "units": len(c)}
    return out


def _map_sums(policy: Policy, enc, observation, primitive: str) -> np.ndarray:
    """One cloud's [movable mean, fixed mean, top point movable, movable share, 1]."""
    movable = np.asarray(observation.movable, dtype=bool)
    aff = policy.affordance(enc, primitive)
    return np.array([aff[movable].mean(), aff[~movable].mean(), float(movable[int(np.argmax(aff))]),
                     movable.mean(), 1.0])


def _map_summary(sums: dict) -> dict:
    out = {}
    for p, (mov, fix, top, share, n) in sums.items():
        out[p] = ({"mean_movable": mov / n, "mean_fixed": fix / n, "top_on_movable": top / n,
                   "movable_share": share / n, "clouds": int(n)} if n else {"clouds": 0})
    return out


@torch.no_grad()
def held_out_figures(*, policy: Policy, data: str | Path, setting: str = "z", seed: int = 0,
                     max_units: int | None = None, f1: bool = True, affordance: bool = True, resamples: int = 1000,
                     primitives=None, part_kind: bool = False, progress: bool = False) -> tuple[dict, dict, dict]:
    """The critic's F1, the affordance map's statistics and (part_kind) the part-kind head's
    recall on a held-out set, in one pass over held_out_units (each cloud loaded and encoded
    once). Returns (critic_f1_per_task's, affordance_map_stats', part_kind_figures' figures); a
    figure not asked for, or a head the model lacks, is {}."""
    if resamples < 1:
        raise ValueError(f"resamples={resamples}: must be >= 1")
    ds = Dataset(data)
    primitives = primitives or sorted({p for p, _ in TASKS.values()})
    trials = {t: [] for t in TASKS}  # per unit with valid trials of the task: (scores, success)
    sums = {p: np.zeros(5) for p in primitives}
    kinds = part_kind and policy.model.has_part_kind()
    handles = kinds and policy.model.has_handle()
    conf, clouds = np.zeros((len(PART_KINDS), len(PART_KINDS)), dtype=np.int64), 0
    handle_pred, handle_true = [], []  # per cloud, (N,) bool
    units = held_out_units(data=ds, setting=setting, seed=seed, max_units=max_units)
    for entry, observation, inter in tqdm(units, total=len(ds.entries[:max_units]), disable=not progress,
                                          desc="held-out clouds", unit="cloud"):
        if kinds:  # every cloud, whatever it shows
            if handles:
                probs, p_handle = policy.model.part_kind_and_handle_probs(observation)
                handle_true.append(handle_points(observation.p_W, observation.n_W, observation.part_id))
                handle_pred.append(p_handle >= 0.5)
            else:
                probs = policy.model.part_kind_probs(observation)
            conf += confusion(probs.argmax(1), observation.part_kind)
            clouds += 1
        movable = np.asarray(observation.movable, dtype=bool)
        mapped = affordance and movable.any() and not movable.all()  # the map's figures need both kinds of point
        if not (f1 or mapped):
            continue
        enc = policy.encode(observation)
        if f1:
            for task, st in _task_trials(policy, enc, entry, inter).items():
                trials[task].append(st)
        if mapped:
            for p in primitives:
                sums[p] += _map_sums(policy, enc, observation, p)
    maps = _map_summary(sums) if affordance else {}
    kind_figures = {"recall": recall(conf), "confusion": conf.tolist(), "clouds": clouds} if kinds else {}
    if handles:
        pred, truth = np.concatenate(handle_pred), np.concatenate(handle_true)
        kind_figures["handle"] = {"points": int(truth.sum()), "predicted": int(pred.sum()),
                                  **handle_precision_recall(pred, truth)}
    if not f1:
        return {}, maps, kind_figures
    figures = _f1_summary({t: [confusion_counts(*st) for st in rows] for t, rows in trials.items()}, seed=seed,
                          resamples=resamples)
    for task in figures:
        figures[task].update(_auc_summary(trials[task], seed=seed, resamples=resamples))
    return figures, maps, kind_figures


def part_kind_figures(*, policy: Policy, data: str | Path, setting: str = "z", seed: int = 0,
                      max_units: int | None = None, progress: bool = False) -> dict:
    """The part-kind head on a held-out set's clouds as met in `setting` (held_out_units; labels
    read only here): {"recall": per kind, of its argmax over all points, "confusion": rows the
    true kind, "clouds", and with a handle output "handle": {"points", "predicted", "precision",
    "recall"} of P(handle) >= 0.5 against learning/part_kind.handle_points}; {} for a model
    without the head."""
    return held_out_figures(policy=policy, data=data, setting=setting, seed=seed, max_units=max_units, f1=False,
                            affordance=False, part_kind=True, progress=progress)[2]


def critic_f1_per_task(*, policy: Policy, data: str | Path, setting: str = "z", max_units: int | None = None,
                       seed: int = 0, resamples: int = 1000, progress: bool = False) -> dict:
    """F1 (threshold 0.5) per task on a held-out dataset's valid trials (held_out_units), with a
    95 % interval from resampling units (a cloud's trials are not independent of each other).
    Per task: {"f1", "ci95", "positives", "negatives", "units", "auc", "auc_ci95"}; f1 and auc None
    without both classes."""
    return held_out_figures(policy=policy, data=data, setting=setting, seed=seed, max_units=max_units,
                            affordance=False, resamples=resamples, progress=progress)[0]


def affordance_map_stats(*, policy: Policy, data: str | Path, setting: str = "z", primitives=None,
                         max_units: int | None = None, seed: int = 0) -> dict:
    """Does the affordance map point at what moves? Per primitive, over a held-out dataset's
    clouds in `setting` (held_out_units; labels read only here): mean affordance on movable and on
    fixed points, and how often the top point (the one the policy acts at) is movable, against the
    share of movable points (what a map blind to parts would score)."""
    return held_out_figures(policy=policy, data=data, setting=setting, seed=seed, max_units=max_units, f1=False,
                            primitives=primitives)[1]


def evaluate(*, checkpoint: str, setting: str, split: str, episodes: int, seed: int = 0, data: str | None = None,
             out: str | None = None, progress: bool = True, files: list[str] | None = None,
             oracle_points: bool = False, clearance: ClearanceConfig | None = None,
             kind_prior: float | None = None, kind_prior_min_points: int = 0,
             handle_prior: float = 0.0, tasks: list | None = None, friction: float | None = None) -> EvalResult:
    """tasks: a subset of TASKS (None: all four, the protocol's table). friction: a diagnostic,
    PhysicsConfig.friction in every episode's scene (None: the benchmark's physics)."""
    if tasks is not None and (not tasks or any(t not in TASKS for t in tasks) or len(set(tasks)) != len(tasks)):
        raise ValueError(f"--tasks={tasks!r}: expected distinct names from {list(TASKS)}, comma-separated")
    if setting not in SETTINGS:
        raise ValueError(f"--setting={setting!r}: allowed {list(SETTINGS)}")
    split_name = CLI_SPLITS.get(split, split)
    if split_name not in ("test_shapes", "test_cats", "train"):
        raise ValueError(f"--split={split!r}: allowed ['train-cats', 'test-cats']")
    if episodes < 0 or (episodes == 0 and not data):
        raise ValueError(f"--episodes={episodes}: must be >= 1 (0: the held-out figures alone, which need --data)")
    if kind_prior is not None:
        try:
            KindPrior(part_kind="door", power=kind_prior)
        except ValueError:
            raise ValueError(f"--kind-prior={kind_prior!r}: the power must be a finite number > 0") from None
    if not (type(kind_prior_min_points) is int and kind_prior_min_points >= 0):
        raise ValueError(f"--kind-prior-min-points={kind_prior_min_points!r}: must be an integer >= 0")
    if kind_prior_min_points and kind_prior is None:
        raise ValueError(f"--kind-prior-min-points={kind_prior_min_points}: gates the part-kind prior; "
                         "give --kind-prior POWER too")
    try:
        KindPrior(part_kind="door", handle_power=handle_prior)
    except ValueError:
        raise ValueError(f"--handle-prior={handle_prior!r}: must be a finite number >= 0 (0: off)") from None
    if handle_prior and kind_prior is None:
        raise ValueError(f"--handle-prior={handle_prior}: weights the part-kind prior's map on pulls; give "
                         "--kind-prior POWER too")
    if friction is not None and not episodes:
        raise ValueError(f"--friction={friction}: changes how episodes execute, and --episodes 0 runs none")
    try:
        physics = None if friction is None else PhysicsConfig(friction=friction)
    except ValueError:
        raise ValueError(f"--friction={friction!r}: must be a number in [{FRICTION_RANGE[0]}, {FRICTION_RANGE[1]}] "
                         "(every gripper and object surface's Coulomb friction)") from None
    if data:  # before the episodes, which take minutes
        splits = {e.split for e in Dataset(data).entries}
        if splits != {split_name}:
            raise ValueError(f"--data={data}: holds clouds of split {sorted(splits)}, not of --split={split} "
                             f"({split_name!r}); collect one held-out set per split (configs/heldout.yaml)")
    t0 = time.perf_counter()
    policy = Policy.from_checkpoint(checkpoint)
    if kind_prior is not None and not policy.model.has_part_kind():
        raise ValueError(f"--kind-prior={kind_prior}: {checkpoint} has no part-kind head (a {policy.model.kind!r} "
                         "checkpoint trained without train.part_kind_steps)")
    if handle_prior and not policy.model.has_handle():
        raise ValueError(f"--handle-prior={handle_prior}: {checkpoint}'s part-kind head has no handle output "
                         "(a checkpoint trained without train.handle_steps)")
    result = EvalResult(checkpoint=str(checkpoint), model=policy.model.kind, setting=setting, split=split,
                        episodes=episodes, seed=seed, oracle_points=oracle_points, data=data,
                        clearance=None if clearance is None else asdict(clearance), kind_prior=kind_prior,
                        kind_prior_min_points=kind_prior_min_points, handle_prior=handle_prior, friction=friction)
    for task in (tasks or TASKS) if episodes else ():
        result.success[task] = task_success(policy=policy, split=split_name, setting=setting, task=task,
                                            episodes=episodes, seed=seed, progress=progress, files=files,
                                            oracle_points=oracle_points, clearance=clearance, kind_prior=kind_prior,
                                            kind_prior_min_points=kind_prior_min_points,
                                            handle_prior=handle_prior, physics=physics)
    if data:
        result.f1, result.affordance, result.part_kind = held_out_figures(
            policy=policy, data=data, setting=setting, seed=seed, part_kind=True, progress=progress)
    result.wall_time = time.perf_counter() - t0
    if out:
        write_json_atomic(out, asdict(result))
    return result
