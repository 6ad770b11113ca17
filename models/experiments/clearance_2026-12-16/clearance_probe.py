"""How the clearance check's verdicts match Drake's labels of random trials on held-out clouds:
per margin pair, the share flagged of successful pushes/pulls, of valid failures, of trials in
collision at the start and of pushes with unexpected contact.

    .venv/bin/python models/experiments/clearance_2026-12-16/clearance_probe.py data/heldout_test_shapes 1000
"""
import collections
import itertools
import sys

from eqv_planner.clearance import ClearanceConfig, blocked
from eqv_planner.data.dataset import Dataset
from eqv_planner.data.records import REASONS
from eqv_planner.primitives import PRIMITIVES

ds = Dataset(sys.argv[1])
units = [ds.load(e) for e in ds.entries[:int(sys.argv[2])]]
for margin, sweep_margin in itertools.product([0.005, 0.01, 0.015, 0.02], [0.0, 0.003, 0.005]):
    config = ClearanceConfig(margin=margin, sweep_margin=sweep_margin)
    primitives = ("pushing", "pulling") if sweep_margin == 0 else ("pushing",)  # pulls are not swept
    n, flagged = collections.Counter(), collections.Counter()
    for u in units:
        it = u.interactions
        for k in range(len(it["valid"])):
            primitive = PRIMITIVES[it["primitive"][k]]
            if primitive not in primitives:
                continue
            key = (primitive, "success" if it["success"][k] else "failure" if it["valid"][k] else REASONS[it["reason"][k]])
            n[key] += 1
            flagged[key] += int(blocked(p_W=u.observation.p_W, point_W=it["p_W"][k], R_WG=it["R_WG"][k][None],
                                        primitive=primitive, config=config)[0])
    print(f"margin {margin} sweep_margin {sweep_margin} | " + " | ".join(
        p + " " + " ".join(f"{w}={flagged[(p, w)] / max(n[(p, w)], 1):.3f}"
                           for w in ("success", "failure", "start_pose_in_collision", "unexpected_contact")
                           if n[(p, w)]) for p in primitives), flush=True)
