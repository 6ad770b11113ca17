"""Can this encoder tell a door or drawer from the carcass at all? (2026-12-17, session 11; RESULTS.md)

Run from the repo root:

  python models/experiments/segmentation_2026-12-17/segment.py frozen TRAIN_CLOUDS TEST_CLOUDS
      the release's encoder frozen; an MLP on its invariant features (256 points of each of
      TRAIN_CLOUDS training clouds, all 2048 points encoded) learns fixed / door / drawer;
  python models/experiments/segmentation_2026-12-17/segment.py release|fresh|wide MINUTES TEST_CLOUDS
      the encoder itself trained for MINUTES of wall time (one thread) on that segmentation
      alone, 8 clouds of 1024 points a step: from the release's weights, from fresh ones (the same
      architecture), or fresh and wider (widths 32, out 64, k 24);
  python models/experiments/segmentation_2026-12-17/segment.py report SEGMENTER TEST_CLOUDS
      the figures below for a saved segmenter (or a package checkpoint with a part-kind head,
      train.part_kind_steps: session 12's models/eqvafford_pushpull_z_part_kind/checkpoint.pt);
      (report and prior take --power=X anywhere: the map x P(kind)^X, default 1; prior also
      --setting=z|so3, default z, and --clearance: evaluate --clearance's check of the proposals)
  python models/experiments/segmentation_2026-12-17/segment.py prior SEGMENTER SPLIT EPISODES [TASK ...]
      evaluate's task success (z, seed 0: the release's episodes) with the release's map
      multiplied by a trained segmenter's P(the task's part kind) before the top point is taken
      (SEGMENTER: a file the training modes save, segmenter_MODE.pt); the release is unchanged;
  python models/experiments/segmentation_2026-12-17/segment.py density SPLIT CLOUDS
      the release's critic AUC / balanced F1 on the held-out trials and where its top point lies,
      with each cloud's 2048 points against 1024 of them (the trial points kept, a random fill, as
      the training loader subsamples).

Per-point labels are the observation's part_kind (ground truth): supervision for a diagnostic,
never a policy input. Figures: per-point recall of each class on the first TEST_CLOUDS held-out
clouds of each split (z), also over the clouds where a random push succeeded (a part open); and,
per task, over the clouds where a random trial of the task succeeded on a part of its kind, how
often the release's top point is on that kind, on the carcass, and at a handle of that kind
(`../handles_2026-12-17/handles.py`'s rule), unweighted and with the map multiplied by the
head's P(kind).
"""
import copy
import json
import sys
import time

import numpy as np
import torch
from torch import nn

import eqv_planner.evaluate as ev
from eqv_planner.clearance import ClearanceConfig
from eqv_planner.data.dataset import Dataset
from eqv_planner.learning.checkpoint import load_checkpoint
from eqv_planner.learning.common import mlp
from eqv_planner.learning.eqvafford import EqvAfford, EqvAffordConfig
from eqv_planner.observation import PART_KINDS, Observation
from eqv_planner.policy import Policy
from eqv_planner.primitives import PRIMITIVES

sys.path.insert(0, "models/experiments/handles_2026-12-17")
import handles  # noqa: E402  (the handle rule of the session before)

RELEASE = "models/eqvafford_pushpull_z/checkpoint.pt"
HERE = "models/experiments/segmentation_2026-12-17"


def training_clouds(seed):
    ds = Dataset("data/pushpull_z")
    entries = [e for e in ds.entries if e.setting == "z"]
    return ds, entries, np.random.default_rng(seed)


def right_kind_clouds(observation, inter, primitive, k):
    """Did a random trial of `primitive` succeed on a part of kind k? (Only such clouds count.)"""
    return bool((inter["success"] & (inter["primitive"] == PRIMITIVES.index(primitive))
                 & (observation.part_kind[inter["point_index"]] == k)).any())


def kind_head(width):
    """The per-point fixed / door / drawer head on `width` invariant features."""
    return mlp([width, 128, 64, 3])


def tally(t, observation, i, k, prefix=""):
    """Count the top point i (on kind k's part, on the carcass) into t[prefix + ...]."""
    t[prefix + "right_kind"] += int(observation.part_kind[i] == k)
    t[prefix + "fixed"] += int(observation.part_kind[i] == 0)


def segmenter_probs(encoder, head):
    """observation -> (N, 3) P(fixed, door, drawer) of a segmenter (encoder, head)."""
    return lambda o: torch.softmax(head(encoder(torch.as_tensor(o.p_W[None], dtype=torch.float32))[0][0]), -1).numpy()


def report(kind_probs, test_clouds, tag, power=1.0):
    """kind_probs(observation) -> (N, 3) P(fixed, door, drawer). Prints the recall and top-point
    figures, the weighted ones for the map x P(kind)^power."""
    policy = Policy.from_checkpoint(RELEASE)
    for split in ("test_shapes", "test_cats"):
        conf, conf_open = np.zeros((3, 3), int), np.zeros((3, 3), int)
        tops = {t: {"clouds": 0, "right_kind": 0, "weighted_right_kind": 0, "fixed": 0, "weighted_fixed": 0,
                    "handle": 0, "weighted_handle": 0} for t in ev.TASKS}
        for _, o, inter in ev.held_out_units(data=f"data/heldout_{split}", setting="z", max_units=test_clouds):
            if not o.movable.any():
                continue
            with torch.no_grad():
                P = kind_probs(o)
            np.add.at(conf, (o.part_kind, P.argmax(1)), 1)
            if (inter["success"] & (inter["primitive"] == PRIMITIVES.index("pushing"))).any():
                np.add.at(conf_open, (o.part_kind, P.argmax(1)), 1)
            enc = policy.encode(o)
            handle = handles.handle_points(o, o.part_id > 0)
            for task, (primitive, kind) in ev.TASKS.items():
                k = PART_KINDS.index(kind)
                if not right_kind_clouds(o, inter, primitive, k):
                    continue
                a = policy.affordance(enc, primitive)
                i0, i1 = int(np.argmax(a)), int(np.argmax(a * P[:, k] ** power))
                t = tops[task]
                t["clouds"] += 1
                tally(t, o, i0, k)
                tally(t, o, i1, k, "weighted_")
                t["handle"] += int(handle[i0] and o.part_kind[i0] == k)
                t["weighted_handle"] += int(handle[i1] and o.part_kind[i1] == k)
        recall = lambda c: (c.diagonal() / np.maximum(c.sum(1), 1)).round(3).tolist()  # noqa: E731
        print(json.dumps({"probe": tag, "power": power, "split": split, "confusion": conf.tolist(), "recall": recall(conf),
                          "recall_push_success_clouds": recall(conf_open), "top_points": tops}), flush=True)


def frozen(train_clouds, test_clouds):
    policy = Policy.from_checkpoint(RELEASE)
    ds, entries, rng = training_clouds(0)
    F, Y = [], []
    for j in rng.choice(len(entries), size=min(train_clouds, len(entries)), replace=False):
        o = ds.load(entries[j]).observation
        f = policy.encode(o).per_point[0][0]
        sel = rng.choice(len(o.p_W), size=256, replace=False)
        F.append(f[sel])
        Y.append(torch.as_tensor(o.part_kind[sel].astype(np.int64)))
    F, Y = torch.cat(F), torch.cat(Y)
    head = kind_head(F.shape[1])
    opt = torch.optim.Adam(head.parameters(), 1e-3, weight_decay=1e-5)
    for step in range(3000):
        b = torch.randint(len(F), (4096,))
        loss = nn.functional.cross_entropy(head(F[b]), Y[b])
        opt.zero_grad()
        loss.backward()
        opt.step()
    print(json.dumps({"probe": "frozen", "train_clouds": train_clouds, "final_loss": float(loss.detach())}))
    head.eval()
    report(lambda o: torch.softmax(head(policy.encode(o).per_point[0][0]), -1).numpy(), test_clouds, "frozen")


def trained(mode, minutes, test_clouds):
    release, _ = load_checkpoint(path=RELEASE)
    cfg = copy.deepcopy(release.config)
    if mode == "wide":
        cfg.encoder.widths, cfg.encoder.out_width, cfg.encoder.k = [32, 32, 32], 64, 24
    encoder = (release if mode == "release" else EqvAfford(cfg)).encoder.train()
    head = kind_head(3 * cfg.encoder.out_width)
    opt = torch.optim.Adam(list(encoder.parameters()) + list(head.parameters()), 1e-3, weight_decay=1e-5)
    ds, entries, rng = training_clouds(1)
    t0, step, losses = time.time(), 0, []
    while time.time() - t0 < minutes * 60:
        obs = [ds.load(entries[j]).observation for j in rng.choice(len(entries), 8, replace=False)]
        idx = [rng.choice(len(o.p_W), 1024, replace=False) for o in obs]
        points = torch.as_tensor(np.stack([o.p_W[i] for o, i in zip(obs, idx)]), dtype=torch.float32)
        y = torch.as_tensor(np.stack([o.part_kind[i] for o, i in zip(obs, idx)]).astype(np.int64))
        loss = nn.functional.cross_entropy(head(encoder(points)[0]).reshape(-1, 3), y.reshape(-1))
        opt.zero_grad()
        loss.backward()
        opt.step()
        step += 1
        losses.append(float(loss.detach()))
    print(json.dumps({"probe": mode, "minutes": minutes, "steps": step,
                      "loss_mean_last_100": round(float(np.mean(losses[-100:])), 4)}), flush=True)
    encoder.eval()
    head.eval()
    torch.save({"mode": mode, "steps": step, "config": cfg.to_dict(), "encoder": encoder.state_dict(),
                "head": head.state_dict()}, f"{HERE}/segmenter_{mode}.pt")
    report(segmenter_probs(encoder, head), test_clouds, mode)


def load_segmenter(path):
    saved = torch.load(path, weights_only=True)
    model = EqvAfford(EqvAffordConfig.from_dict(saved["config"]))
    encoder = model.encoder
    encoder.load_state_dict(saved["encoder"])
    head = kind_head(3 * model.config.encoder.out_width)
    head.load_state_dict(saved["head"])
    return encoder.eval(), head.eval()


class KindPriorPolicy(Policy):
    """The release's policy, its map multiplied by the segmenter's P(kind) of the observed cloud."""

    def __init__(self, model, encoder, head, power):
        super().__init__(model)
        self.kind_probs, self.power, self.kind, self.p_kind = segmenter_probs(encoder, head), power, None, None

    @torch.no_grad()
    def encode(self, observation):
        self.p_kind = self.kind_probs(observation)
        return super().encode(observation)

    def affordance(self, enc, primitive):
        return super().affordance(enc, primitive) * self.p_kind[:, PART_KINDS.index(self.kind)] ** self.power


def prior(segmenter, split, episodes, tasks, *, power, setting, clearance):
    model, _ = load_checkpoint(path=RELEASE)
    policy = KindPriorPolicy(model, *load_segmenter(segmenter), power)
    for task in tasks or list(ev.TASKS):
        policy.kind = ev.TASKS[task][1]
        t0 = time.time()
        r = ev.task_success(policy=policy, split=split, setting=setting, task=task, episodes=episodes, seed=0,
                            clearance=clearance)
        print(json.dumps({"probe": "prior", "power": power, "setting": setting, "clearance": clearance is not None,
                          "segmenter": segmenter, "task": task, "split": split, "rate": r["rate"],
                          "successes": r["successes"], "episodes": r["episodes"], "outcomes": r["outcomes"],
                          "wall_s": round(time.time() - t0)}), flush=True)


def subsample(o, inter, n, rng):
    """The cloud cut to n points, the trials' points kept (as the training loader does)."""
    need = np.unique(inter["point_index"])
    fill = rng.choice(np.setdiff1d(np.arange(len(o.p_W)), need), size=max(n - need.size, 0), replace=False)
    keep = np.sort(np.concatenate([need, fill]))
    remap = np.full(len(o.p_W), -1)
    remap[keep] = np.arange(keep.size)
    arrays = {k: (v[keep] if getattr(v, "shape", ())[:1] == (len(o.p_W),) else v) for k, v in o.to_arrays().items()}
    return Observation.from_arrays(arrays), {**inter, "point_index": remap[inter["point_index"]]}


def density(split, clouds):
    policy = Policy.from_checkpoint(RELEASE)
    rng = np.random.default_rng(0)
    sizes = (2048, 1024)
    trials = {n: {t: ([], []) for t in ev.TASKS} for n in sizes}
    tops = {n: {t: {"clouds": 0, "right_kind": 0, "fixed": 0} for t in ev.TASKS} for n in sizes}
    for entry, o, inter in ev.held_out_units(data=f"data/heldout_{split}", setting="z", max_units=clouds):
        for n in sizes:
            sub, it = subsample(o, inter, n, rng) if n < len(o.p_W) else (o, inter)
            enc = policy.encode(sub)
            for task, (s, y) in ev._task_trials(policy, enc, entry, it).items():
                trials[n][task][0].append(s)
                trials[n][task][1].append(y)
            for task, (primitive, kind) in ev.TASKS.items():
                k = PART_KINDS.index(kind)
                if right_kind_clouds(sub, it, primitive, k):
                    tops[n][task]["clouds"] += 1
                    tally(tops[n][task], sub, int(np.argmax(policy.affordance(enc, primitive))), k)
    out = {"probe": "density", "split": split, "clouds": clouds}
    for n in sizes:
        out[n] = {}
        for task in ev.TASKS:
            s, y = (np.concatenate(x) for x in trials[n][task])
            a = ev.auc(s, y)
            out[n][task] = {"auc": None if a is None else round(a, 3),
                            "f1": round(float(ev.balanced_f1(*ev._f1_counts(s, y))), 3), "top_point": tops[n][task]}
    print(json.dumps(out))


if __name__ == "__main__":
    torch.manual_seed(0)
    torch.set_num_threads(1)
    options = {k: v for k, _, v in (a[2:].partition("=") for a in sys.argv[2:] if a.startswith("--"))}
    mode, args = sys.argv[1], [a for a in sys.argv[2:] if not a.startswith("--")]
    power = float(options.get("power", 1.0))
    if mode == "frozen":
        frozen(int(args[0]), int(args[1]))
    elif mode in ("release", "fresh", "wide"):
        trained(mode, float(args[0]), int(args[1]))
    elif mode == "report":
        if "format" in torch.load(args[0], weights_only=True):  # a package checkpoint with its head
            model, _ = load_checkpoint(path=args[0])
            report(model.part_kind_probs, int(args[1]), args[0], power)
        else:
            encoder, head = load_segmenter(args[0])
            report(segmenter_probs(encoder, head), int(args[1]), args[0], power)
    elif mode == "prior":
        prior(args[0], ev.CLI_SPLITS.get(args[1], args[1]), int(args[2]), args[3:], power=power,
              setting=options.get("setting", "z"), clearance=ClearanceConfig() if "clearance" in options else None)
    elif mode == "density":
        with torch.no_grad():
            density(args[0], int(args[1]))
    else:
        sys.exit(__doc__)
