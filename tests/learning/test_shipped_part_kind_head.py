"""The shipped part-kind head: the release's weights plus a head that finds parts."""

import numpy as np
import pytest
import torch
from part_kind_runs import KIND_HEAD_SHA256, SHIPPED, SHIPPED_HEAD

from eqv_planner.learning.checkpoint import load_checkpoint


@pytest.mark.skipif(not SHIPPED_HEAD.is_file(), reason="no shipped part-kind head")
def test_the_shipped_head_is_the_release_plus_a_head_that_finds_parts():
    from eqv_planner.learning.equivariance import assert_equivariant

    model, meta = load_checkpoint(path=SHIPPED_HEAD)
    release, _ = load_checkpoint(path=SHIPPED)
    sr, sm = release.state_dict(), model.state_dict()
    assert model.has_part_kind() and model.has_handle() and all(torch.equal(sr[k], sm[k]) for k in sr)
    # Its handle output went on from a part-kind head (KIND_HEAD_SHA256), which went on from the
    # release; every weight but the head's is checked above, and the handle stage leaves P(kind) as
    # it was (tests of the stage).
    assert meta["init_from_sha256"] == KIND_HEAD_SHA256
    assert meta["train_config"]["handle_steps"] == 1500 and meta["train_config"]["part_kind_steps"] == 0
    report_ = assert_equivariant(model.double(), torch.as_tensor(
        np.random.default_rng(0).normal(size=(1, 400, 3)) * 0.3), generator=torch.Generator().manual_seed(0))
    assert report_.errors["invariant:part_kind"] < 1e-9 and report_.errors["invariant:handle"] < 1e-9
