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

from eqv_planner.clearance import ClearanceConfig, SeenSurface, hand_samples_G, hidden_share
from eqv_planner.evaluate import TASKS, decided_episodes, task_specs
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.observation import CameraConfig
from eqv_planner.policy import Policy
from eqv_planner.primitives import PrimitiveConfig, primitive_waypoints
from eqv_planner.rollout import execute, gripper_contacts

CKPT = "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"
TOLS = (0.005, 0.01, 0.02, 0.04)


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


def package_shares(obs, best, primitive):
    """The package's hidden_share (SeenSurface's coarse cells) of the executed hand, per tolerance."""
    seen = SeenSurface.from_observation(obs)
    return {str(t): float(hidden_share(seen=seen, point_W=best.action.p_W, R_WG=best.action.R_WG[None],
                                       primitive=primitive, tolerance=t)[0]) for t in TOLS}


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
    # Session 14's check, the observed points alone (the records were made before the hidden
    # space joined the default).
    clearance = ClearanceConfig(hidden_limit=None)
    split_name = {"train-cats": "test_shapes", "test-cats": "test_cats", "train": "train"}[split]
    camera = CameraConfig()
    waypoints = primitive_waypoints(primitive=primitive, config=PrimitiveConfig())
    samples_G = hand_samples_G(float(waypoints.q[0][6]))
    with open(out_path, "w") as fh:
        for d in decided_episodes(policy=policy, specs=task_specs(task=task, split=split_name), setting=setting,
                                  task=task, episodes=episodes, seed=seed, clearance=clearance, kind_prior=prior):
            if d.ranked is None:
                continue
            ep, obs, ranked = d.episode, d.episode.observed.observation, d.ranked
            i, scene, state = ep.index, ep.scene, ep.state
            model = scene.object_model
            best = ranked[0]
            R = best.action.R_WG
            view = obs.X_WC[:3, 3] - best.action.p_W
            if i in replay:
                old = replay[i]
                assert abs(old["approach_dot_view"] - float(-R[:, 2] @ view / np.linalg.norm(view))) < 1e-9, i
                rec = {**old, "hidden_pkg": package_shares(obs, best, primitive)}
                fh.write(json.dumps(rec) + "\n")
                continue
            outcome = execute(scene=scene, action=best.action, state=state)
            ok = outcome.success and outcome.target_kind == kind
            X_WF = RigidTransform(RotationMatrix(best.action.R_WG), best.action.p_W)
            scene.reset(state=state, X_WF=X_WF, q_gripper=waypoints.start)
            touched = sorted(gripper_contacts(scene))
            kinds = [("carcass" if t == 0 else model.parts[t].kind) + ("*" if t == outcome.target_part_id else "")
                     for t in touched]
            p_W = (samples_G + [0, 0, waypoints.q[0][2]]) @ R.T + best.action.p_W
            # (view: the camera's ray; the approach's dot with it is > 0 from the camera's side)
            # Its own labels, made without evaluate.episode_outcome's no_clear_proposal.
            rec = {"task": task, "split": split, "setting": setting, "seed": seed, "i": i, "ok": bool(ok),
                   "reason": "success" if ok else (outcome.reason if not outcome.valid else
                                                   ("moved_wrong_kind" if outcome.success else "no_motion")),
                   "clear": best.clear, "touched": kinds, "target_kind": outcome.target_kind,
                   "approach_dot_view": float(-R[:, 2] @ view / np.linalg.norm(view)),
                   "hidden": hidden_fraction(obs, p_W, camera),
                   # the package's SeenSurface (coarse cells), per tolerance
                   "hidden_pkg": package_shares(obs, best, primitive),
                   "n_clear": int(sum(1 for r in ranked if r.clear)), "n_ranked": len(ranked)}
            fh.write(json.dumps(rec) + "\n")
            fh.flush()
            print(i, rec["reason"], kinds, rec["hidden"], flush=True)


if __name__ == "__main__":
    main()
