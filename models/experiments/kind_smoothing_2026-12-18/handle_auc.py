"""Post hoc (kind_smoothing RULE.md): P(drawer) at drawer handles against door handles, raw and
smoothed, on the pull-drawer draws of seed 2 (60 episodes). Usage: handle_auc.py SPLIT"""
import json, sys
import numpy as np
sys.path.insert(0, 'models/experiments/kind_smoothing_2026-12-18')
from probe import smoothed, CKPT
from eqv_planner.evaluate import task_episodes, task_specs
from eqv_planner.learning.part_kind import handle_points
from eqv_planner.observation import PART_KINDS
from eqv_planner.policy import Policy
policy = Policy.from_checkpoint(CKPT)
split = sys.argv[1]
rows = []
for ep in task_episodes(specs=task_specs(task="pull drawer", split=split), setting="z", task="pull drawer", episodes=60, seed=2):
    if not ep.observed.ok: continue
    obs = ep.observed.observation
    probs, handle = policy.model.part_kind_and_handle_probs(obs)
    h = handle_points(obs.p_W, obs.n_W, obs.part_id)
    for r in (0.0, 0.04, 0.08, 0.15):
        P = smoothed(obs.p_W, probs, r)[:, 2]
        for k in np.flatnonzero(h):
            rows.append((ep.index, r, PART_KINDS[int(obs.part_kind[k])], float(P[k]), float(handle[k])))
def auc(pos, neg):
    pos, neg = np.array(pos), np.array(neg)
    return float((pos[:, None] > neg[None, :]).mean() + 0.5 * (pos[:, None] == neg[None, :]).mean())
for r in (0.0, 0.04, 0.08, 0.15):
    dr = [p for i, rr, k, p, _ in rows if rr == r and k == 'drawer']
    do = [p for i, rr, k, p, _ in rows if rr == r and k == 'door']
    print(split, r, 'drawer handle pts', len(dr), 'mean P', np.mean(dr).round(3), '| door handle pts', len(do), 'mean P', np.mean(do).round(3), 'AUC', round(auc(dr, do), 3))
dr = [h for i, rr, k, p, h in rows if rr == 0 and k == 'drawer']; do = [h for i, rr, k, p, h in rows if rr == 0 and k == 'door']
print('P(handle) drawer', np.mean(dr).round(3), 'door', np.mean(do).round(3))
