"""The roll-aware critic (RULE.md): the shipped checkpoint's critic head trained further on
collect.py's pull trials, with distillation to the shipped critic elsewhere; every other weight
frozen. Usage: finetune.py TRIALS_DIR OUT_DIR

Writes OUT_DIR/checkpoint.pt (the student), OUT_DIR/figures.json (the gate's figures on the
held-out episodes: index % 5 == 0) and OUT_DIR/log.jsonl (the loss every 100 steps)."""
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

from eqv_planner.jsonio import write_json_atomic
from eqv_planner.learning.checkpoint import load_checkpoint, save_checkpoint
from eqv_planner.learning.common import Encoding
from eqv_planner.primitives import PRIMITIVES

CKPT = "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"
STEPS, LR, BATCH, DISTIL_WEIGHT, DISTIL_POINTS = 3000, 1e-3, 256, 1.0, 64
PULL, PUSH = PRIMITIVES.index("pulling"), PRIMITIVES.index("pushing")


def features(model, files, rng):
    """Per file: the trial point's features and the distillation samples' (points, one actor
    proposal per point and primitive, the shipped critic's logits)."""
    out = []
    for f in files:
        d = np.load(f)
        with torch.no_grad():
            enc = model.encode(torch.as_tensor(d["p_W"][None]), torch.as_tensor(d["n_W"][None]))
            f_inv, f_eqv = enc.per_point
            n = f_inv.shape[1]
            points = torch.as_tensor(rng.choice(n, size=DISTIL_POINTS, replace=False))
            cloud = torch.zeros(2 * DISTIL_POINTS, dtype=torch.long)
            point = torch.cat([points, points])
            prim = torch.tensor([PUSH] * DISTIL_POINTS + [PULL] * DISTIL_POINTS)
            z = torch.as_tensor(rng.normal(size=(2 * DISTIL_POINTS, 1, model.latent_dim)), dtype=torch.float32)
            R = model.propose(enc, cloud, point, prim, z)[:, 0]
            teacher = model.score_logits(enc, cloud, point, R, prim)
        k = int(d["k"])
        out.append({"file": f.name, "task": str(d["task"]), "index": int(d["index"]),
                    "trial_inv": f_inv[0, k], "trial_eqv": f_eqv[0, k], "R": torch.as_tensor(d["R_WG"], dtype=torch.float32),
                    "success": torch.as_tensor(d["success"]), "right_kind": d["right_kind"], "clear": d["clear"],
                    "distil_inv": f_inv[0, point], "distil_eqv": f_eqv[0, point], "distil_R": R, "distil_prim": prim,
                    "teacher": teacher})
    return out


def logits(model, inv, eqv, R, prim):
    """The critic's logits on cached point features: inv (M, D), eqv (M, C, 3), R (M, 3, 3)."""
    enc = Encoding(per_point=(inv[None], eqv[None]))
    return model.score_logits(enc, torch.zeros(len(inv), dtype=torch.long), torch.arange(len(inv)), R, prim)


def stack(rows, key):
    return torch.cat([r[key] for r in rows])


def trial_rows(rows):
    """Every trial of rows: features repeated per trial."""
    inv = torch.cat([r["trial_inv"].expand(len(r["R"]), -1) for r in rows])
    eqv = torch.cat([r["trial_eqv"].expand(len(r["R"]), -1, -1) for r in rows])
    return inv, eqv, stack(rows, "R"), stack(rows, "success").float()


def top1(model, rows):
    """Held-out episodes whose best-scored clear trial succeeds on the task's kind."""
    wins = 0
    with torch.no_grad():
        for r in rows:
            s = logits(model, r["trial_inv"].expand(len(r["R"]), -1), r["trial_eqv"].expand(len(r["R"]), -1, -1),
                       r["R"], torch.full((len(r["R"]),), PULL)).numpy()
            s = np.where(r["clear"], s, -np.inf) if r["clear"].any() else s
            j = int(np.argmax(s))
            wins += int(bool(r["success"][j]) and bool(r["right_kind"][j]))
    return wins


def auc(scores, y):
    pos, neg = scores[y > 0.5], scores[y < 0.5]
    return float((pos[:, None] > neg[None, :]).mean() + 0.5 * (pos[:, None] == neg[None, :]).mean())


def main():
    trials_dir, out_dir = Path(sys.argv[1]), Path(sys.argv[2])
    out_dir.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    model, meta = load_checkpoint(path=CKPT)
    model.eval()  # LayerNorm only in the head; the frozen encoder's batch norms keep their statistics
    files = sorted(trials_dir.glob("*.npz"))
    t0 = time.perf_counter()
    rows = features(model, files, rng)
    train = [r for r in rows if r["index"] % 5]
    held = [r for r in rows if not r["index"] % 5]
    # The shipped critic's top-1 is the executed proposal: rank 0, the first trial of each file.
    shipped_top1 = sum(int(bool(r["success"][0]) and bool(r["right_kind"][0])) for r in held)
    assert top1(model, held) == shipped_top1  # the cached features reproduce the policy's choice
    h_inv, h_eqv, h_R, h_y = trial_rows(held)
    with torch.no_grad():
        shipped_auc = auc(logits(model, h_inv, h_eqv, h_R, torch.full((len(h_R),), PULL)).numpy(), h_y.numpy())
    inv, eqv, R, y = trial_rows(train)
    d_inv, d_eqv, d_R = stack(train, "distil_inv"), stack(train, "distil_eqv"), stack(train, "distil_R")
    d_prim, d_teacher = stack(train, "distil_prim"), stack(train, "teacher")
    for p in model.parameters():
        p.requires_grad_(False)
    head = list(model.critic_head.parameters())
    for p in head:
        p.requires_grad_(True)
    opt = torch.optim.Adam(head, lr=LR)
    g = torch.Generator().manual_seed(0)
    with open(out_dir / "log.jsonl", "w") as log:
        for step in range(STEPS):
            i = torch.randint(len(R), (BATCH,), generator=g)
            j = torch.randint(len(d_R), (BATCH,), generator=g)
            bce = torch.nn.functional.binary_cross_entropy_with_logits(
                logits(model, inv[i], eqv[i], R[i], torch.full((BATCH,), PULL)), y[i])
            mse = ((logits(model, d_inv[j], d_eqv[j], d_R[j], d_prim[j]) - d_teacher[j]) ** 2).mean()
            loss = bce + DISTIL_WEIGHT * mse
            opt.zero_grad()
            loss.backward()
            opt.step()
            if step % 100 == 0 or step == STEPS - 1:
                log.write(json.dumps({"step": step, "bce": float(bce), "distil_mse": float(mse)}) + "\n")
                log.flush()
    with torch.no_grad():
        student_auc = auc(logits(model, h_inv, h_eqv, h_R, torch.full((len(h_R),), PULL)).numpy(), h_y.numpy())
        hd = [stack(held, k) for k in ("distil_inv", "distil_eqv", "distil_R", "distil_prim", "teacher")]
        err = (logits(model, *hd[:4]) - hd[4]) ** 2
        push = hd[3] == PUSH
    figures = {"files": len(files), "train_episodes": len(train), "held_out_episodes": len(held),
               "train_trials": len(R), "held_out_trials": len(h_R),
               "top1": {"shipped": shipped_top1, "student": top1(model, held)},
               "auc": {"shipped": shipped_auc, "student": student_auc},
               "held_out_distil_mse": {"pushing": float(err[push].mean()), "pulling": float(err[~push].mean())},
               "held_out_positive_share": float(h_y.mean()), "wall_time": time.perf_counter() - t0,
               "settings": {"steps": STEPS, "lr": LR, "batch": BATCH, "distil_weight": DISTIL_WEIGHT,
                            "distil_points": DISTIL_POINTS}}
    gain = figures["top1"]["student"] - figures["top1"]["shipped"]
    figures["gate"] = {"gain": gain, "needed": 0.04 * len(held), "passed": gain >= 0.04 * len(held)}
    shipped, _ = load_checkpoint(path=CKPT)
    changed = [k for k, v in model.state_dict().items() if not torch.equal(v, shipped.state_dict()[k])]
    assert changed and all(k.startswith("critic_head.") for k in changed), changed
    save_checkpoint(path=out_dir / "checkpoint.pt", model=model,
                    meta={**meta, "finetuned_critic": {"from": CKPT, "trials": str(trials_dir), **figures["settings"]}})
    write_json_atomic(out_dir / "figures.json", figures)
    print(json.dumps(figures, indent=1))


if __name__ == "__main__":
    main()
