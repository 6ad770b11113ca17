"""The part-kind prior in Policy: the map weighted by P(kind) and P(handle)."""

import numpy as np
import pytest
from part_kind_runs import SHIPPED

from eqv_planner.data.dataset import Dataset
from eqv_planner.decide.policy import Policy
from eqv_planner.learning.part_kind import KindPrior


def test_the_kind_prior_weights_the_map_and_moves_the_top_point(part_kind_dataset, head_run, monkeypatch):
    out, _ = head_run
    policy = Policy.from_checkpoint(out / "checkpoint.pt")
    ds = Dataset(part_kind_dataset)
    obs = ds.load(ds.entries[0]).observation
    plain = policy.decide_with_affordance(observation=obs, primitive="pushing", proposals=2)
    prior = KindPrior(part_kind="door", power=0.5)
    weighted = policy.decide_with_affordance(observation=obs, primitive="pushing", proposals=2, kind_prior=prior)
    probs = weighted.part_kind_probs
    assert plain.part_kind_probs is None and probs.shape == (len(obs.p_W), 3)
    assert np.allclose(probs.sum(1), 1.0)
    assert np.allclose(weighted.affordance, plain.affordance * probs[:, 1] ** 0.5)
    assert weighted.ranked[0].point_index == int(np.argmax(weighted.affordance))
    # Where the head says door at the map's weakest point only, the policy acts there.
    weakest = int(np.argmin(plain.affordance))
    fake = np.tile([1.0, 0.0, 0.0], (len(obs.p_W), 1))
    fake[weakest] = [0.0, 1.0, 0.0]
    monkeypatch.setattr(policy.model, "part_kind_probs", lambda o: fake)
    moved = policy.decide(observation=obs, primitive="pushing", proposals=2, kind_prior=prior)
    assert plain.ranked[0].point_index != weakest and moved[0].point_index == weakest
    # Gated: one door point is too few for a prior that needs two; the map alone ranks the points.
    gated = policy.decide_with_affordance(observation=obs, primitive="pushing", proposals=2,
                                          kind_prior=KindPrior(part_kind="door", power=0.5, min_points=2))
    assert gated.kind_prior_applied is False and plain.kind_prior_applied is None
    assert np.array_equal(gated.affordance, plain.affordance) and gated.ranked[0].point_index != weakest
    fake[weakest - 1] = [0.0, 1.0, 0.0]
    assert policy.decide_with_affordance(observation=obs, primitive="pushing", proposals=2, kind_prior=KindPrior(
        part_kind="door", power=0.5, min_points=2)).kind_prior_applied is True
    # A checkpoint without the head, or a prior that is not one, is named.
    with pytest.raises(ValueError, match=r"kind_prior.power=0.5: this 'eqvafford' checkpoint \(.*\) has no part-kind head"):
        Policy.from_checkpoint(SHIPPED).decide(observation=obs, primitive="pushing", kind_prior=prior)
    with pytest.raises(ValueError, match="kind_prior=0.25: expected a KindPrior or None"):
        policy.decide(observation=obs, primitive="pushing", kind_prior=0.25)


def test_the_handle_prior_weights_the_map_by_p_handle_as_well(part_kind_dataset, head_run, handle_run, monkeypatch):
    policy = Policy.from_checkpoint(handle_run[0] / "checkpoint.pt")
    ds = Dataset(part_kind_dataset)
    obs = ds.load(ds.entries[0]).observation
    plain = policy.decide_with_affordance(observation=obs, primitive="pulling", proposals=2)
    prior = KindPrior(part_kind="door", power=0.5, handle_power=2.0)
    weighted = policy.decide_with_affordance(observation=obs, primitive="pulling", proposals=2, kind_prior=prior)
    probs, handle = weighted.part_kind_probs, weighted.handle_probs
    assert handle.shape == (len(obs.p_W),) and ((0 < handle) & (handle < 1)).all()
    assert np.allclose(probs, policy.model.part_kind_probs(obs))  # one pass gave both
    assert np.allclose(weighted.affordance, plain.affordance * probs[:, 1] ** 0.5 * handle ** 2.0)
    assert weighted.ranked[0].point_index == int(np.argmax(weighted.affordance))
    without = policy.decide_with_affordance(observation=obs, primitive="pulling", proposals=2,
                                            kind_prior=KindPrior(part_kind="door", power=0.5))
    assert without.handle_probs is None and np.allclose(without.affordance, plain.affordance * probs[:, 1] ** 0.5)
    # Where the head calls the map's weakest point the only handle, the policy pulls there.
    weakest = int(np.argmin(plain.affordance))
    fake = np.full(len(obs.p_W), 1e-6)
    fake[weakest] = 1.0
    monkeypatch.setattr(policy.model, "part_kind_and_handle_probs", lambda o: (probs, fake))
    moved = policy.decide(observation=obs, primitive="pulling", proposals=2,
                          kind_prior=KindPrior(part_kind="door", power=0.125, handle_power=1.0))
    assert plain.ranked[0].point_index != weakest and moved[0].point_index == weakest
    with pytest.raises(ValueError, match=r"kind_prior.handle_power=2.0: the part-kind head of this checkpoint \(.*\) has no handle"):
        Policy.from_checkpoint(head_run[0] / "checkpoint.pt").decide(observation=obs, primitive="pulling",
                                                                    kind_prior=prior)
