"""After the adoption: what the remaining failures look like, on the training shapes (a
diagnostic; labels read, never used by the policy). Usage: diag2.py TASK EPISODES OUT.jsonl [SEED [POWER]]

The evaluation's draws on split `train` (seed 2 by default: neither the protocol's 0 nor the
calibration's 1), z, shipped settings with the clearance check as now adopted. Per episode: the
outcome; the executed hand's hidden share at its start pose and, for pushes, the largest share
along its approach (start -> contact, every 1 cm); where the top point is (part kind, at a handle).
"""
import json
import sys

import numpy as np

from eqv_planner.clearance import ClearanceConfig, SeenSurface, hand_samples_G
from eqv_planner.data.collect import OBSERVE_ATTEMPTS
from eqv_planner.evaluate import POSE_STREAM, TASKS
from eqv_planner.learning.part_kind import KindPrior, handle_points
from eqv_planner.objects import build_object, sample_initial_q
from eqv_planner.observation import PART_KINDS, CameraConfig, observe, sample_camera_pose
from eqv_planner.policy import Policy
from eqv_planner.primitives import PrimitiveConfig, primitive_waypoints
from eqv_planner.rollout import execute
from eqv_planner.scene import ObjectState, Scene
from eqv_planner.split import load_split, sample_object_pose

CKPT = "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"


def main():
    task, episodes, out_path = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    seed = int(sys.argv[4]) if len(sys.argv) > 4 else 2
    power = float(sys.argv[5]) if len(sys.argv) > 5 else 0.125  # the kind prior's
    policy = Policy.from_checkpoint(CKPT)
    primitive, kind = TASKS[task]
    prior = KindPrior(part_kind=kind, power=power, min_points=50, handle_power=1.0 if primitive == "pulling" else 0.0)
    clearance = ClearanceConfig()
    specs = [s for s in load_split().specs("train") if any(p.kind == kind for p in build_object(spec=s).parts)]
    camera = CameraConfig()
    wp = primitive_waypoints(primitive=primitive, config=PrimitiveConfig())
    s_G = hand_samples_G(float(wp.q[0][6]))
    z_steps = np.arange(wp.q[0][2], wp.q[1][2] + 1e-9, 0.01)
    scenes = {}
    with open(out_path, "w") as fh:
        for i in range(episodes):
            rng = np.random.default_rng([seed, list(TASKS).index(task), i])
            spec = specs[int(rng.integers(len(specs)))]
            if spec not in scenes:
                scenes.clear()
                scenes[spec] = Scene(object_model=build_object(spec=spec), render=True)
            scene = scenes[spec]
            model = scene.object_model
            q = sample_initial_q(model=model, rng=rng)
            if primitive == "pushing":
                for p in model.movable_parts:
                    if p.kind == kind:
                        q[p.joint_name] = p.lower + rng.uniform(0.3, 0.9) * (p.upper - p.lower)
            pose_rng = np.random.default_rng([seed, list(TASKS).index(task), i, POSE_STREAM])
            state = ObjectState(X_WO=sample_object_pose(setting="z", rng=pose_rng), q=q)
            for _ in range(OBSERVE_ATTEMPTS):
                res = observe(scene=scene, state=state, X_OC=sample_camera_pose(scene=scene, config=camera, rng=rng),
                              config=camera, rng=rng)
                if res.ok:
                    break
            if not res.ok:
                continue
            obs = res.observation
            best = policy.decide(observation=obs, primitive=primitive, proposals=100, seed=int(rng.integers(1 << 31)),
                                 clearance=clearance, kind_prior=prior)[0]
            outcome = execute(scene=scene, action=best.action, state=state)
            ok = outcome.success and outcome.target_kind == kind
            seen = SeenSurface.from_observation(obs)
            R, p = best.action.R_WG, best.action.p_W
            share = [float(seen.hidden((s_G + [0, 0, z]) @ R.T + p, tolerance=clearance.hidden_tolerance).mean())
                     for z in z_steps]
            k = next(j for j in range(len(obs.p_W)) if np.array_equal(obs.p_W[j], p))
            handle = handle_points(obs.p_W, obs.n_W, obs.part_id)
            rec = {"task": task, "seed": seed, "power": power, "i": i, "ok": bool(ok),
                   "reason": "success" if ok else ("no_clear_proposal" if best.clear is False else
                                                   outcome.reason if not outcome.valid else
                                                   ("moved_wrong_kind" if outcome.success else "no_motion")),
                   "hidden_start": share[0], "hidden_sweep_max": max(share),
                   "top_kind": PART_KINDS[int(obs.part_kind[k])], "top_at_handle": bool(handle[k]),
                   "handle_seen": int(handle[obs.part_kind == PART_KINDS.index(kind)].sum())}
            fh.write(json.dumps(rec) + "\n")
            fh.flush()


if __name__ == "__main__":
    main()
