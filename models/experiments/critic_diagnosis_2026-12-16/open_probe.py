# (models/experiments/critic_diagnosis_2026-12-16; run from the repo root with .venv/bin/python)
"""Do the encoder's per-point invariant features tell an open part from a closed one?
Linear (logistic) probe on f_inv at movable points: train on training-shape clouds, AUC on
held-out clouds. Label: the point's part is open by more than 10 % of its range."""
import sys, functools
import numpy as np, torch
torch.set_num_threads(2)
from eqv_planner.evaluate import auc
from eqv_planner.policy import Policy
from eqv_planner.data.dataset import Dataset
from eqv_planner.objects import ObjectSpec
from eqv_planner.objects.build import build_object

@functools.lru_cache(maxsize=None)
def parts(family, seed):
    m = build_object(spec=ObjectSpec(family=family, seed=seed))
    return [(p.joint_name, p.lower, p.upper) for p in m.movable_parts]

def feats(policy, root, n_units, per=40, seed=0):
    ds = Dataset(root); rng = np.random.default_rng(seed); X, Y = [], []
    for e in sorted(ds.entries, key=lambda e: (e.run, e.unit))[:n_units]:
        obs = ds.load(e).observation
        mv = np.flatnonzero(obs.joint_id >= 0)
        if mv.size == 0: continue
        o = obs.meta["object"]; P = parts(o["family"], o["seed"]); q = obs.meta["q"]
        frac = np.array([(q[n] - lo) / (hi - lo) for n, lo, hi in P])
        pick = rng.choice(mv, size=min(per, mv.size), replace=False)
        with torch.no_grad():
            f = policy.encode(obs).per_point[0][0].numpy()
        X.append(f[pick]); Y.append(frac[obs.joint_id[pick]] > 0.1)
    return np.concatenate(X), np.concatenate(Y)

for ck in sys.argv[1:]:
    pol = Policy.from_checkpoint(ck)
    Xtr, ytr = feats(pol, "data/pushpull_z", 300)
    Xte, yte = feats(pol, "data/heldout_test_shapes", 200, seed=1)
    mu, sd = Xtr.mean(0), Xtr.std(0) + 1e-6
    A = torch.tensor((Xtr - mu) / sd, dtype=torch.float32); y = torch.tensor(ytr, dtype=torch.float32)
    w = torch.zeros(A.shape[1], requires_grad=True); b = torch.zeros(1, requires_grad=True)
    opt = torch.optim.LBFGS([w, b], max_iter=200)
    def closure():
        opt.zero_grad(); l = torch.nn.functional.binary_cross_entropy_with_logits(A @ w + b, y) + 1e-3 * (w * w).sum(); l.backward(); return l
    opt.step(closure)
    with torch.no_grad():
        s_tr = (A @ w + b).numpy(); s_te = (torch.tensor((Xte - mu) / sd, dtype=torch.float32) @ w + b).numpy()
    print(ck, f"open share {ytr.mean():.2f}/{yte.mean():.2f}", f"probe AUC train {auc(s_tr, ytr):.3f} held-out {auc(s_te, yte):.3f}", flush=True)
