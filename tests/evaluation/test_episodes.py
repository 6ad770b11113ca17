"""The protocol's episodes: drawn alike under any physics, paired across settings."""

from pathlib import Path

import numpy as np

from eqv_planner.decide.policy import Policy
from eqv_planner.evaluation.episodes import task_episodes, task_specs
from eqv_planner.evaluation.protocol import EvalConfig, task_success
from eqv_planner.sim.scene import PhysicsConfig

SHIPPED = Path(__file__).resolve().parents[2] / "models/eqvafford_pushpull_z/checkpoint.pt"


def test_physics_changes_no_episode_draw():
    """task_episodes under another physics draws the same episodes: same shape, joint state, pose
    and cloud; only the scene's physics differs (so a friction diagnostic executes the protocol's
    own decisions)."""
    specs = task_specs(task="pull door", split="test_shapes")
    kw = dict(specs=specs, setting="so3", task="pull door", episodes=2, seed=3)
    for own, high in zip(task_episodes(**kw), task_episodes(**kw, physics=PhysicsConfig(friction=4))):
        assert own.scene.physics.friction is None and high.scene.physics.friction == 4
        assert own.scene.object_model.sdf == high.scene.object_model.sdf and own.state.q == high.state.q
        np.testing.assert_array_equal(own.state.X_WO.GetAsMatrix4(), high.state.X_WO.GetAsMatrix4())
        np.testing.assert_array_equal(own.observed.observation.p_W, high.observed.observation.p_W)
        assert own.rng.integers(1 << 31) == high.rng.integers(1 << 31)  # the decision's seed


def test_settings_are_paired_episode_by_episode():
    """Episode i of z and of SO(3): the same draws but for the object pose, so the same cloud in
    the object's frame (up to rendering round-off) and the same proposal seed."""
    policy = Policy.from_checkpoint(SHIPPED)

    class Recorder:
        def __init__(self):
            self.seen = []

        def decide(self, *, observation, seed, **kw):
            self.seen.append((seed, observation.p_W.copy()))
            return policy.decide(observation=observation, seed=seed, **kw)

    rec = {s: Recorder() for s in ("z", "so3")}
    for setting, r in rec.items():
        task_success(policy=r, config=EvalConfig(checkpoint=str(SHIPPED), split="test_shapes", setting=setting,
                                                 episodes=3), task="pull drawer")

    def radii(p):  # distances to the centroid: unchanged by a rigid motion
        return np.sort(np.linalg.norm(p - p.mean(0), axis=1))

    assert len(rec["z"].seen) == len(rec["so3"].seen) == 3
    for (seed_z, p_z), (seed_r, p_r) in zip(rec["z"].seen, rec["so3"].seen):
        assert seed_z == seed_r
        n = min(len(p_z), len(p_r))
        assert np.median(np.abs(radii(p_z)[:n] - radii(p_r)[:n])) < 1e-3
        assert np.abs(p_z.mean(0) - p_r.mean(0)).max() > 1e-2  # ... and the object did move
    # Different episodes are different clouds (the check above can fail).
    a, b = rec["z"].seen[0][1], rec["z"].seen[1][1]
    n = min(len(a), len(b))
    assert np.median(np.abs(radii(a)[:n] - radii(b)[:n])) > 1e-2
