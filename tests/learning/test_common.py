"""score_actions: the one critic-scoring call on an encoded cloud."""

from pathlib import Path

import numpy as np
import pytest
import torch

from eqv_planner.learning.checkpoint import load_checkpoint
from eqv_planner.learning.common import score_actions
from eqv_planner.types import PRIMITIVES

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def scored():
    model, _ = load_checkpoint(path=ROOT / "models/eqvafford_pushpull_z/checkpoint.pt")
    model.eval()
    rng = np.random.default_rng(0)
    points = torch.as_tensor(rng.normal(size=(1, 300, 3)) * 0.2, dtype=torch.float32)
    with torch.no_grad():
        enc = model.encode(points, None)
    R_WG = np.linalg.qr(rng.normal(size=(6, 3, 3)))[0]
    return model, enc, np.array([0, 5, 5, 17, 299, 42]), R_WG


def test_score_actions_is_the_critic_at_each_action(scored):
    model, enc, point_index, R_WG = scored
    names = ["pushing", "pulling", "pushing", "pulling-up", "pushing-left", "pulling"]
    s = score_actions(model, enc, point_index=point_index, R_WG=R_WG, primitive=names)
    with torch.no_grad():
        expected = model.score(enc, torch.zeros(6, dtype=torch.long), torch.as_tensor(point_index),
                               torch.as_tensor(R_WG, dtype=torch.float32),
                               torch.as_tensor([PRIMITIVES.index(p) for p in names])).numpy()
    assert s.shape == (6,) and s.dtype == np.float32 and ((0 <= s) & (s <= 1)).all()
    np.testing.assert_array_equal(s, expected)
    # One name serves every action; tensors are taken as they are.
    one = score_actions(model, enc, point_index=torch.as_tensor(point_index), R_WG=torch.as_tensor(R_WG),
                        primitive="pulling")
    each = score_actions(model, enc, point_index=point_index, R_WG=R_WG, primitive=["pulling"] * 6)
    np.testing.assert_array_equal(one, each)
    assert not np.array_equal(one, s)  # the primitive changes the score


def test_score_actions_names_bad_primitives(scored):
    model, enc, point_index, R_WG = scored
    with pytest.raises(ValueError, match="primitive: 2 names for 6 actions"):
        score_actions(model, enc, point_index=point_index, R_WG=R_WG, primitive=["pushing", "pulling"])
    with pytest.raises(ValueError, match="action.primitive='shove'"):
        score_actions(model, enc, point_index=point_index, R_WG=R_WG, primitive="shove")
