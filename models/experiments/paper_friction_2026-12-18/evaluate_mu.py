"""A counterfactual, never the protocol: the shipped policy's best cells (`evaluate --kind-prior
0.125 --kind-prior-min-points 50 --handle-prior 1 --clearance`, z, seed 0, 200 episodes per task)
with the Coulomb friction of every gripper and object surface set to MU instead of 1.0.

Where2Act's SAPIEN scenes use friction 4 on the gripper and the object (reference/where2act-
protocol.md); our benchmark uses 1.0 on both (`surface_mu`'s fixed value, the gripper SDF). Only
execution changes: the override does not shift any other draw of the shape's seed, so the clouds,
and with them the policy's decisions, are the protocol's (the control run, MU = 1, must reproduce
models/eval/eqvafford_z_*_kind_prior+clearance.json count for count).

    .venv/bin/python models/experiments/paper_friction_2026-12-18/evaluate_mu.py \
        --split train-cats --mu 4 --out models/experiments/paper_friction_2026-12-18/mu4_train-cats.json
"""
import argparse
import dataclasses
import re
import shutil
import tempfile
from pathlib import Path

import eqv_planner.evaluate as ev
import eqv_planner.gripper as gripper
from eqv_planner.assets import gripper_sdf_path
from eqv_planner.clearance import ClearanceConfig


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--split", required=True, choices=["train-cats", "test-cats"])
    ap.add_argument("--mu", type=float, required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--tasks", default=None, help="comma-separated subset of the four tasks")
    args = ap.parse_args()
    if not 0.1 <= args.mu <= 4.0:  # surface_mu's schema range
        raise SystemExit(f"--mu={args.mu}: must be in [0.1, 4.0]")

    # The gripper: a copy of its SDF folder with every mu_static / mu_dynamic set to MU.
    src = gripper_sdf_path().parent
    tmp = Path(tempfile.mkdtemp(prefix="gripper_mu_")) / src.name
    shutil.copytree(src, tmp)
    sdf = tmp / gripper_sdf_path().name
    text, n = re.subn(r"(<drake:mu_(?:static|dynamic)>)[^<]*(</drake:mu_)", rf"\g<1>{args.mu}\g<2>",
                      sdf.read_text())
    assert n == 6, f"expected 6 friction tags (palm, two fingers), found {n}"
    sdf.write_text(text)
    gripper.gripper_sdf_path = lambda: sdf  # add_gripper reads the name it imported

    # The objects: surface_mu overridden on every shape of the split.
    task_specs = ev.task_specs

    def specs_with_mu(**kw):
        return [dataclasses.replace(s, params={**s.params, "surface_mu": args.mu}) for s in task_specs(**kw)]

    ev.task_specs = specs_with_mu

    tasks = None if args.tasks is None else [t.strip() for t in args.tasks.split(",")]
    ev.evaluate(checkpoint="models/eqvafford_pushpull_z_part_kind/checkpoint.pt", setting="z", split=args.split,
                episodes=args.episodes, seed=0, out=args.out, progress=True, clearance=ClearanceConfig(),
                kind_prior=0.125, kind_prior_min_points=50, handle_prior=1.0, tasks=tasks)


if __name__ == "__main__":
    main()
