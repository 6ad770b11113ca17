# (models/experiments/critic_batches_2026-12-16; run from the repo root with .venv/bin/python)
#   point_scores.py CHECKPOINT N_CLOUDS THREADS [DATASET]   (default data/heldout_test_shapes)
"""Per point, does the critic's best-of-K score tell movable/open points better than the map?
AUC over the points of held-out clouds (pooled), per primitive: map, critic top-5-of-16 mean, critic max of 16."""
import sys, functools
import numpy as np, torch
torch.set_num_threads(int(sys.argv[3]) if len(sys.argv) > 3 else 1)
from eqv_planner.evaluate import auc
from eqv_planner.policy import Policy
from eqv_planner.data.dataset import Dataset
from eqv_planner.objects import ObjectSpec
from eqv_planner.objects.build import build_object

@functools.lru_cache(maxsize=None)
def parts(family, seed):
    m = build_object(spec=ObjectSpec(family=family, seed=seed))
    return [(p.joint_name, p.lower, p.upper) for p in m.movable_parts]

pol = Policy.from_checkpoint(sys.argv[1]); n_units = int(sys.argv[2])
ds = Dataset(sys.argv[4] if len(sys.argv) > 4 else "data/heldout_test_shapes")
rows = {p: {"map": [], "top5": [], "max": [], "mov": [], "open": [], "top1_mov": [], "top1_open": [], "c_mov": [], "c_open": []} for p in ("pushing", "pulling")}
for e in sorted(ds.entries, key=lambda e: (e.run, e.unit))[:n_units]:
    obs = ds.load(e).observation
    o = obs.meta["object"]; P = parts(o["family"], o["seed"]); q = obs.meta["q"]
    frac = np.array([(q[n] - lo) / (hi - lo) for n, lo, hi in P] + [0.0])
    mov = obs.joint_id >= 0; opn = mov & (frac[obs.joint_id] > 0.1)
    enc = pol.encode(obs); n = len(obs.p_W)
    for prim, r in rows.items():
        a = pol.affordance(enc, prim)
        _, s = pol.score_proposals(enc, point_index=np.arange(n), primitive=[prim] * n, proposals=16, seed=0)
        s = np.sort(s, 1)
        r["map"].append(a); r["top5"].append(s[:, -5:].mean(1)); r["max"].append(s[:, -1])
        r["mov"].append(mov); r["open"].append(opn)
        r["top1_mov"].append(mov[a.argmax()]); r["top1_open"].append(opn[a.argmax()])
        r["c_mov"].append(mov[s[:, -5:].mean(1).argmax()]); r["c_open"].append(opn[s[:, -5:].mean(1).argmax()])
for prim, r in rows.items():
    c = {k: np.concatenate(v) if k in ("map", "top5", "max", "mov", "open") else np.array(v) for k, v in r.items()}
    for lab in ("mov", "open"):
        print(prim, lab, f"share {c[lab].mean():.2f}", " ".join(f"{k} AUC {auc(c[k], c[lab]):.3f}" for k in ("map", "top5", "max")))
    print(prim, f"argmax on movable: map {c['top1_mov'].mean():.2f} critic {c['c_mov'].mean():.2f}; on open: map {c['top1_open'].mean():.2f} critic {c['c_open'].mean():.2f}")
