"""Diagnostics of pulls at handles (2026-12-17; RESULTS.md). Run from the repo root:

  python models/experiments/handles_2026-12-17/handles.py protocol TASK SPLIT EPISODES [CHECKPOINT]
      where the policy's top point lies (the handle of a part of the task's kind, elsewhere on such
      a part, on a part of the other kind (handle or not), on the carcass) and the success of each;
  python models/experiments/handles_2026-12-17/handles.py oracle-handle|oracle-not-handle TASK SPLIT EPISODES [CHECKPOINT]
      evaluate --oracle-points with the candidates narrowed to the handle points of the task's
      part kind (or to its other points); episodes with fewer than 3 such points keep all of the part's.

  python models/experiments/handles_2026-12-17/handles.py map SPLIT CLOUDS [CHECKPOINT]
      no simulation: over the first CLOUDS held-out clouds of SPLIT (data/heldout_SPLIT, z), where
      the map's top point lies for pushing and for pulling (a handle, elsewhere on a door or
      drawer, the carcass), against the share of handle points; only clouds where a random trial of
      the primitive succeeded count.

  python models/experiments/handles_2026-12-17/handles.py critic SPLIT CLOUDS [CHECKPOINT]
      no simulation: where the map's top point is on the carcass, the map's value there and the
      critic's mean score of 100 actor proposals there (what the map regresses), against the same
      at the map's best point on a door or drawer: is the map off its target, or the critic fooled?
      Only clouds where a random trial of the primitive succeeded count.

A handle point: a point of a movable part standing more than 1.5 cm proud of that part's front
plane (the median of the part's observed normals; handles stand 2.5-4 cm off the front). Labels
are read from the observation (ground truth), so this is a diagnostic, never a policy.
Episodes are evaluate's (seed 0, z), so they pair with models/eval/*.json.
"""
import json
import sys

import numpy as np

import eqv_planner.evaluate as ev
from eqv_planner.learning import part_kind
from eqv_planner.observation import PART_KINDS
from eqv_planner.policy import Policy
from eqv_planner.primitives import PRIMITIVES

def handle_points(observation, mask):
    """(N,) bool: the points of `mask` that stand proud of their own part's front plane (the
    package's rule, learning/part_kind.handle_points, on the mask's points alone)."""
    return part_kind.handle_points(observation.p_W, observation.n_W, np.where(mask, observation.part_id, 0))


def held_out_clouds(policy, split, clouds):
    """(index, observation, interactions, encoding) of the first `clouds` held-out clouds of
    `split` (z) that show a door or drawer."""
    for k, (_, observation, inter) in enumerate(ev.held_out_units(data=f"data/heldout_{split}", setting="z",
                                                                    max_units=int(clouds))):
        if observation.movable.any():
            yield k, observation, inter, policy.encode(observation)


def succeeded(inter, primitive):
    """Did one of a held-out cloud's random trials of `primitive` succeed? Only such clouds count
    in the map and critic figures: in the others (a closed object, for pushes) no point is right."""
    return bool((inter["success"] & (inter["primitive"] == PRIMITIVES.index(primitive))).any())


def where(observation, i, kind):
    if observation.part_id[i] <= 0:
        return "fixed"
    on_handle = handle_points(observation, observation.part_id == observation.part_id[i])[i]
    label = "handle" if on_handle else "part"
    return label if observation.part_kind[i] == PART_KINDS.index(kind) else "other_kind_" + label


def main(mode, task, split, episodes, checkpoint="models/eqvafford_pushpull_z/checkpoint.pt"):
    kind = ev.TASKS[task][1]
    policy = Policy.from_checkpoint(checkpoint)
    decide, execute = policy.decide, ev.execute
    labels, outcomes, narrowed = [], [], 0

    def decide_spy(*, observation, candidates=None, **kw):
        nonlocal narrowed
        if candidates is not None and mode.startswith("oracle-"):
            handle = handle_points(observation, candidates)
            keep = handle if mode == "oracle-handle" else candidates & ~handle
            if keep.sum() >= 3:
                candidates, narrowed = keep, narrowed + 1
        ranked = decide(observation=observation, candidates=candidates, **kw)
        labels.append(where(observation, ranked[0].point_index, kind))
        return ranked

    def execute_spy(**kw):
        outcome = execute(**kw)
        outcomes.append(bool(outcome.success and outcome.target_kind == kind))
        return outcome

    policy.decide, ev.execute = decide_spy, execute_spy
    r = ev.task_success(policy=policy, split=split, setting="z", task=task, episodes=int(episodes), seed=0,
                        oracle_points=mode.startswith("oracle-"))
    out = {"mode": mode, "task": task, "split": split, "checkpoint": checkpoint, "rate": r["rate"],
           "outcomes": r["outcomes"], **({"narrowed": narrowed} if mode != "protocol" else {})}
    for label in ("handle", "part", "other_kind_handle", "other_kind_part", "fixed"):
        ok = [s for w, s in zip(labels, outcomes) if w == label]
        out[label] = {"episodes": len(ok), "success": sum(ok)}
    print(json.dumps(out))


def map_tops(split, clouds, checkpoint="models/eqvafford_pushpull_z/checkpoint.pt"):
    policy = Policy.from_checkpoint(checkpoint)
    counts = {p: {"clouds": 0, "handle": 0, "part": 0, "fixed": 0} for p in ("pushing", "pulling")}
    handle_share, n = 0.0, 0
    for _, observation, inter, enc in held_out_clouds(policy, split, clouds):
        handle = handle_points(observation, observation.part_id > 0)
        for p in [p for p in counts if succeeded(inter, p)]:
            counts[p]["clouds"] += 1
            i = int(np.argmax(policy.affordance(enc, p)))
            counts[p]["handle" if handle[i] else "part" if observation.part_id[i] > 0 else "fixed"] += 1
        handle_share, n = handle_share + handle.mean(), n + 1
    print(json.dumps({"mode": "map", "split": split, "checkpoint": checkpoint, "clouds": n,
                      "handle_share": handle_share / max(n, 1), "top_point": counts}))


def map_vs_critic(split, clouds, checkpoint="models/eqvafford_pushpull_z/checkpoint.pt"):
    policy = Policy.from_checkpoint(checkpoint)
    rows = {p: [] for p in ("pushing", "pulling")}  # per cloud with a carcass top point: a_top, s_top, a_mov, s_mov
    tops = {p: [0, 0] for p in rows}  # clouds, of them with the top point on the carcass
    for k, observation, inter, enc in held_out_clouds(policy, split, clouds):
        movable = observation.movable
        if movable.all():
            continue
        for p in [p for p in rows if succeeded(inter, p)]:
            a = policy.affordance(enc, p)
            i, j = int(np.argmax(a)), int(np.flatnonzero(movable)[np.argmax(a[movable])])
            tops[p][0] += 1
            if movable[i]:
                continue
            tops[p][1] += 1
            _, s_ = policy.score_proposals(enc, point_index=np.array([i, j]), primitive=[p, p], proposals=100, seed=k)
            rows[p].append([a[i], s_[0].mean(), a[j], s_[1].mean()])
    out = {"mode": "critic", "split": split, "checkpoint": checkpoint}
    for p, r in rows.items():
        m = np.mean(r, axis=0) if r else [float("nan")] * 4
        out[p] = {"clouds": tops[p][0], "top_on_carcass": tops[p][1], "map_at_top": float(m[0]),
                  "critic_at_top": float(m[1]), "map_at_best_movable": float(m[2]),
                  "critic_at_best_movable": float(m[3]),
                  "critic_prefers_movable": float(np.mean([x[3] > x[1] for x in r])) if r else float("nan")}
    print(json.dumps(out))


if __name__ == "__main__":
    if len(sys.argv) in (4, 5) and sys.argv[1] in ("map", "critic"):
        (map_tops if sys.argv[1] == "map" else map_vs_critic)(*sys.argv[2:])
    elif len(sys.argv) in (5, 6) and sys.argv[1] in ("protocol", "oracle-handle", "oracle-not-handle"):
        main(*sys.argv[1:])
    else:
        sys.exit(__doc__)
