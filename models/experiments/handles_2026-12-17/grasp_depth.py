"""Diagnostic (2026-12-17; RESULTS.md): a pull task under the protocol with the pull's grasp depth
changed at execution only (the model was trained with 1.5 cm). Run from the repo root:

  python models/experiments/handles_2026-12-17/grasp_depth.py DEPTH_M TASK SPLIT EPISODES
"""
import json
import sys

import eqv_planner.evaluate as ev
import eqv_planner.rollout as ro
from eqv_planner.policy import Policy
from eqv_planner.primitives import PrimitiveConfig

if len(sys.argv) != 5:
    sys.exit(__doc__)
depth, task, split, episodes = float(sys.argv[1]), sys.argv[2], sys.argv[3], int(sys.argv[4])
execute = ro.execute


def deeper(**kw):
    return execute(**kw, config=ro.RolloutConfig(primitive=PrimitiveConfig(grasp_depth=depth)))


ev.execute = deeper
policy = Policy.from_checkpoint("models/eqvafford_pushpull_z/checkpoint.pt")
r = ev.task_success(policy=policy, split=split, setting="z", task=task, episodes=episodes, seed=0)
print(json.dumps({"depth": depth, "task": task, "split": split, **r}))
