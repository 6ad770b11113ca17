"""Is a handle visible in the part-kind head's frozen features? (2026-12-17, session 14)

Run from the repo root:

  python models/experiments/handle_head_2026-12-17/probe.py features-train OUT.npz CLOUDS
      the shipped part-kind head's invariant features (144 per point) of the first CLOUDS training
      clouds of data/part_kind_z (the train tenth as train.py splits it), every point of a door or
      drawer and 256 random carcass points each, with handles.py's handle label;
  python models/experiments/handle_head_2026-12-17/probe.py features-heldout GATE.npz OUT.npz
      the same features for every point of the held-out clouds of a gate.py cache, in its order;
  python models/experiments/handle_head_2026-12-17/probe.py score TRAIN.npz HELDOUT.npz GATE.npz
      fits an MLP 144-64-1 on the training features (BCE, handles weighted to half the loss), then
      on the held-out clouds: its handle precision and recall at P >= 0.5, and gate.py's pull score
      (top points at a handle of the task's kind) of map x P(kind)^X [gate G] x P(handle)^Y;
  python models/experiments/handle_head_2026-12-17/probe.py score-head CHECKPOINT GATE.npz
      the same figures with the checkpoint's own handle output (train.handle_steps).

Labels are ground truth from the observation (handles.py's rule): the probe decides whether a
handle output is worth training in the package.
"""
import json
import sys

import numpy as np
import torch

import eqv_planner.evaluate as ev
from eqv_planner.data.dataset import Dataset
from eqv_planner.learning.common import observation_tensors
from eqv_planner.observation import PART_KINDS
from eqv_planner.policy import Policy

sys.path.insert(0, "models/experiments/handles_2026-12-17")
sys.path.insert(0, "models/experiments/kind_gate_2026-12-17")
import handles  # noqa: E402
from eqv_planner.train import _is_val  # noqa: E402

HEAD = "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"


def features(policy, o):
    with torch.no_grad():
        f, _ = policy.model.part_kind_head.encoder(*observation_tensors(o))
    return f[0].numpy().astype(np.float16)


def features_train(out, clouds):
    policy, rng = Policy.from_checkpoint(HEAD), np.random.default_rng(0)
    ds = Dataset("data/part_kind_z").select(lambda e: not _is_val(e))
    F, Y, M = [], [], []
    for e in ds.entries[: int(clouds)]:
        o = ds.load(e).observation
        mov = o.part_id > 0
        keep = np.flatnonzero(mov)
        fixed = np.flatnonzero(~mov)
        keep = np.sort(np.r_[keep, rng.choice(fixed, size=min(256, len(fixed)), replace=False)])
        F.append(features(policy, o)[keep])
        Y.append(handles.handle_points(o, mov)[keep])
        M.append(mov[keep])
    np.savez(out, f=np.concatenate(F), y=np.concatenate(Y), movable=np.concatenate(M))
    print(out, sum(len(y) for y in Y), "points,", int(sum(y.sum() for y in Y)), "handle points")


def features_heldout(gate_path, out):
    policy = Policy.from_checkpoint(HEAD)
    arrays = {}
    for split in ("test_shapes", "test_cats"):
        F = []
        for _, o, _ in ev.held_out_units(data=f"data/heldout_{split}", setting="z", max_units=300):
            if o.movable.any():
                F.append(features(policy, o))
        arrays[split] = np.concatenate(F)
    z = np.load(gate_path)
    assert all(len(arrays[s]) == len(z[f"{s}/cloud"]) for s in arrays), "not the gate cache's clouds"
    np.savez(out, **arrays)


def fit(train):
    torch.manual_seed(0)
    f, y = torch.as_tensor(train["f"].astype(np.float32)), torch.as_tensor(train["y"].astype(np.float32))
    net = torch.nn.Sequential(torch.nn.Linear(f.shape[1], 64), torch.nn.LeakyReLU(), torch.nn.Linear(64, 1))
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    pos = float(y.mean())
    w = torch.where(y > 0, 0.5 / pos, 0.5 / (1 - pos))
    gen = torch.Generator().manual_seed(0)
    for step in range(3000):
        idx = torch.randint(len(f), (4096,), generator=gen)
        loss = (torch.nn.functional.binary_cross_entropy_with_logits(net(f[idx])[:, 0], y[idx], reduction="none")
                * w[idx]).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    return net


def score(train_path, heldout_path, gate_path):
    net = fit(np.load(train_path))
    H, z = np.load(heldout_path), dict(np.load(gate_path))
    for s in ("test_shapes", "test_cats"):
        with torch.no_grad():
            z[f"{s}/phandle"] = torch.sigmoid(net(torch.as_tensor(H[s].astype(np.float32)))[:, 0]).numpy()
    pull_scores(z)


def score_head(checkpoint, gate_path):
    """The same figures with a checkpoint's own handle output (train.handle_steps)."""
    policy, z = Policy.from_checkpoint(checkpoint), dict(np.load(gate_path))
    for s in ("test_shapes", "test_cats"):
        P = [policy.model.part_kind_and_handle_probs(o)[1]
             for _, o, _ in ev.held_out_units(data=f"data/heldout_{s}", setting="z", max_units=300) if o.movable.any()]
        z[f"{s}/phandle"] = np.concatenate(P)
        assert len(z[f"{s}/phandle"]) == len(z[f"{s}/cloud"]), "not the gate cache's clouds"
    print(json.dumps({"checkpoint": checkpoint}))
    pull_scores(z)


def pull_scores(z):
    for s in ("test_shapes", "test_cats"):
        pred, y = z[f"{s}/phandle"] >= 0.5, z[f"{s}/handle"]
        print(json.dumps({"split": s, "handle_points": int(y.sum()), "precision": float((pred & y).sum() / pred.sum()),
                          "recall": float((pred & y).sum() / y.sum())}))
    for X, G in ((0.0, 0), (0.125, 50)):
        for Y in (0.0, 0.125, 0.25, 0.5, 1.0, 2.0):
            per = {}
            for s in ("test_shapes", "test_cats"):
                cloud = z[f"{s}/cloud"]
                starts = np.flatnonzero(np.r_[True, cloud[1:] != cloud[:-1]])
                ends = np.r_[starts[1:], len(cloud)]
                for t, (task, (primitive, kind)) in enumerate(ev.TASKS.items()):
                    if primitive != "pulling":
                        continue
                    k, n, hit = PART_KINDS.index(kind), 0, 0
                    for j, (a, b) in enumerate(zip(starts, ends)):
                        if not z[f"{s}/ok"][j, t]:
                            continue
                        m, p = z[f"{s}/pull"][a:b], z[f"{s}/probs"][a:b, k]
                        if X and (p >= 0.5).sum() >= G:
                            m = m * p ** X
                        m = m * z[f"{s}/phandle"][a:b] ** Y
                        i = int(np.argmax(m))
                        hit += int(z[f"{s}/kind"][a:b][i] == k and z[f"{s}/handle"][a:b][i])
                        n += 1
                    per[f"{s}/{task}"] = f"{hit}/{n}"
            total = sum(int(v.split("/")[0]) for v in per.values())
            print(json.dumps({"kind_power": X, "gate": G, "handle_power": Y, "pulls_at_handle": total, "per": per}))


if __name__ == "__main__":
    torch.set_num_threads(1)
    mode, args = sys.argv[1], sys.argv[2:]
    {"features-train": features_train, "features-heldout": features_heldout, "score": score,
     "score-head": score_head}[mode](*args)
