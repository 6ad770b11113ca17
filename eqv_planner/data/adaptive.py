"""Online adaptive collection (Where2Act): the current scoring module picks new rollouts.

score_fn(observation, point_index (P,), R_WG (P, 3, 3), primitive) -> (P,) scores in [0, 1].
For every candidate point a Where2Act random orientation and its flip (approach reversed) are
scored; the better one is kept; points are drawn in proportion to that score over the movable
mask (labels may be used while collecting, never by the policy).
"""

import json
from typing import Callable

import numpy as np

from eqv_planner.perception.observation import Observation
from eqv_planner.sim.sampling import where2act_rotation
from eqv_planner.sim.scene import PhysicsConfig
from eqv_planner.types import PRIMITIVES, Action

from .collect import CollectConfig, UnitRunner, part_kind_chars, run_config, unit_tasks
from .loader import FLIP_G
from .run import CollectSummary
from .storage import DatasetWriter, read_meta

ScoreFn = Callable[[Observation, np.ndarray, np.ndarray, str], np.ndarray]


def propose_adaptive(*, observation: Observation, score_fn: ScoreFn, primitive: str, n: int,
                     rng: np.random.Generator, movable_only: bool = True) -> list[tuple[int, Action, str]]:
    """n actions (point index, Action, "adaptive") sampled in proportion to predicted score."""
    if primitive not in PRIMITIVES:
        raise ValueError(f"primitive={primitive!r}: allowed {list(PRIMITIVES)}")
    candidates = np.flatnonzero(observation.movable) if movable_only else np.arange(len(observation.p_W))
    if candidates.size == 0:
        candidates = np.arange(len(observation.p_W))
    R = np.stack([where2act_rotation(n_W=observation.n_W[k], rng=rng) for k in candidates])
    R_flip = R @ FLIP_G
    s, s_flip = (np.asarray(score_fn(observation, candidates, r, primitive), dtype=float) for r in (R, R_flip))
    if s.shape != (candidates.size,) or not np.all(np.isfinite(s)) or not np.all(np.isfinite(s_flip)):
        raise ValueError(f"score_fn returned shape {s.shape} or non-finite scores; expected ({candidates.size},)")
    use_flip = s_flip > s
    best = np.clip(np.where(use_flip, s_flip, s), 0.0, None)
    p = best / best.sum() if best.sum() > 0 else np.full(best.size, 1.0 / best.size)
    picks = rng.choice(candidates.size, size=n, p=p)
    out = []
    for i in picks:
        k = int(candidates[i])
        out.append((k, Action(p_W=observation.p_W[k], R_WG=R_flip[i] if use_flip[i] else R[i], primitive=primitive),
                    "adaptive"))
    return out


def _existing_run(*, out, config: dict) -> int | None:
    """The run of dataset `out` made with exactly this adaptive config, if there is one."""
    meta = read_meta(out)
    for run in meta["runs"] if meta else []:
        if run["kind"] == "adaptive" and run["config"] == config:
            return int(run["run"])
    return None


def dataset_physics(out) -> PhysicsConfig:
    """The physics that dataset `out`'s runs were collected under (their stored configs; none
    stored: the defaults). An adaptive round appends trials to them, so it must share it; refuses a
    dataset whose runs differ, for no one physics would match them all."""
    meta = read_meta(out)
    seen = sorted({json.dumps(run["config"].get("physics", {}), sort_keys=True) for run in meta["runs"]}
                  if meta else set())
    if len(seen) > 1:
        raise ValueError(f"train.data={str(out)!r}: its runs were collected under different physics "
                         f"({' vs '.join(seen)}); an adaptive round appends to one physics")
    return PhysicsConfig(**json.loads(seen[0])) if seen else PhysicsConfig()


def collect_adaptive(*, out, config: CollectConfig, score_fn: ScoreFn, primitive: str,
                     progress: bool = False) -> CollectSummary:
    """Append one adaptive run (config.observations units, K proposals each) to dataset `out`.

    Runs in this process (the score function is usually a model in memory)."""
    import time

    from tqdm import tqdm

    stored = {**run_config(config), "adaptive_primitive": primitive}
    done = _existing_run(out=out, config=stored)
    if done is not None:  # a resumed training repeats its round: never collect the same units twice
        return CollectSummary(out=str(out), run=done, units_written=0, units_skipped=config.observations,
                              units_failed=0, interactions=0, positives=0, invalid=0, wall_time=0.0)
    with DatasetWriter(root=out, kind="adaptive", config=stored, resume=False) as writer:
        runner = UnitRunner(config)
        tasks = unit_tasks(config)
        t0, n_int, n_pos, n_inv, n_units, n_failed = time.perf_counter(), 0, 0, 0, 0, 0
        writer.log(f"adaptive start: {len(tasks)} units, primitive {primitive}")

        def propose(task, obs):
            rng = np.random.default_rng([config.seed, task.index, 1 << 20])
            return propose_adaptive(observation=obs, score_fn=score_fn, primitive=primitive,
                                    n=config.interactions, rng=rng)

        for task in tqdm(tasks, unit="obs", disable=not progress):
            unit, records = None, []
            for event in runner.run_unit(task, propose=propose):
                if event[0] == "observation":
                    unit = event[1]
                else:
                    records.append(event[2])
            entry = writer.write_unit(task=task, split=config.split, observation=unit.observation, records=records,
                                      status=unit.status, part_kinds=part_kind_chars(task.spec))
            n_units += 1
            n_failed += unit.status != "ok"
            n_int, n_pos, n_inv = n_int + entry.n, n_pos + entry.labels.count("p"), n_inv + entry.labels.count("x")
        wall = time.perf_counter() - t0
        writer.log(f"adaptive finished: {n_int} interactions ({n_pos} positive) in {wall:.1f} s")
        return CollectSummary(out=str(out), run=writer.run, units_written=n_units - n_failed, units_skipped=0,
                              units_failed=n_failed, interactions=n_int, positives=n_pos, invalid=n_inv, wall_time=wall)
