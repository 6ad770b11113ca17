"""Which part-kind head, power and gate to run in episodes, chosen on held-out clouds (session 13).

Run from the repo root:

  python models/experiments/kind_gate_2026-12-17/gate.py cache CHECKPOINT OUT.npz [CLOUDS]
      over the first CLOUDS (default 300) held-out clouds of each split (data/heldout_SPLIT, z)
      that show a door or drawer: the policy's map for pushing and pulling, the head's
      P(fixed, door, drawer), the labels and the handle points, per point;
  python models/experiments/kind_gate_2026-12-17/gate.py score OUT.npz [OUT.npz ...]
      no network: the selection score of session 11's rule (segmentation_2026-12-17/RESULTS.md
      3b) for each power X of map x P(kind)^X and each gate G: the prior applies only to a cloud
      with at least G points whose P(the task's kind) >= 0.5; elsewhere the map alone (the head
      sees no part of the kind, and its P is then noise that moves the top point at random).

The score counts, over both splits, the clouds where a random trial of the task succeeded on a
part of its kind, and in them the top points on the task's kind for pushes and at a handle of the
task's kind for pulls (pulls succeed there: 62-83 %, against 0-18 % elsewhere on the part).
Labels and handles are ground truth: a diagnostic that chooses, never a policy input.
"""
import json
import sys

import numpy as np
import torch

import eqv_planner.evaluate as ev
from eqv_planner.observation import PART_KINDS
from eqv_planner.policy import Policy
from eqv_planner.primitives import PRIMITIVES

sys.path.insert(0, "models/experiments/handles_2026-12-17")
import handles  # noqa: E402

SPLITS = ("test_shapes", "test_cats")
POWERS = (0.0, 0.125, 0.25, 0.5, 1.0)
GATES = (0, 10, 25, 50, 100, 200)


def cache(checkpoint, out, clouds=300):
    policy = Policy.from_checkpoint(checkpoint)
    arrays = {}
    for split in SPLITS:
        rows = {k: [] for k in ("push", "pull", "probs", "kind", "handle", "ok", "cloud")}
        for c, (_, o, inter) in enumerate(ev.held_out_units(data=f"data/heldout_{split}", setting="z",
                                                            max_units=clouds)):
            if not o.movable.any():
                continue
            with torch.no_grad():
                enc = policy.encode(o)
                rows["push"].append(policy.affordance(enc, "pushing"))
                rows["pull"].append(policy.affordance(enc, "pulling"))
                rows["probs"].append(policy.model.part_kind_probs(o))
            rows["kind"].append(o.part_kind)
            rows["handle"].append(handles.handle_points(o, o.part_id > 0))
            # (4,) did a random trial of each task succeed on a part of its kind?
            rows["ok"].append([bool((inter["success"] & (inter["primitive"] == PRIMITIVES.index(p))
                                     & (o.part_kind[inter["point_index"]] == PART_KINDS.index(k))).any())
                               for p, k in ev.TASKS.values()])
            rows["cloud"].append(np.full(len(o.p_W), c))
        for k, v in rows.items():
            arrays[f"{split}/{k}"] = np.asarray(v) if k == "ok" else np.concatenate(v)
    np.savez_compressed(out, **arrays)
    print(f"{out}: {sum(len(np.unique(arrays[f'{s}/cloud'])) for s in SPLITS)} clouds")


def tops(z, split, power, gate):
    """{task: (counted clouds, top points on the kind / at its handle)} for one split."""
    cloud = z[f"{split}/cloud"]
    starts = np.flatnonzero(np.r_[True, cloud[1:] != cloud[:-1]])
    ends = np.r_[starts[1:], len(cloud)]
    out = {}
    for t, (task, (primitive, kind)) in enumerate(ev.TASKS.items()):
        k = PART_KINDS.index(kind)
        n = hit = 0
        for j, (a, b) in enumerate(zip(starts, ends)):
            if not z[f"{split}/ok"][j, t]:
                continue
            m = z[f"{split}/{primitive[:4]}"][a:b]
            p = z[f"{split}/probs"][a:b, k]
            if power and (p >= 0.5).sum() >= gate:
                m = m * p ** power
            i = int(np.argmax(m))
            on = z[f"{split}/kind"][a:b][i] == k
            hit += int(on and (primitive == "pushing" or z[f"{split}/handle"][a:b][i]))
            n += 1
        out[task] = (n, hit)
    return out


def score(paths):
    for path in paths:
        z = dict(np.load(path))
        for power in POWERS:
            for gate in (GATES if power else (0,)):
                per = {s: tops(z, s, power, gate) for s in SPLITS}
                push = sum(per[s][t][1] for s in SPLITS for t in ev.TASKS if t.startswith("push"))
                pull = sum(per[s][t][1] for s in SPLITS for t in ev.TASKS if t.startswith("pull"))
                print(json.dumps({"cache": path, "power": power, "gate": gate, "pushes_on_kind": push,
                                  "pulls_at_handle": pull, "score": push + pull,
                                  "per_task": {s: {t: f"{h}/{n}" for t, (n, h) in per[s].items()} for s in SPLITS}}),
                      flush=True)


if __name__ == "__main__":
    torch.manual_seed(0)
    torch.set_num_threads(1)
    mode, args = sys.argv[1], sys.argv[2:]
    if mode == "cache":
        cache(args[0], args[1], int(args[2]) if len(args) > 2 else 300)
    elif mode == "score":
        score(args)
    else:
        sys.exit(__doc__)
