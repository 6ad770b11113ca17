"""The policy: proposals at the top points, scored by the critic; the part-kind prior."""

from pathlib import Path

import numpy as np
import pytest
import torch

from eqv_planner.data.collect import CollectConfig
from eqv_planner.data.dataset import Dataset
from eqv_planner.data.run import collect
from eqv_planner.decide.clearance import ClearanceConfig, SeenSurface, hidden_share
from eqv_planner.decide.policy import Policy
from eqv_planner.learning.common import score_actions

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "models/eqvafford_pushpull_z/checkpoint.pt"


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("policy") / "ds"
    collect(config=CollectConfig(observations=6, interactions=16, seed=3), out=out, executor="serial", progress=False)
    return out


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


def test_candidates_restrict_the_top_points_and_bad_masks_name_the_field(dataset):
    policy = Policy.from_checkpoint(SHIPPED)
    ds = Dataset(dataset)
    obs = next(o for o in (ds.load(e).observation for e in ds.entries) if 0 < o.movable.sum() < len(o.movable))
    aff = policy.decide_with_affordance(observation=obs, primitive="pulling", proposals=2).affordance
    for mask in (obs.movable, ~obs.movable):
        ranked = policy.decide(observation=obs, primitive="pulling", top_points=3, proposals=2, candidates=mask)
        chosen = {r.point_index for r in ranked}
        best3 = set(np.flatnonzero(mask)[np.argsort(-aff[mask], kind="stable")[:3]])
        assert chosen == best3 and all(mask[k] for k in chosen)
    for bad in (obs.movable[:-1], obs.movable.astype(int), np.zeros(len(obs.movable), bool)):
        with pytest.raises(ValueError, match="candidates: .*expected an \\(%d,\\) bool mask" % len(obs.movable)):
            policy.decide(observation=obs, primitive="pulling", candidates=bad)


def test_clearance_ranks_clear_proposals_first_and_falls_back_to_the_next_points(dataset, monkeypatch):
    import eqv_planner.decide.policy as policy_module

    policy = Policy.from_checkpoint(SHIPPED)
    ds = Dataset(dataset)
    obs = ds.load(ds.entries[0]).observation
    plain = policy.decide(observation=obs, primitive="pushing", top_points=2, proposals=8, seed=3)
    checked = policy.decide(observation=obs, primitive="pushing", top_points=2, proposals=8, seed=3,
                            clearance=ClearanceConfig())
    assert all(r.clear is None for r in plain) and all(r.clear is not None for r in checked)
    flags = [r.clear for r in checked]
    assert flags == sorted(flags, reverse=True)  # every clear proposal before every blocked one
    for group in (True, False):  # by score within each group, and the same proposals as unchecked
        scores = [r.score for r in checked if r.clear is group]
        assert scores == sorted(scores, reverse=True)
    if len(checked) == len(plain):  # a clear proposal at the top points: no fallback, the same proposals
        assert sorted(r.score for r in checked) == sorted(r.score for r in plain)
    # Where nothing at the top point is clear, the next points are tried, one at a time.
    order = np.argsort(-policy.decide_with_affordance(observation=obs, primitive="pushing", proposals=1).affordance,
                       kind="stable")
    verdicts = {int(order[0]): False, int(order[1]): False, int(order[2]): True}
    monkeypatch.setattr(policy_module, "blocked", lambda *, point_W, R_WG, **kw: np.full(
        len(R_WG), not verdicts.get(int(np.flatnonzero((obs.p_W == point_W).all(1))[0]), True)))
    ranked = policy.decide(observation=obs, primitive="pushing", proposals=4, clearance=ClearanceConfig())
    assert [r.point_index for r in ranked[:4]] == [int(order[2])] * 4 and ranked[0].clear
    assert {r.point_index for r in ranked} == {int(order[i]) for i in range(3)}  # tried, in that order, then stopped
    ranked = policy.decide(observation=obs, primitive="pushing", proposals=4,
                           clearance=ClearanceConfig(fallback_points=2))
    assert {r.point_index for r in ranked} == {int(order[0]), int(order[1])} and ranked[0].clear is False


def test_the_hidden_space_check_blocks_hidden_hands(dataset):

    policy = Policy.from_checkpoint(SHIPPED)
    ds = Dataset(dataset)
    mixed = 0  # decisions with both hidden and open hands among their proposals
    for entry in ds.entries:
        obs = ds.load(entry).observation
        seen = SeenSurface.from_observation(obs)
        for primitive in ("pushing", "pulling"):
            plain = policy.decide(observation=obs, primitive=primitive, proposals=32, seed=5,
                                  clearance=ClearanceConfig(hidden_limit=None, fallback_points=1))
            checked = policy.decide(observation=obs, primitive=primitive, proposals=32, seed=5,
                                    clearance=ClearanceConfig(hidden_limit=0.25, fallback_points=1))
            assert len(plain) == len(checked) == 32
            share = [float(hidden_share(seen=seen, point_W=r.action.p_W, R_WG=r.action.R_WG[None],
                                        primitive=primitive)[0]) for r in plain]
            clear = {r.action.R_WG.tobytes(): r.clear and h <= 0.25 for r, h in zip(plain, share)}
            # The same proposals; the hidden ones now blocked, ranked after the clear ones.
            assert {r.action.R_WG.tobytes(): r.clear for r in checked} == clear
            assert [r.clear for r in checked] == sorted(clear.values(), reverse=True)
            mixed += int(0 < sum(h > 0.25 for h in share) < 32)
    assert mixed >= 2  # so the comparison above can fail
