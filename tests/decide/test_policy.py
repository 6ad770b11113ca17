"""The policy: proposals at the top points, scored by the critic; the part-kind prior."""

from pathlib import Path

import numpy as np
import torch

from eqv_planner.decide.policy import Policy
from eqv_planner.learning.common import score_actions

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "models/eqvafford_pushpull_z/checkpoint.pt"


def test_proposals_are_scored_by_the_critic_at_their_points():
    policy = Policy.from_checkpoint(SHIPPED)
    points = torch.as_tensor(np.random.default_rng(0).normal(size=(1, 300, 3)) * 0.2, dtype=torch.float32)
    enc = policy.model.encode(points, None)
    point_index, primitive = np.array([3, 200]), ["pushing", "pulling-up"]
    R, s = policy.score_proposals(enc, point_index=point_index, primitive=primitive, proposals=5, seed=1)
    assert R.shape == (2, 5, 3, 3) and R.dtype == np.float64 and s.shape == (2, 5)
    for i in range(2):  # one point's proposals scored apart: the same up to the batch's float32 round-off
        np.testing.assert_allclose(s[i], score_actions(policy.model, enc, point_index=np.full(5, point_index[i]),
                                                       R_WG=R[i], primitive=primitive[i]), rtol=0, atol=1e-6)
    again = policy.score_proposals(enc, point_index=point_index, primitive=primitive, proposals=5, seed=1)
    np.testing.assert_array_equal(again[0], R)  # seeded
    assert not np.array_equal(policy.score_proposals(enc, point_index=point_index, primitive=primitive, proposals=5,
                                                     seed=2)[0], R)
