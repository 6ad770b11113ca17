"""The release with the clearance check, scoring 100 proposals at each of the top 10 points (the best of 1000) instead of the top point.

    .venv/bin/python models/experiments/clearance_2026-12-16/top10_points.py test_shapes   # or test_cats
"""
import sys
from eqv_planner.clearance import ClearanceConfig
from eqv_planner.evaluate import task_success, TASKS
from eqv_planner.policy import Policy
import json
class Top(Policy):
    def decide(self, **kw):
        return super().decide(**{**kw, "top_points": 10})
p = Top.from_checkpoint("models/eqvafford_pushpull_z/checkpoint.pt")
split = sys.argv[1]
out = {t: task_success(policy=p, split=split, setting="z", task=t, episodes=200, seed=0, clearance=ClearanceConfig()) for t in TASKS}
json.dump(out, open(f"models/experiments/clearance_2026-12-16/top10_points_z_{split}.json", "w"), indent=1)
for t, s in out.items(): print(t, s["rate"], s["outcomes"])
