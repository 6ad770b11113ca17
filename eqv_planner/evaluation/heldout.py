"""Figures on a held-out dataset: the critic's F1 and AUC per task, the affordance map's
statistics and the part-kind head's recall, in one pass over its clouds.

The figures are paired across settings as the episodes are: one held-out set per split, each
cloud moved (camera with it) to a pose drawn for the setting, so both settings score the same
trials; negatives are weighted to a 1:1 balance (not subsampled) and the intervals resample
clouds.
"""

from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from eqv_planner.data.dataset import Dataset
from eqv_planner.data.split import SETTINGS, sample_object_pose
from eqv_planner.data.storage import KIND_CHARS
from eqv_planner.decide.policy import Policy
from eqv_planner.evaluation.episodes import TASKS
from eqv_planner.learning.common import score_actions
from eqv_planner.learning.metrics import auc, balanced_f1, confusion_counts
from eqv_planner.learning.part_kind import confusion, handle_precision_recall, recall
from eqv_planner.sim.part_geometry import handle_points
from eqv_planner.types import PART_KINDS, PRIMITIVES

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
                             & np.array([c == KIND_CHARS[kind] for c in entry.kinds]))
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


def feature_spreads(*, policy: Policy, data: str | Path, setting: str = "z", seed: int = 0, clouds: int = 8) -> dict:
    """How much the model's per-point features vary over points (AffordanceModel.feature_spreads:
    each level of the baseline's PointNet++, EqvAfford's invariant features), the mean over the
    first `clouds` held-out clouds as met in `setting`: the check a model passes before it ships
    (near 0: every point looks alike to the heads)."""
    rows = [policy.model.feature_spreads(observation)
            for _, observation, _ in held_out_units(data=Dataset(data), setting=setting, seed=seed, max_units=clouds)]
    return {level: float(np.mean([r[level] for r in rows])) for level in rows[0]} if rows else {}
