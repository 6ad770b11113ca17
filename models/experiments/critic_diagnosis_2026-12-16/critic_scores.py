# (models/experiments/critic_diagnosis_2026-12-16; run from the repo root with .venv/bin/python)
"""Critic scores on a dataset's trials, by class: valid positive / valid negative / invalid by
reason, per task; AUC of valid positives vs valid negatives (ranking, what best-of-K uses)."""
import json, sys
import numpy as np, torch
torch.set_num_threads(int(__import__("os").environ.get("THREADS", "2")))
from eqv_planner.policy import Policy
from eqv_planner.evaluate import auc, held_out_units
from eqv_planner.data.records import PRIMITIVES
from eqv_planner.rollout import REASONS

policy = Policy.from_checkpoint(sys.argv[1])
groups = {}
with torch.no_grad():
    for entry, obs, inter in held_out_units(data=sys.argv[2], setting="z", max_units=int(sys.argv[3])):
        if len(sys.argv) > 4 and all(abs(v) < 1e-3 for v in obs.meta["q"].values()): continue
        enc = policy.encode(obs)
        n = len(inter["valid"])
        prim = torch.as_tensor(inter["primitive"].astype(np.int64))
        s = policy.model.score(enc, torch.zeros(n, dtype=torch.long), torch.as_tensor(inter["point_index"]),
                               torch.as_tensor(inter["R_WG"], dtype=torch.float32), prim).numpy()
        for i in range(n):
            kind = {"d": "door", "r": "drawer"}.get(entry.kinds[i], "other")
            p = PRIMITIVES[inter["primitive"][i]]
            if inter["valid"][i]:
                cls = "pos" if inter["success"][i] else "neg"
            else:
                cls = REASONS[inter["reason"][i]]
            groups.setdefault((p, kind), {}).setdefault(cls, []).append(float(s[i]))
for (p, kind), g in sorted(groups.items()):
    line = {c: (len(v), round(float(np.mean(v)), 3), round(float(np.mean(np.array(v) > 0.5)), 2)) for c, v in sorted(g.items())}
    print(p, kind, "AUC pos/neg", auc(np.r_[g.get("pos", []), g.get("neg", [])], np.r_[np.ones(len(g.get("pos", [])), bool), np.zeros(len(g.get("neg", [])), bool)]), json.dumps(line))
