"""Critic on the held-out set: balanced F1 per task and mean score of valid negatives on fixed vs
movable parts against positives (does it tell a door from the carcass beside it?)."""
import json, sys
import numpy as np, torch
torch.set_num_threads(1)
from eqv_planner.policy import Policy
from eqv_planner.evaluate import critic_f1_per_task, held_out_units
ckpt, data = sys.argv[1], sys.argv[2]
pol = Policy.from_checkpoint(ckpt); model = pol.model
out = {"f1": {t: (round(v["f1"], 3), [round(x, 3) for x in v["ci95"]]) for t, v in critic_f1_per_task(policy=pol, data=data).items()}}
rows = []
with torch.no_grad():
    for e, obs, it in held_out_units(data=data, setting="z", max_units=400):
        enc = model.encode(torch.as_tensor(obs.p_W[None], dtype=torch.float32))
        m = len(it["point_index"])
        s = model.score(enc, torch.zeros(m, dtype=torch.long), torch.as_tensor(it["point_index"], dtype=torch.long),
                        torch.as_tensor(it["R_WG"], dtype=torch.float32), torch.as_tensor(it["primitive"], dtype=torch.long)).numpy()
        mov = obs.movable[it["point_index"]]
        for j in range(m):
            if it["valid"][j]:
                rows.append((int(it["primitive"][j]), bool(it["success"][j]), bool(mov[j]), float(s[j])))
r = np.array(rows)
for prim, name in ((0, "pushing"), (3, "pulling")):
    for lab, mv, tag in ((1, 1, "positive"), (0, 1, "negative movable"), (0, 0, "negative fixed")):
        v = r[(r[:, 0] == prim) & (r[:, 1] == lab) & (r[:, 2] == mv), 3]
        out[f"{name} {tag}"] = (len(v), round(float(v.mean()), 3), round(float((v > 0.5).mean()), 3))
print(ckpt, json.dumps(out))
