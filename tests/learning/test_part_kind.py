"""The part-kind head: invariant P(kind) and P(handle) under SE(3) (float64 and float32), a warm
start that copies the model's encoder, a checkpoint round trip, the handle labels, and the kind
prior's bad values named."""

import numpy as np
import pytest
import torch

from eqv_planner.learning.checkpoint import build_model, load_checkpoint, save_checkpoint
from eqv_planner.learning.equivariance import assert_equivariant, random_cloud, random_rotation
from eqv_planner.learning.part_kind import (
    KindPrior,
    confusion,
    handle_loss,
    handle_precision_recall,
    kind_weights,
    part_kind_loss,
    recall,
)
from eqv_planner.sim.part_geometry import handle_points
from eqv_planner.types import PART_KINDS


def _model_with_head(dtype=torch.float64, *, handle=False):
    torch.manual_seed(0)
    model = build_model(kind="eqvafford")
    model.add_part_kind_head()
    if handle:
        model.add_handle_head()
    # A trained head's encoder differs from the policy's: perturb it so the check sees a head of its own.
    with torch.no_grad():
        for p in model.part_kind_head.parameters():
            p.add_(0.05 * torch.randn_like(p))
    return model.to(dtype).eval()


@pytest.mark.parametrize("dtype", [torch.float64, torch.float32], ids=["float64", "float32"])
def test_part_kind_and_handle_probabilities_are_se3_invariant(dtype):
    model = _model_with_head(dtype, handle=True)
    points = random_cloud(n=600, batch=2, dtype=dtype, seed=0)
    report = assert_equivariant(model, points, generator=torch.Generator().manual_seed(0))
    assert {"invariant:part_kind", "invariant:handle"} <= set(report.errors)
    if dtype == torch.float64:
        assert report.errors["invariant:part_kind"] < 1e-9 and report.errors["invariant:handle"] < 1e-9
    # The check can fail: probabilities of a cloud deformed (not moved) differ.
    with torch.no_grad():
        kinds, handle = model.part_kind_and_handle_logits(points)
        assert torch.equal(kinds, model.part_kind_logits(points)) and handle.shape == points.shape[:2]
        R = random_rotation(torch.Generator().manual_seed(1), dtype)
        k2, h2 = model.part_kind_and_handle_logits(points @ R.T * torch.tensor([1.0, 1.0, 1.5], dtype=dtype))
    assert float((torch.softmax(kinds, -1) - torch.softmax(k2, -1)).abs().max()) > 1e-3
    assert float((torch.sigmoid(handle) - torch.sigmoid(h2)).abs().max()) > 1e-3


def test_the_head_starts_from_the_models_encoder_and_trains_alone():
    torch.manual_seed(0)
    model = build_model(kind="eqvafford")
    assert not model.has_part_kind()
    with pytest.raises(ValueError, match="no part-kind head"):
        model.part_kind_logits(random_cloud(n=64, dtype=torch.float32))
    model.add_part_kind_head()
    assert model.has_part_kind() and model.config.part_kind
    ref = model.encoder.state_dict()
    assert all(torch.equal(v, ref[k]) for k, v in model.part_kind_head.encoder.state_dict().items())
    head = {id(p) for p in model.part_kind_head.parameters()}
    assert {id(p) for p in model.stage_parameters("part_kind")} == head
    for stage in ("critic", "actor", "affordance", "joint"):
        assert not head & {id(p) for p in model.stage_parameters(stage)}, stage
    # The head is not a view of the policy's encoder: training it leaves that alone.
    before = {k: v.clone() for k, v in model.encoder.state_dict().items()}
    model.train()
    points = random_cloud(n=128, batch=2, dtype=torch.float32, seed=1)
    labels = torch.randint(len(PART_KINDS), (2, 128))
    opt = torch.optim.Adam(model.stage_parameters("part_kind"), 1e-2)
    for _ in range(3):
        loss = part_kind_loss(model.part_kind_logits(points), labels)
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert all(torch.equal(v, before[k]) for k, v in model.encoder.state_dict().items())
    assert not torch.equal(model.part_kind_head.encoder.edges[0].feat_nb.weight, before["edges.0.feat_nb.weight"])


def test_a_checkpoint_keeps_the_head_and_old_ones_load_without(tmp_path):
    model = _model_with_head(torch.float32)
    save_checkpoint(path=tmp_path / "c.pt", model=model)
    loaded, _ = load_checkpoint(path=tmp_path / "c.pt")
    assert loaded.has_part_kind()
    points = random_cloud(n=200, dtype=torch.float32, seed=2)
    with torch.no_grad():
        assert torch.equal(loaded.part_kind_logits(points), model.part_kind_logits(points))
    plain = build_model(kind="eqvafford")
    payload = plain.config.to_dict()
    del payload["part_kind"]  # a checkpoint config without the field
    assert not build_model(kind="eqvafford", config=payload).has_part_kind()
    with pytest.raises(ValueError, match="'eqvafford' models only; this one is 'where2act'"):
        build_model(kind="where2act").add_part_kind_head()


def test_confusion_and_recall_count_per_kind():
    truth = np.array([0, 0, 1, 1, 1, 2])
    pred = np.array([0, 1, 1, 1, 0, 0])
    conf = confusion(pred, truth)
    assert conf.tolist() == [[1, 1, 0], [1, 2, 0], [1, 0, 0]]
    r = recall(conf)
    assert r == {"fixed": 0.5, "door": pytest.approx(2 / 3), "drawer": 0.0}
    assert np.isnan(recall(confusion(np.array([0]), np.array([0])))["door"])


@pytest.mark.parametrize("kwargs, match", [
    (dict(part_kind="fixed"), r"kind_prior.part_kind='fixed': allowed \['door', 'drawer'\]"),
    (dict(part_kind="door", power=0), "kind_prior.power=0: must be a finite number > 0"),
    (dict(part_kind="door", power=-1.0), "kind_prior.power=-1.0"),
    (dict(part_kind="door", power=float("nan")), "kind_prior.power=nan"),
    (dict(part_kind="door", power=True), "kind_prior.power=True"),
])
def test_kind_prior_names_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        KindPrior(**kwargs)


def test_a_gated_kind_prior_applies_only_where_the_head_finds_enough_of_the_kind():
    probs = np.array([[0.5, 0.5, 0.0], [0.1, 0.6, 0.3], [0.2, 0.2, 0.6], [0.9, 0.1, 0.0]])
    door = KindPrior(part_kind="door", power=1.0, min_points=2)  # 2 points of P(door) >= 0.5
    assert door.applies(probs) and door.weight(probs) == pytest.approx([0.5, 0.6, 0.2, 0.1])
    drawer = KindPrior(part_kind="drawer", power=1.0, min_points=2)  # 1 point of P(drawer) >= 0.5
    assert not drawer.applies(probs) and drawer.weight(probs) == pytest.approx([1.0, 1.0, 1.0, 1.0])
    assert KindPrior(part_kind="drawer", power=1.0).weight(probs) == pytest.approx([0.0, 0.3, 0.6, 0.0])
    for bad in (-1, 2.5, True):
        with pytest.raises(ValueError, match=f"kind_prior.min_points={bad!r}: must be an integer >= 0"):
            KindPrior(part_kind="door", min_points=bad)


def test_kind_prior_weight_is_the_kinds_probability_to_the_power():
    probs = np.array([[0.5, 0.25, 0.25], [0.0, 1.0, 0.0], [0.2, 0.0, 0.8]])
    assert KindPrior(part_kind="door", power=0.5).weight(probs) == pytest.approx([0.5, 1.0, 0.0])
    assert KindPrior(part_kind="drawer", power=2).weight(probs) == pytest.approx([0.0625, 0.0, 0.64])


def test_kind_weights_make_each_kinds_share_of_the_loss_equal_at_balance_one():
    counts = np.array([560, 290, 150])
    share = counts / counts.sum()
    assert kind_weights(counts, 0.0) == pytest.approx([1.0, 1.0, 1.0])
    w1 = kind_weights(counts, 1.0)
    assert share * w1 == pytest.approx(np.full(3, 1 / 3))  # every kind weighs alike
    assert float((share * w1).sum()) == pytest.approx(1.0)  # mean 1 over the points
    w = kind_weights(counts, 0.5)
    assert w[2] > w[1] > w[0] and w == pytest.approx(share ** -0.5 / (share ** 0.5).sum())
    assert kind_weights(np.array([10, 0, 30]), 1.0) == pytest.approx([2.0, 0.0, 2 / 3])  # a kind with no points


def test_the_weighted_loss_is_the_weighted_mean_over_points():
    torch.manual_seed(0)
    logits, labels = torch.randn(2, 50, 3, dtype=torch.float64), torch.randint(3, (2, 50))
    weight = torch.tensor([0.5, 1.0, 3.0], dtype=torch.float64)
    nll = -torch.log_softmax(logits, -1).gather(-1, labels[..., None])[..., 0]
    w = weight[labels]
    assert float(part_kind_loss(logits, labels, weight)) == pytest.approx(float((w * nll).sum() / w.sum()))
    assert float(part_kind_loss(logits, labels)) == pytest.approx(float(nll.mean()))
    assert float(part_kind_loss(logits, labels, weight)) != pytest.approx(float(nll.mean()))


def test_the_handle_output_is_its_stages_only_parameters_and_survives_a_checkpoint(tmp_path):
    model = build_model(kind="eqvafford")
    assert not model.has_handle()
    with pytest.raises(ValueError, match="a handle output reads the part-kind head's features, and this model has none"):
        model.add_handle_head()
    model = _model_with_head(torch.float32, handle=True)
    assert model.has_handle() and model.config.part_kind_handle
    handle = {id(p) for p in model.part_kind_head.handle_head.parameters()}
    assert {id(p) for p in model.stage_parameters("handle")} == handle
    for stage in ("critic", "actor", "affordance", "joint"):
        assert not handle & {id(p) for p in model.stage_parameters(stage)}, stage
    save_checkpoint(path=tmp_path / "c.pt", model=model)
    loaded, _ = load_checkpoint(path=tmp_path / "c.pt")
    points = random_cloud(n=200, dtype=torch.float32, seed=2)
    with torch.no_grad():
        assert torch.equal(loaded.part_kind_and_handle_logits(points)[1], model.part_kind_and_handle_logits(points)[1])
    payload = _model_with_head(torch.float32).config.to_dict()
    del payload["part_kind_handle"]  # a head written before the handle output existed
    old = build_model(kind="eqvafford", config=payload)
    assert old.has_part_kind() and not old.has_handle()
    with pytest.raises(ValueError, match="this part-kind head has no handle output"):
        old.part_kind_and_handle_logits(points)


def test_handle_points_stand_proud_of_their_own_parts_front():
    # A door facing +z at z = 0 (points 0-5), its handle 3 cm off it (6-7) and a point 1 cm off
    # it (8, a bump, not a handle); a drawer facing +x at x = 1 (9-13) with a handle 2 cm off it
    # (14); the carcass (15-16) stands off the door's face but is no part.
    door = [[x, y, 0.0] for x in (0.0, 0.1, 0.2) for y in (0.0, 0.1)] + [[0.1, 0.05, 0.03], [0.12, 0.05, 0.03],
                                                                         [0.2, 0.05, 0.01]]
    drawer = [[1.0, y, z] for y, z in ((0, 0), (0.1, 0), (0, 0.1), (0.1, 0.1), (0.05, 0.05))] + [[1.02, 0.05, 0.02]]
    p_W = np.array(door + drawer + [[0.0, 0.0, 0.2], [0.1, 0.0, 0.2]])
    n_W = np.array([[0, 0, 1.0]] * len(door) + [[1.0, 0, 0]] * len(drawer) + [[0, 0, 1.0]] * 2)
    part_id = np.array([1] * len(door) + [2] * len(drawer) + [0, 0])
    assert np.flatnonzero(handle_points(p_W, n_W, part_id)).tolist() == [6, 7, 14]
    # Moved anywhere, the same points: with one normal per part, as here, the rule reads offsets
    # along each part's own normal (scattered normals move their per-axis median a little).
    R = random_rotation(torch.Generator().manual_seed(3), torch.float64).numpy()
    assert np.flatnonzero(handle_points(p_W @ R.T + [1.0, -2.0, 0.5], n_W @ R.T, part_id)).tolist() == [6, 7, 14]


def test_the_handle_loss_weighs_handle_points_and_precision_recall_count_them():
    logits, handle = torch.tensor([[0.0, 0.0, 0.0, 0.0]]), torch.tensor([[True, False, False, False]])
    bce = float(np.log(2))
    assert float(handle_loss(logits, handle, 1.0)) == pytest.approx(bce)
    assert float(handle_loss(logits, handle, 3.0)) == pytest.approx((3 * bce + 3 * bce) / 4)  # torch's pos_weight
    pr = handle_precision_recall(np.array([1, 1, 0, 0], bool), np.array([1, 0, 1, 0], bool))
    assert pr == {"precision": 0.5, "recall": 0.5}
    assert all(np.isnan(v) for v in handle_precision_recall(np.zeros(3, bool), np.zeros(3, bool)).values())


def test_a_handle_power_multiplies_every_clouds_weight_by_p_handle():
    probs = np.array([[0.5, 0.5, 0.0], [0.1, 0.6, 0.3], [0.2, 0.2, 0.6], [0.9, 0.1, 0.0]])
    handle = np.array([0.25, 1.0, 0.5, 0.04])
    assert KindPrior(part_kind="door", power=1.0, handle_power=0.5).weight(probs, handle) == \
        pytest.approx([0.5 * 0.5, 0.6, 0.2 * 0.5 ** 0.5, 0.1 * 0.2])
    # A gate that keeps the kind's factor off leaves the handle's on.
    gated = KindPrior(part_kind="drawer", power=1.0, min_points=2, handle_power=1.0)
    assert not gated.applies(probs) and gated.weight(probs, handle) == pytest.approx(handle)
    assert KindPrior(part_kind="door", power=1.0).weight(probs, handle) == pytest.approx([0.5, 0.6, 0.2, 0.1])
    with pytest.raises(ValueError, match=r"kind_prior.handle_power=0.5: needs P\(handle\)"):
        KindPrior(part_kind="door", handle_power=0.5).weight(probs)
    for bad in (-1.0, float("inf"), True):
        with pytest.raises(ValueError, match=f"kind_prior.handle_power={bad!r}: must be a finite number >= 0"):
            KindPrior(part_kind="door", handle_power=bad)
