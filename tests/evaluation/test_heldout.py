"""Held-out figures: the critic's F1 and AUC on one set for both settings, paired, balanced by
weight; the affordance map's statistics."""

from pathlib import Path

import numpy as np
import pytest
import torch

from eqv_planner.data.collect import CollectConfig
from eqv_planner.data.dataset import Dataset
from eqv_planner.data.run import collect
from eqv_planner.data.storage import KIND_CHARS
from eqv_planner.decide.policy import Policy
from eqv_planner.evaluation.episodes import TASKS
from eqv_planner.evaluation.heldout import affordance_map_stats, critic_f1_per_task, held_out_units, part_kind_figures
from eqv_planner.learning.common import Encoding
from eqv_planner.types import PRIMITIVES

ROOT = Path(__file__).resolve().parents[2]
SHIPPED_HEAD = ROOT / "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"


@pytest.fixture(scope="module")
def held_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("heldout") / "ds"
    collect(config=CollectConfig(split="test_shapes", observations=8, interactions=24, seed=7,
                                 primitives=["pushing", "pulling"]),
            out=out, executor="serial", progress=False)
    return out


def _in_object_frame(X_WO, p_W):
    X_OW = np.linalg.inv(X_WO)
    return p_W @ X_OW[:3, :3].T + X_OW[:3, 3]


def test_held_out_units_show_the_same_trials_in_both_settings(held_out):
    z, so3 = (list(held_out_units(data=held_out, setting=s)) for s in ("z", "so3"))
    assert len(z) == len(so3) == len(Dataset(held_out))
    tilted = 0
    for (e1, o1, i1), (e2, o2, i2) in zip(z, so3):
        assert e1 == e2
        np.testing.assert_allclose(_in_object_frame(o1.X_WO, o1.p_W), _in_object_frame(o2.X_WO, o2.p_W), atol=1e-9)
        np.testing.assert_allclose(_in_object_frame(o1.X_WO, i1["p_W"]), _in_object_frame(o2.X_WO, i2["p_W"]),
                                   atol=1e-9)
        R_OG1 = np.linalg.inv(o1.X_WO)[:3, :3] @ i1["R_WG"]
        R_OG2 = np.linalg.inv(o2.X_WO)[:3, :3] @ i2["R_WG"]
        np.testing.assert_allclose(R_OG1, R_OG2, atol=1e-9)
        for name in ("point_index", "valid", "success", "primitive"):
            np.testing.assert_array_equal(i1[name], i2[name])
        np.testing.assert_allclose(o1.X_WO[:3, 2], [0, 0, 1], atol=1e-12)  # z: upright
        tilted += o2.X_WO[2, 2] < np.cos(np.deg2rad(10))
    assert tilted >= len(so3) // 2
    again = list(held_out_units(data=held_out, setting="so3"))
    np.testing.assert_array_equal(again[0][1].p_W, so3[0][1].p_W)  # seeded
    with pytest.raises(ValueError, match="setting='xy'"):
        next(held_out_units(data=held_out, setting="xy"))


def _critic(rule):
    """A stand-in policy whose critic says yes where rule(point index tensor) holds."""
    model = type("Model", (), {"score": staticmethod(lambda enc, cloud, point, R_WG, primitive: rule(point).float())})
    return type("Policy", (), {"model": model,
                               "encode": lambda self, observation: Encoding(per_point=(torch.zeros(1, 1),))})()


ALWAYS_YES = _critic(lambda point: torch.ones_like(point, dtype=torch.bool))
EVEN_POINTS = _critic(lambda point: point % 2 == 0)


def test_critic_f1_counts_every_valid_trial_of_each_task(held_out):
    expected = {t: [0, 0] for t in TASKS}
    ds = Dataset(held_out)
    for entry in ds.entries:
        inter = ds.load(entry).interactions
        for task, (primitive, kind) in TASKS.items():
            sel = inter["valid"] & (inter["primitive"] == PRIMITIVES.index(primitive)) & \
                np.array([c == KIND_CHARS[kind] for c in entry.kinds])
            expected[task][0] += int(inter["success"][sel].sum())
            expected[task][1] += int((~inter["success"][sel]).sum())
    r = critic_f1_per_task(policy=ALWAYS_YES, data=held_out)
    assert {t: [v["positives"], v["negatives"]] for t, v in r.items()} == expected
    assert sum(n for n, _ in expected.values()) > 0
    for task, v in r.items():
        if v["positives"] and v["negatives"]:  # all caught, as many false alarms: precision 1/2, recall 1
            assert v["f1"] == pytest.approx(2 / 3) and v["ci95"] == pytest.approx([2 / 3, 2 / 3])
            assert v["auc"] == 0.5 and v["auc_ci95"] == [0.5, 0.5]  # the all-positive F1 of 2/3 ranks nothing
        else:
            assert v["f1"] is None and v["ci95"] is None and v["auc"] is None


def test_critic_f1_interval_resamples_clouds(held_out):
    r = critic_f1_per_task(policy=EVEN_POINTS, data=held_out)
    again = critic_f1_per_task(policy=EVEN_POINTS, data=held_out)
    assert r == again  # seeded
    wide = [v for v in r.values() if v["f1"] is not None and v["units"] >= 4]
    assert wide
    for v in wide:
        lo, hi = v["ci95"]
        assert lo <= v["f1"] <= hi and lo < hi
        lo, hi = v["auc_ci95"]
        assert lo <= v["auc"] <= hi and lo < hi
    with pytest.raises(ValueError, match="resamples=0"):
        critic_f1_per_task(policy=EVEN_POINTS, data=held_out, resamples=0)


def test_eqvafford_critic_f1_is_the_same_in_z_and_so3(held_out):
    policy = Policy.from_checkpoint(ROOT / "models/eqvafford_pushpull_z/checkpoint.pt")
    z = critic_f1_per_task(policy=policy, data=held_out, setting="z")
    so3 = critic_f1_per_task(policy=policy, data=held_out, setting="so3")
    assert any(v["f1"] is not None for v in z.values())
    assert {t: {k: x for k, x in v.items() if not k.startswith("auc")} for t, v in z.items()} == \
        {t: {k: x for k, x in v.items() if not k.startswith("auc")} for t, v in so3.items()}
    for task, v in z.items():  # the ranking too, up to float32 round-off of near-tied scores
        if v["auc"] is not None:
            assert so3[task]["auc"] == pytest.approx(v["auc"], abs=1e-3)


def test_affordance_map_stats_tell_a_part_aware_map_from_a_blind_one(held_out):

    class Stub:  # pushing: the movable mask itself; pulling: its complement
        def encode(self, obs):
            return obs

        def affordance(self, obs, primitive):
            m = np.asarray(obs.movable, dtype=float)
            return m if primitive == "pushing" else 1.0 - m

    stats = affordance_map_stats(policy=Stub(), data=held_out)
    ds = Dataset(held_out)
    movable = [np.asarray(ds.load(e).observation.movable) for e in ds.entries]
    mixed = [m for m in movable if m.any() and not m.all()]  # the map's figures need both kinds of point
    assert len(mixed) == len(movable) == 8
    share = np.mean([np.mean(m) for m in mixed])
    assert stats["pushing"] == pytest.approx({"mean_movable": 1.0, "mean_fixed": 0.0, "top_on_movable": 1.0,
                                              "movable_share": share, "clouds": 8})
    assert stats["pulling"]["top_on_movable"] == 0.0 and stats["pulling"]["mean_fixed"] == 1.0


@pytest.mark.skipif(not SHIPPED_HEAD.is_file(), reason="no shipped part-kind head")
def test_the_shipped_head_finds_doors_and_drawers_on_held_out_shapes(tmp_path):
    """The first 8 clouds of configs/heldout.yaml's test shapes (its seed; the held-out set
    behind models/README.md's figures), in SO(3) poses."""
    data = tmp_path / "heldout"
    collect(config=CollectConfig(split="test_shapes", observations=8, interactions=1, seed=7), out=data,
            executor="serial", progress=False)
    figures = part_kind_figures(policy=Policy.from_checkpoint(SHIPPED_HEAD), data=str(data), setting="so3")
    r = figures["recall"]
    assert figures["clouds"] == 8, figures
    # Measured on these clouds: 0.765 / 0.371 / 0.993; the head as its stage starts (the release's
    # encoder copied, a fresh MLP, torch seed 0) 0.054 / 0.372 / 0.477. Over 300 held-out clouds:
    # 0.838 / 0.724 / 0.619 (models/README.md). The carcass and the drawers tell a trained head
    # from a fresh one.
    assert r["fixed"] >= 0.65 and r["door"] >= 0.3 and r["drawer"] >= 0.9, r
    # The handle output (measured): 203 handle points of 16 384, recall 0.709 and
    # precision 0.064 at P >= 0.5, 5.1 times the handle points' share. A head that knows nothing
    # finds handles at their share (1.2 %); over 300 held-out clouds: models/README.md.
    h = figures["handle"]
    share = h["points"] / sum(map(sum, figures["confusion"]))
    assert h["recall"] >= 0.6 and h["precision"] >= 3 * share, (h, share)


def test_feature_spreads_tell_the_shipped_baseline_collapsed_and_a_sound_encoder_not(held_out, tmp_path, capsys):
    """The check a model passes before it ships, each level's mean over the held-out clouds: the
    shipped baseline (per-point LayerNorm) collapsed, EqvAfford and a fresh Where2Act backbone not."""
    from eqv_planner.apps.cli import main
    from eqv_planner.evaluation.heldout import feature_spreads
    from eqv_planner.learning.checkpoint import build_model
    from eqv_planner.learning.metrics import COLLAPSED

    shipped = Policy.from_checkpoint(ROOT / "models/where2act_pushpull_z/checkpoint.pt")
    levels = feature_spreads(policy=shipped, data=held_out, setting="so3", clouds=3)
    assert list(levels) == ["sa0", "sa1", "sa2", "sa3", "fp0", "fp1", "fp2", "fp3"]
    per_cloud = [shipped.model.feature_spreads(o)
                 for _, o, _ in held_out_units(data=held_out, setting="so3", max_units=3)]
    assert levels["fp0"] == pytest.approx(np.mean([r["fp0"] for r in per_cloud]), rel=1e-12)
    assert min(levels.values()) < COLLAPSED
    torch.manual_seed(0)
    fresh = feature_spreads(policy=Policy(build_model(kind="where2act").eval()), data=held_out, clouds=3)
    assert all(v > 10 * COLLAPSED for k, v in fresh.items() if k != "sa3"), fresh  # 8 centroids: too few to vary
    eqv = feature_spreads(policy=Policy.from_checkpoint(ROOT / "models/eqvafford_pushpull_z/checkpoint.pt"),
                          data=held_out, clouds=3)
    assert list(eqv) == ["out"] and eqv["out"] > 10 * COLLAPSED
    # evaluate --data records them and says where the features collapsed.
    out = tmp_path / "h.json"
    assert main(["evaluate", "--checkpoint", str(ROOT / "models/where2act_pushpull_z/checkpoint.pt"), "--episodes",
                 "0", "--split", "train-cats", "--data", str(held_out), "--out", str(out)]) == 0
    stored = __import__("json").loads(out.read_text())["feature_spread"]
    assert stored == feature_spreads(policy=shipped, data=held_out, setting="z")
    assert "(collapsed at " in capsys.readouterr().out
