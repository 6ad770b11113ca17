"""Can a head on the release's frozen invariant features tell fixed / door / drawer points apart?

    .venv/bin/python models/experiments/clearance_2026-12-16/part_kind_probe.py 400
"""
import sys, time
import numpy as np, torch
from torch import nn
from eqv_planner.data.dataset import Dataset
from eqv_planner.policy import Policy
from eqv_planner.learning.common import mlp
from eqv_planner.primitives import PRIMITIVES
torch.set_num_threads(1); torch.manual_seed(0)
pol = Policy.from_checkpoint("models/eqvafford_pushpull_z/checkpoint.pt"); model = pol.model
rng = np.random.default_rng(0)
def feats(ds, n, sub):
    X, Y, A, K = [], [], [], []
    es = [ds.entries[i] for i in rng.choice(len(ds.entries), min(n, len(ds.entries)), replace=False)]
    for e in es:
        obs = ds.load(e).observation
        with torch.no_grad():
            enc = model.encode_observation(obs)
            f = model.invariant_features(enc)[0]
            aff = {p: model.affordance(enc, torch.tensor([PRIMITIVES.index(p)]))[0].numpy() for p in ("pushing", "pulling")}
        idx = rng.choice(len(obs.p_W), sub, replace=False) if sub else np.arange(len(obs.p_W))
        X.append(f[idx].numpy()); Y.append(obs.part_kind[idx].astype(int)); A.append({p: a[idx] for p, a in aff.items()})
    return X, Y, A
t = time.time()
tr = Dataset("data/pushpull_z"); tr = tr.select(lambda e: e.split == "train")
Xtr, Ytr, _ = feats(tr, int(sys.argv[1]), 256)
Xte, Yte, Ate = feats(Dataset("data/heldout_test_shapes"), 200, 0)
Xtc, Ytc, Atc = feats(Dataset("data/heldout_test_cats"), 200, 0)
print("encoded", time.time() - t, flush=True)
X = torch.tensor(np.concatenate(Xtr)); Y = torch.tensor(np.concatenate(Ytr))
print("class shares", np.bincount(Y.numpy(), minlength=3) / len(Y))
D = X.shape[1]; head = mlp([D, 128, 64, 3]); opt = torch.optim.Adam(head.parameters(), 1e-3, weight_decay=1e-5)
for it in range(3000):
    i = torch.randint(len(X), (1024,))
    loss = nn.functional.cross_entropy(head(X[i]), Y[i]); opt.zero_grad(); loss.backward(); opt.step()
    if it % 1000 == 0: print(it, float(loss.detach()), flush=True)
def auc(s, y):
    o = np.argsort(s); r = np.empty(len(s)); r[o] = np.arange(len(s)); P = y.sum(); N = len(y) - P
    return (r[y].sum() - P * (P - 1) / 2) / max(P * N, 1)
for name, Xs, Ys, As in (("test shapes", Xte, Yte, Ate), ("test cats", Xtc, Ytc, Atc)):
    with torch.no_grad():
        Pr = [torch.softmax(head(torch.tensor(x)), -1).numpy() for x in Xs]
    acc = np.mean(np.concatenate([p.argmax(1) == y for p, y in zip(Pr, Ys)]))
    print(name, "accuracy", round(acc, 3))
    for k, kind in ((1, "door"), (2, "drawer")):
        aucs, hit_a, hit_k, hit_ak, n = [], 0, 0, 0, 0
        for p, y, a in zip(Pr, Ys, As):
            t = y == k
            if not t.any() or t.all(): continue
            n += 1; aucs.append(auc(p[:, k], t))
            for prim in ("pushing",):
                hit_a += t[np.argmax(a[prim])]; hit_k += t[np.argmax(p[:, k])]; hit_ak += t[np.argmax(a[prim] * p[:, k])]
        print(f"  {kind}: clouds {n}, per-cloud AUC {np.mean(aucs):.3f}, top point of that kind: affordance {hit_a/n:.2f}, head {hit_k/n:.2f}, affordance x head {hit_ak/n:.2f}")
