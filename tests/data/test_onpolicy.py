"""On-policy collection: the shipped policy picks the trials, any executor gives the same data."""

import hashlib
import re
import shutil

import numpy as np
import pytest
import torch
from dataset_helpers import ROOT, assert_same_data

from eqv_planner.data.collect import CollectConfig, load_collect_config
from eqv_planner.data.dataset import Dataset
from eqv_planner.data.records import REASONS, SOURCES
from eqv_planner.data.run import collect
from eqv_planner.decide.policy import Policy
from eqv_planner.types import PRIMITIVES

CHECKPOINT = ROOT / "models" / "eqvafford_pushpull_z" / "checkpoint.pt"
SMALL = dict(observations=3, interactions=8, seed=4, primitives=["pushing", "pulling"], policy=str(CHECKPOINT),
             policy_top_fraction=0.02, policy_proposals=32)


@pytest.fixture(autouse=True)
def one_thread():
    """The checks recompute the policy's maps: with its thread count, so ties fall alike."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("onpolicy") / "ds"
    collect(config=CollectConfig(**SMALL), out=out, executor="serial", progress=False)
    return Dataset(out)


def test_trials_are_the_policys_choices(serial):
    policy = Policy.from_checkpoint(CHECKPOINT)
    assert [r["kind"] for r in serial.meta["runs"]] == ["policy"]
    assert serial.meta["runs"][0]["config"]["policy_sha256"] == hashlib.sha256(CHECKPOINT.read_bytes()).hexdigest()
    for entry in serial.entries:
        unit = serial.load(entry)
        obs, inter = unit.observation, unit.interactions
        assert set(inter["source"].tolist()) == {SOURCES.index("policy")}
        enc = policy.encode(obs)
        n_top = int(np.ceil(SMALL["policy_top_fraction"] * len(obs.p_W)))
        for j, k in enumerate(inter["point_index"]):
            primitive = PRIMITIVES[int(inter["primitive"][j])]
            aff = policy.affordance(enc, primitive)
            # The point is among the policy's top points for its primitive, over the whole cloud.
            assert aff[k] >= np.sort(aff)[-n_top], (entry.unit, j)
            # The orientation is the critic's pick of actor samples: it outscores fresh samples
            # at the same point: above their median (the argmax of 32 draws is below it with odds of about 2^-32).
            _, fresh = policy.score_proposals(enc, point_index=np.array([k]), primitive=[primitive], proposals=64,
                                              seed=j + 1)
            with torch.no_grad():
                chosen = policy.model.score(enc, torch.zeros(1, dtype=torch.long), torch.tensor([int(k)]),
                                            torch.as_tensor(inter["R_WG"][j][None], dtype=torch.float32),
                                            torch.tensor([int(inter["primitive"][j])]))
            assert float(chosen) >= np.median(fresh), (entry.unit, j)
        R = inter["R_WG"]
        np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-9)
    # Both primitives drawn, as configured.
    assert {int(p) for e in serial.entries for p in serial.load(e).interactions["primitive"]} == \
        {PRIMITIVES.index("pushing"), PRIMITIVES.index("pulling")}


def test_pool_and_a_crashed_worker_give_the_serial_data(serial, tmp_path, monkeypatch):
    collect(config=CollectConfig(**SMALL), out=tmp_path / "pool", workers=2, executor="pool", progress=False)
    assert_same_data(serial, Dataset(tmp_path / "pool"))
    # A worker dying on unit 1 trial 2: that trial is recorded with the action the policy chose
    # (re-planned by the parent), the rest as serial.
    monkeypatch.setenv("EQV_PLANNER_FAULT", "crash:1:2")
    collect(config=CollectConfig(**SMALL), out=tmp_path / "crash", workers=2, executor="pool", progress=False)
    ds = Dataset(tmp_path / "crash")
    assert_same_data(serial, ds, skip_trials={(1, 2)})
    got = ds.load(next(e for e in ds.entries if e.unit == 1)).interactions
    want = serial.load(next(e for e in serial.entries if e.unit == 1)).interactions
    assert REASONS[got["reason"][2]] == "worker_crashed"
    for name in ("point_index", "p_W", "R_WG", "primitive", "source"):
        np.testing.assert_array_equal(got[name][2], want[name][2], err_msg=name)


@pytest.mark.parametrize("field, value, allowed", [
    ("policy", "no/such/checkpoint.pt", "no such checkpoint file"),
    ("policy_top_fraction", 0.0, "(0, 1]"),
    ("policy_top_fraction", 1.5, "(0, 1]"),
    ("policy_proposals", 0, ">= 1"),
])
def test_bad_policy_settings_name_the_field(field, value, allowed):
    with pytest.raises(ValueError, match=rf"collect\.{field}=.*{re.escape(allowed)}"):
        load_collect_config(path=None, overrides={field: value})


def test_resume_with_other_weights_at_the_same_path_is_refused(tmp_path):
    weights = tmp_path / "policy.pt"
    shutil.copy(CHECKPOINT, weights)
    config = CollectConfig(**{**SMALL, "observations": 1, "interactions": 2, "policy": str(weights)})
    collect(config=config, out=tmp_path / "ds", executor="serial", progress=False)
    shutil.copy(ROOT / "models" / "where2act_pushpull_z" / "checkpoint.pt", weights)
    with pytest.raises(ValueError, match="another configuration"):
        collect(config=config, out=tmp_path / "ds", executor="serial", resume=True, progress=False)


def test_a_policy_must_know_the_primitives(tmp_path):
    config = CollectConfig(**{**SMALL, "primitives": ["pushing", "pulling-up"]})
    with pytest.raises(ValueError, match=r"collect\.primitives=.*trained for \['pushing', 'pulling'\] only"):
        collect(config=config, out=tmp_path / "ds", executor="serial", progress=False)
    assert not (tmp_path / "ds").exists()  # refused before anything was written


def test_random_runs_store_the_config_they_stored_before_on_policy_collection():
    """Older datasets' random and adaptive runs must still resume and be recognised."""
    from eqv_planner.data.collect import POLICY_FIELDS, config_dict, run_config

    stored = run_config(CollectConfig())
    assert not set(POLICY_FIELDS) & set(stored) and "policy_sha256" not in stored
    before = {k: v for k, v in config_dict(CollectConfig()).items() if k not in POLICY_FIELDS}
    before["physics"] = {k: v for k, v in before["physics"].items() if k != "friction"}  # newer than those runs
    assert stored == before
