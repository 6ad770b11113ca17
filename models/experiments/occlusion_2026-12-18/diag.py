"""Where do the protocol's start-pose collisions come from, and would the space hidden behind the
observed surfaces flag them? A diagnostic (labels and the scene's geometry are read, never used by
the policy). Usage: diag.py TASK SPLIT EPISODES OUT.jsonl [SETTING [SEED [REPLAY.jsonl]]]
(SPLIT: train-cats, test-cats, or train: the training shapes, for calibration). REPLAY: an earlier
run's records, whose outcomes are taken instead of executing again (the decisions are
deterministic; the replay checks that the executed action is the same).

Per episode, the evaluation's own draws (evaluate.task_success, with --kind-prior 0.125
--kind-prior-min-points 50 --handle-prior 1 --clearance), and for the executed action:
the outcome, the parts the gripper penetrates at its start pose (scene geometry), and how much of
the hand at the start pose lies behind the observed cloud as the camera sees it (`hidden`, per
depth tolerance), from the observation alone.
"""
import json
import sys

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from eqv_planner.clearance import ClearanceConfig, SeenSurface, gripper_boxes_G, hidden_share
from eqv_planner.data.collect import OBSERVE_ATTEMPTS
from eqv_planner.evaluate import POSE_STREAM, TASKS
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.objects import build_object, sample_initial_q
from eqv_planner.observation import CameraConfig, observe, sample_camera_pose
from eqv_planner.policy import Policy
from eqv_planner.primitives import PrimitiveConfig, primitive_waypoints
from eqv_planner.rollout import execute, gripper_contacts
from eqv_planner.scene import ObjectState, Scene
from eqv_planner.split import load_split, sample_object_pose

CKPT = "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"
TOLS = (0.005, 0.01, 0.02, 0.04)


def hand_samples_G(finger, n=4):
    out = []
    for R_GB, p_GB, half in gripper_boxes_G(finger):
        g = np.linspace(-1, 1, n)
        c = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3) * half
        out.append(c @ R_GB.T + p_GB)
    return np.concatenate(out)


def hidden_fraction(obs, p_W_samples, cam):
    X_CW = np.linalg.inv(obs.X_WC)
    p_C = p_W_samples @ X_CW[:3, :3].T + X_CW[:3, 3]
    f = cam.height / 2 / np.tan(np.deg2rad(cam.fov_y_deg) / 2)
    ok = p_C[:, 2] > 1e-3
    u = p_C[:, 0] / np.maximum(p_C[:, 2], 1e-3) * f + cam.width / 2 - 0.5
    v = p_C[:, 1] / np.maximum(p_C[:, 2], 1e-3) * f + cam.height / 2 - 0.5
    q_C = obs.p_W @ X_CW[:3, :3].T + X_CW[:3, 3]
    vu = obs.pixel_vu.astype(float)
    spacing = np.sqrt(obs.meta["n_object_pixels"] / len(obs.p_W))
    r = 1.5 * spacing
    d2 = (v[:, None] - vu[None, :, 0]) ** 2 + (u[:, None] - vu[None, :, 1]) ** 2
    near = d2 <= r * r  # (S, N)
    zmin = np.where(near, q_C[None, :, 2], np.inf).min(1)
    out = {}
    for t in TOLS:
        out[str(t)] = float(np.mean(ok & (p_C[:, 2] > zmin + t)))
    return out


def main():
    task, split, episodes, out_path = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
    setting = sys.argv[5] if len(sys.argv) > 5 else "z"
    seed = int(sys.argv[6]) if len(sys.argv) > 6 else 0
    replay = {}
    if len(sys.argv) > 7:
        replay = {r["i"]: r for r in map(json.loads, open(sys.argv[7]))}
    policy = Policy.from_checkpoint(CKPT)
    primitive, kind = TASKS[task]
    prior = KindPrior(part_kind=kind, power=0.125, min_points=50, handle_power=1.0 if primitive == "pulling" else 0.0)
    clearance = ClearanceConfig()
    split_name = {"train-cats": "test_shapes", "test-cats": "test_cats", "train": "train"}[split]
    specs = [s for s in load_split().specs(split_name) if any(p.kind == kind for p in build_object(spec=s).parts)]
    camera = CameraConfig()
    waypoints = primitive_waypoints(primitive=primitive, config=PrimitiveConfig())
    samples_G = hand_samples_G(float(waypoints.q[0][6]))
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
            state = ObjectState(X_WO=sample_object_pose(setting=setting, rng=pose_rng), q=q)
            for _ in range(OBSERVE_ATTEMPTS):
                res = observe(scene=scene, state=state, X_OC=sample_camera_pose(scene=scene, config=camera, rng=rng),
                              config=camera, rng=rng)
                if res.ok:
                    break
            if not res.ok:
                continue
            obs = res.observation
            ranked = policy.decide(observation=obs, primitive=primitive, proposals=100, seed=int(rng.integers(1 << 31)),
                                   clearance=clearance, kind_prior=prior)
            best = ranked[0]
            R = best.action.R_WG
            view = obs.X_WC[:3, 3] - best.action.p_W
            if i in replay:
                old = replay[i]
                assert abs(old["approach_dot_view"] - float(-R[:, 2] @ view / np.linalg.norm(view))) < 1e-9, i
                rec = {**old, "hidden_pkg": {str(t): float(hidden_share(
                    seen=SeenSurface.from_observation(obs), point_W=best.action.p_W, R_WG=R[None],
                    primitive=primitive, tolerance=t)[0]) for t in TOLS}}
                fh.write(json.dumps(rec) + "\n")
                continue
            outcome = execute(scene=scene, action=best.action, state=state)
            ok = outcome.success and outcome.target_kind == kind
            X_WF = RigidTransform(RotationMatrix(best.action.R_WG), best.action.p_W)
            scene.reset(state=state, X_WF=X_WF, q_gripper=waypoints.start)
            touched = sorted(gripper_contacts(scene))
            kinds = [("carcass" if t == 0 else model.parts[t].kind) + ("*" if t == outcome.target_part_id else "")
                     for t in touched]
            R = best.action.R_WG
            p_W = (samples_G + [0, 0, waypoints.q[0][2]]) @ R.T + best.action.p_W
            # the approach axis against the camera's view ray: > 0 when the hand comes from the camera's side
            view = obs.X_WC[:3, 3] - best.action.p_W
            rec = {"task": task, "split": split, "setting": setting, "seed": seed, "i": i, "ok": bool(ok),
                   "reason": "success" if ok else (outcome.reason if not outcome.valid else
                                                   ("moved_wrong_kind" if outcome.success else "no_motion")),
                   "clear": best.clear, "touched": kinds, "target_kind": outcome.target_kind,
                   "approach_dot_view": float(-R[:, 2] @ view / np.linalg.norm(view)),
                   "hidden": hidden_fraction(obs, p_W, camera),
                   # the package's SeenSurface (coarse cells), per tolerance
                   "hidden_pkg": {str(t): float(hidden_share(seen=SeenSurface.from_observation(obs), point_W=best.action.p_W,
                                                             R_WG=R[None], primitive=primitive, tolerance=t)[0])
                                  for t in TOLS},
                   "n_clear": int(sum(1 for r in ranked if r.clear)), "n_ranked": len(ranked)}
            fh.write(json.dumps(rec) + "\n")
            fh.flush()
            print(i, rec["reason"], kinds, rec["hidden"], flush=True)


if __name__ == "__main__":
    main()
