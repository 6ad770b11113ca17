"""The part-kind stage of `eqv-planner train` on a tiny real dataset, the kind prior in Policy and
through `evaluate --kind-prior`, its own table in the report, and the shipped part-kind head."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import torch

from eqv_planner.data.collect import CollectConfig
from eqv_planner.data.dataset import Dataset
from eqv_planner.data.loader import CloudLoader
from eqv_planner.data.run import collect
from eqv_planner.decide.policy import Policy
from eqv_planner.evaluation.report import report
from eqv_planner.learning.checkpoint import load_checkpoint
from eqv_planner.learning.part_kind import KindPrior
from eqv_planner.training.config import TrainConfig
from eqv_planner.training.loop import train
from eqv_planner.types import PART_KINDS

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "models/eqvafford_pushpull_z/checkpoint.pt"
SHIPPED_HEAD = ROOT / "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"
# The part-kind head the shipped head's handle stage started from (configs/train_eqvafford_part_kind_handle.yaml).
KIND_HEAD_SHA256 = "113ff7ba3bf1e785e8f542b99f7a79c09424ffdb03d47021e06ea1856774a06f"
TINY = dict(batch_size=16, clouds_per_batch=2, n_points=256, val_every=5, val_batches=1, proposals=4)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("part_kind") / "ds"
    collect(config=CollectConfig(observations=8, interactions=8, seed=5), out=out, executor="serial", progress=False)
    return out


@pytest.fixture(scope="module")
def head_run(dataset, tmp_path_factory):
    """The shipped release, warm-started, with 20 part-kind steps and no policy step."""
    out = tmp_path_factory.mktemp("part_kind_run") / "run"
    cfg = TrainConfig(data=str(dataset), init_from=str(SHIPPED), steps=[0, 0, 0, 0], part_kind_steps=20,
                      checkpoint_every_s=0.0, lr=3e-3, **TINY)
    train(config=cfg, out=out, progress=False)
    return out, cfg


def test_cloud_loader_draws_whole_labelled_clouds(dataset):
    ds = Dataset(dataset)
    batch = CloudLoader(ds, clouds=3, n_points=300, seed=0).batch()
    assert batch.points.shape == batch.normals.shape == (3, 300, 3) and batch.part_kind.shape == (3, 300)
    assert batch.points.dtype == np.float32 and batch.part_kind.dtype == np.int64
    # Each point keeps its own label: look every batch point up in the clouds it may come from.
    clouds = [ds.load(e).observation for e in ds.entries]
    for points, kinds in zip(batch.points, batch.part_kind):
        o = next(o for o in clouds if np.isin(points[:5, 0], o.p_W[:, 0].astype(np.float32)).all())
        lookup = {tuple(p): k for p, k in zip(o.p_W.astype(np.float32), o.part_kind)}
        assert [lookup[tuple(p)] for p in points] == kinds.tolist()
    assert CloudLoader(ds, clouds=100, n_points=0, seed=0).batch().points.shape[0] == len(ds)
    with pytest.raises(ValueError, match="clouds=0: must be an integer >= 1"):
        CloudLoader(ds, clouds=0, n_points=10, seed=0)


def test_the_part_kind_stage_trains_the_head_alone_and_logs_it(head_run):
    out, cfg = head_run
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == list(range(1, 21)) and {r["stage"] for r in rows} == {"part_kind"}
    losses = [r["part_kind"] for r in rows]
    assert np.mean(losses[-5:]) < np.mean(losses[:5])  # it learns the labels
    val = [r for r in rows if "val_recall_door" in r]
    assert [r["step"] for r in val] == [5, 10, 15, 20]
    assert all(0 <= r[f"val_recall_{k}"] <= 1 or np.isnan(r[f"val_recall_{k}"]) for r in val for k in PART_KINDS)
    model, meta = load_checkpoint(path=out / "checkpoint.pt")
    release, _ = load_checkpoint(path=SHIPPED)
    assert model.has_part_kind() and meta["stage"] == "part_kind" and meta["step"] == 20
    # The policy is the release's, bit for bit; the head's encoder has moved off the copy it started as.
    sr, sm = release.state_dict(), model.state_dict()
    assert all(torch.equal(sr[k], sm[k]) for k in sr)
    assert set(sm) - set(sr) == {k for k in sm if k.startswith("part_kind_head.")}
    assert not torch.equal(sm["part_kind_head.encoder.edges.0.feat_nb.weight"], sr["encoder.edges.0.feat_nb.weight"])


def test_a_killed_part_kind_stage_resumes_from_its_head(dataset, head_run, tmp_path, monkeypatch):
    import eqv_planner.training.stages as train_module

    cfg = TrainConfig(data=str(dataset), init_from=str(SHIPPED), steps=[0, 0, 0, 0], part_kind_steps=6,
                      checkpoint_every_s=0.0, lr_schedule="cosine", **TINY)
    real, calls = train_module.part_kind_loss, []

    def dies_at_step_4(*args):
        calls.append(1)
        if len(calls) == 4:
            raise KeyboardInterrupt  # killed between its checkpoints of steps 3 and 4
        return real(*args)

    monkeypatch.setattr(train_module, "part_kind_loss", dies_at_step_4)
    with pytest.raises(KeyboardInterrupt):
        train(config=cfg, out=tmp_path / "run", progress=False)
    monkeypatch.setattr(train_module, "part_kind_loss", real)
    at_kill, _ = load_checkpoint(path=tmp_path / "run/checkpoint.pt")
    copied = {k: v.clone() for k, v in at_kill.part_kind_head.state_dict().items()}
    seen = []
    monkeypatch.setattr(type(at_kill), "add_part_kind_head",
                        lambda self: seen.append(self.has_part_kind()) or None)
    summary = train(config=cfg, out=tmp_path / "run", resume=True, progress=False)
    assert summary.steps == 6 and seen == [True]  # the head came back from the checkpoint, not copied again
    rows = [json.loads(line) for line in (tmp_path / "run/metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == list(range(1, 7))
    # The resumed steps take the rates of the schedule, not a schedule restarted at the kill.
    assert [r["lr"] for r in rows] == pytest.approx([cfg.lr * 0.5 * (1 + np.cos(np.pi * i / 6)) for i in range(6)])
    done, _ = load_checkpoint(path=tmp_path / "run/checkpoint.pt")
    assert any(not torch.equal(v, copied[k]) for k, v in done.part_kind_head.state_dict().items())


def test_a_balanced_part_kind_stage_weighs_each_kind_by_its_share_of_the_training_points(dataset, tmp_path,
                                                                                         monkeypatch):
    import eqv_planner.training.stages as train_module

    real, seen = train_module.part_kind_loss, []
    monkeypatch.setattr(train_module, "part_kind_loss", lambda *a: seen.append(a[2]) or real(*a))
    cfg = TrainConfig(data=str(dataset), init_from=str(SHIPPED), steps=[0, 0, 0, 0], part_kind_steps=2,
                      checkpoint_every_s=0.0, part_kind_balance=1.0, **TINY)
    train(config=cfg, out=tmp_path / "run", progress=False)
    ds = Dataset(str(dataset))
    counts = train_module.kind_counts(ds.select(lambda e: not train_module.is_validation(e)))
    assert counts.sum() > 0 and (counts > 0).all()  # the tiny set holds every kind, so weights differ
    share = counts / counts.sum()
    assert len(seen) == 2 and all(w is not None for w in seen)
    assert (share * seen[0].numpy()) == pytest.approx(np.full(3, 1 / 3))
    rows = [json.loads(line) for line in (tmp_path / "run/metrics.jsonl").read_text().splitlines()]
    assert "lr" not in rows[0]  # a constant rate is not logged step by step
    seen.clear()
    train(config=dataclasses.replace(cfg, part_kind_balance=0.0), out=tmp_path / "plain", progress=False)
    assert seen == [None, None]


def test_part_kind_steps_are_checked_by_name(dataset):
    with pytest.raises(ValueError, match=r"train.part_kind_balance=-0.5: must be a number in \[0, 2\]"):
        TrainConfig(data=str(dataset), part_kind_balance=-0.5)
    with pytest.raises(ValueError, match="train.part_kind_balance=True"):
        TrainConfig(data=str(dataset), part_kind_balance=True)
    with pytest.raises(ValueError, match=r"train.lr_schedule='linear': allowed \['constant', 'cosine'\]"):
        TrainConfig(data=str(dataset), lr_schedule="linear")
    with pytest.raises(ValueError, match="train.part_kind_steps=-1: must be an integer >= 0"):
        TrainConfig(data=str(dataset), part_kind_steps=-1)
    with pytest.raises(ValueError, match="train.part_kind_steps=5: .*'eqvafford' only, not 'where2act'"):
        TrainConfig(model="where2act", data=str(dataset), part_kind_steps=5)
    with pytest.raises(ValueError, match=r"train.steps=\[1, 2, 3, 4, 5\]: 4 non-negative counts"):
        TrainConfig(data=str(dataset), steps=[1, 2, 3, 4, 5])


def test_the_kind_prior_weights_the_map_and_moves_the_top_point(dataset, head_run, monkeypatch):
    out, _ = head_run
    policy = Policy.from_checkpoint(out / "checkpoint.pt")
    ds = Dataset(dataset)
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


def test_evaluate_kind_prior_through_the_cli(head_run, tmp_path, task_success_calls, capsys):
    from eqv_planner.apps.cli import main

    out, _ = head_run
    assert main(["evaluate", "--checkpoint", str(out / "checkpoint.pt"), "--episodes", "1", "--kind-prior", "0.25",
                 "--kind-prior-min-points", "5", "--out", str(tmp_path / "prior.json")]) == 0
    assert [(kw["config"].kind_prior.power, kw["config"].kind_prior.min_points) for kw in task_success_calls] == \
        [(0.25, 5)] * 4
    assert ("part-kind prior: the map x P(the task's part kind)^0.25, where the head finds >= 5 points of that kind"
            in capsys.readouterr().out)
    saved = json.loads((tmp_path / "prior.json").read_text())
    assert saved["kind_prior"] == 0.25 and saved["kind_prior_min_points"] == 5
    assert sum(sum(s["outcomes"].values()) for s in saved["success"].values()) == 4
    assert main(["evaluate", "--checkpoint", str(out / "checkpoint.pt"), "--episodes", "1",
                 "--kind-prior-min-points", "5"]) == 2
    assert "--kind-prior-min-points 5: gates the part-kind prior; give --kind-prior POWER too" in \
        capsys.readouterr().err
    assert main(["evaluate", "--checkpoint", str(out / "checkpoint.pt"), "--episodes", "1", "--kind-prior", "0.25",
                 "--kind-prior-min-points", "-2"]) == 2
    assert "kind_prior.min_points=-2: must be an integer >= 0" in capsys.readouterr().err
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--kind-prior", "0.25"]) == 2
    assert "evaluate.kind_prior.power=0.25: this 'eqvafford' checkpoint" in capsys.readouterr().err
    assert main(["evaluate", "--checkpoint", str(out / "checkpoint.pt"), "--episodes", "1", "--kind-prior", "-1"]) == 2
    assert "kind_prior.power=-1.0: must be a finite number > 0" in capsys.readouterr().err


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


def test_held_out_part_kind_figures_are_the_same_in_z_and_so3(dataset, head_run, tmp_path, capsys):
    from eqv_planner.apps.cli import main
    from eqv_planner.evaluation.heldout import part_kind_figures
    from eqv_planner.evaluation.protocol import EvalConfig, evaluate

    out, _ = head_run
    figures = {}
    for setting in ("z", "so3"):
        r = evaluate(config=EvalConfig(checkpoint=str(out / "checkpoint.pt"), setting=setting, split="train",
                                       episodes=0, data=str(dataset)), out=str(tmp_path / f"{setting}.json"),
                     progress=False)
        assert r.success == {} and r.part_kind["clouds"] == len(Dataset(dataset))
        assert r.f1 and r.affordance  # the same pass gave the critic's and the map's figures
        figures[setting] = r.part_kind
    # The one pass counts what the head-only pass counts.
    assert part_kind_figures(policy=Policy.from_checkpoint(out / "checkpoint.pt"), data=str(dataset),
                             setting="so3") == figures["so3"]
    n_points = sum(len(Dataset(dataset).load(e).observation.p_W) for e in Dataset(dataset).entries)
    assert np.sum(figures["z"]["confusion"]) == n_points
    # Each cloud moved to an SO(3) pose: the head, invariant, labels the points as in z (float32
    # round-off may flip a near-tie; a non-invariant head moves far more than 0.1 % of them).
    moved = np.abs(np.array(figures["z"]["confusion"]) - np.array(figures["so3"]["confusion"])).sum() / 2
    assert moved <= 0.001 * n_points
    with pytest.raises(ValueError, match="so3.json holds no episodes"):
        report(results=[str(tmp_path / "so3.json")], out=str(tmp_path / "R"))
    assert main(["evaluate", "--checkpoint", str(out / "checkpoint.pt"), "--episodes", "0"]) == 2
    assert "evaluate.episodes=0: must be >= 1 (0: the held-out figures alone, which need evaluate.data)" in \
        capsys.readouterr().err
    assert main(["evaluate", "--checkpoint", str(out / "checkpoint.pt"), "--episodes", "0", "--split", "train",
                 "--data", str(dataset)]) == 0
    assert "part-kind head: recall fixed " in capsys.readouterr().out
    # The release has no head: no such figures.
    assert evaluate(config=EvalConfig(checkpoint=str(SHIPPED), split="train", episodes=0, data=str(dataset)),
                    progress=False).part_kind == {}


def test_a_part_kind_run_through_the_cli_reports_the_heads_recall_and_no_critic_f1(dataset, tmp_path, capsys):
    from eqv_planner.apps.cli import main

    config = tmp_path / "head.yaml"
    config.write_text("\n".join([f"data: {dataset}", f"init_from: {SHIPPED}", "steps: [0, 0, 0, 0]",
                                 "part_kind_steps: 2", "part_kind_balance: 0.5", "lr_schedule: cosine",
                                 *(f"{k}: {v}" for k, v in TINY.items())]) + "\n")
    assert main(["train", "--config", str(config), "--out", str(tmp_path / "run"), "--threads", "1"]) == 0
    out = capsys.readouterr()
    assert "2 steps, part-kind recall fixed " in out.out and "validation F1" not in out.out
    assert "part-kind loss weights fixed " in out.err + out.out
    rows = [json.loads(line) for line in (tmp_path / "run/metrics.jsonl").read_text().splitlines()]
    assert [r["lr"] for r in rows] == pytest.approx([1e-3, 0.5e-3])
    # A handle stage through the CLI: its precision and recall in the summary.
    config.write_text("\n".join([f"data: {dataset}", f"init_from: {tmp_path / 'run/checkpoint.pt'}",
                                 "steps: [0, 0, 0, 0]", "handle_steps: 2",
                                 *(f"{k}: {v}" for k, v in TINY.items())]) + "\n")
    assert main(["train", "--config", str(config), "--out", str(tmp_path / "handle"), "--threads", "1"]) == 0
    out = capsys.readouterr()
    assert "2 steps, handle precision " in out.out and " recall " in out.out and "handle points " in out.err + out.out


@pytest.fixture(scope="module")
def handle_run(dataset, head_run, tmp_path_factory):
    """head_run's checkpoint with 20 handle steps on whole clouds (handles are 0.7 % of the points)."""
    out = tmp_path_factory.mktemp("handle_run") / "run"
    cfg = TrainConfig(data=str(dataset), init_from=str(head_run[0] / "checkpoint.pt"), steps=[0, 0, 0, 0],
                      handle_steps=20, checkpoint_every_s=0.0, lr=1e-2, **{**TINY, "n_points": 0})
    train(config=cfg, out=out, progress=False)
    return out, cfg


def test_cloud_batches_carry_the_handle_labels_of_their_whole_clouds(dataset):
    from eqv_planner.sim.part_geometry import handle_points

    ds = Dataset(dataset)
    clouds = [ds.load(e).observation for e in ds.entries]
    labels = [handle_points(o.p_W, o.n_W, o.part_id) for o in clouds]
    assert sum(int(h.sum()) for h in labels) > 0  # the tiny set shows handles
    batch = CloudLoader(ds, clouds=4, n_points=300, seed=1).batch()
    assert batch.handle.shape == (4, 300) and batch.handle.dtype == bool
    for points, handle in zip(batch.points, batch.handle):
        k = next(k for k, o in enumerate(clouds) if np.isin(points[:5, 0], o.p_W[:, 0].astype(np.float32)).all())
        lookup = {tuple(p): h for p, h in zip(clouds[k].p_W.astype(np.float32), labels[k])}
        assert [lookup[tuple(p)] for p in points] == handle.tolist()


def test_the_handle_stage_trains_the_handle_output_alone_and_logs_it(dataset, head_run, handle_run):
    import eqv_planner.training.stages as train_module

    out, cfg = handle_run
    rows = [json.loads(line) for line in (out / "metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == list(range(1, 21)) and {r["stage"] for r in rows} == {"handle"}
    val = [r for r in rows if "val_handle_recall" in r]
    assert [r["step"] for r in val] == [5, 10, 15, 20]
    assert all(0 <= r[k] <= 1 or np.isnan(r[k]) for r in val for k in ("val_handle_precision", "val_handle_recall"))
    model, meta = load_checkpoint(path=out / "checkpoint.pt")
    start, _ = load_checkpoint(path=head_run[0] / "checkpoint.pt")
    assert model.has_handle() and meta["stage"] == "handle" and meta["step"] == 20
    # The policy and P(kind) are the start's bit for bit, batch-norm statistics included.
    s0, s1 = start.state_dict(), model.state_dict()
    assert all(torch.equal(s0[k], s1[k]) for k in s0)
    assert set(s1) - set(s0) == {k for k in s1 if k.startswith("part_kind_head.handle_head.")} != set()
    assert (out / "curves.png").stat().st_size > 0
    # It learns the labels: over every point of the set, its loss is below that of the best
    # constant, P = 0.5 (the loss weights the halves alike), which is log 2 x 2 (1 - handle share).
    from eqv_planner.learning.common import observation_tensors
    from eqv_planner.learning.part_kind import handle_loss
    from eqv_planner.sim.part_geometry import handle_points
    from eqv_planner.training.stages import handle_counts

    counts = handle_counts(Dataset(dataset).select(lambda e: not train_module.is_validation(e)))
    weight = float(counts[0] / counts[1])
    model.eval()
    got, constant = [], []
    for e in Dataset(dataset).entries:
        o = Dataset(dataset).load(e).observation
        labels = torch.as_tensor(handle_points(o.p_W, o.n_W, o.part_id))[None]
        with torch.no_grad():
            logits = model.part_kind_and_handle_logits(*observation_tensors(o))[1]
        got.append(float(handle_loss(logits, labels, weight)))
        constant.append(float(handle_loss(torch.zeros_like(logits), labels, weight)))
    assert np.mean(got) < 0.9 * np.mean(constant), (np.mean(got), np.mean(constant))


def test_a_handle_stage_needs_a_part_kind_head_and_is_checked_by_name(dataset, tmp_path):
    with pytest.raises(ValueError, match="train.handle_steps=-1: must be an integer >= 0"):
        TrainConfig(data=str(dataset), handle_steps=-1)
    with pytest.raises(ValueError, match="train.handle_steps=5: .*'eqvafford' only, not 'where2act'"):
        TrainConfig(model="where2act", data=str(dataset), handle_steps=5)
    cfg = TrainConfig(data=str(dataset), init_from=str(SHIPPED), steps=[0, 0, 0, 0], handle_steps=5, **TINY)
    with pytest.raises(ValueError, match="train.handle_steps=5: the handle output reads a part-kind head's features"):
        train(config=cfg, out=tmp_path / "run", progress=False)


def test_one_run_trains_a_part_kind_head_then_its_handle_output(dataset, tmp_path):
    cfg = TrainConfig(data=str(dataset), init_from=str(SHIPPED), steps=[0, 0, 0, 0], part_kind_steps=2,
                      handle_steps=2, checkpoint_every_s=0.0, **TINY)
    train(config=cfg, out=tmp_path / "run", progress=False)
    rows = [json.loads(line) for line in (tmp_path / "run/metrics.jsonl").read_text().splitlines()]
    assert [r["stage"] for r in rows] == ["part_kind", "part_kind", "handle", "handle"]
    assert "val_recall_door" in rows[1] and "val_handle_recall" in rows[3]
    model, meta = load_checkpoint(path=tmp_path / "run/checkpoint.pt")
    assert model.has_handle() and meta["stage"] == "handle"


def test_the_handle_prior_weights_the_map_by_p_handle_as_well(dataset, head_run, handle_run, monkeypatch):
    policy = Policy.from_checkpoint(handle_run[0] / "checkpoint.pt")
    ds = Dataset(dataset)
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


def test_evaluate_handle_prior_through_the_cli_weights_the_pulls_only(head_run, handle_run, tmp_path, monkeypatch,
                                                                     capsys):
    from eqv_planner.apps.cli import main

    seen = []
    real = Policy.decide

    def spy(self, **kw):
        seen.append((kw["primitive"], kw["kind_prior"].handle_power))
        return real(self, **{**kw, "proposals": 4})

    monkeypatch.setattr(Policy, "decide", spy)
    checkpoint = str(handle_run[0] / "checkpoint.pt")
    assert main(["evaluate", "--checkpoint", checkpoint, "--episodes", "1", "--kind-prior", "0.125",
                 "--kind-prior-min-points", "5", "--handle-prior", "0.5", "--out", str(tmp_path / "h.json")]) == 0
    assert sorted(set(seen)) == [("pulling", 0.5), ("pushing", 0.0)]
    assert "; on pulls also x P(handle)^0.5" in capsys.readouterr().out
    saved = json.loads((tmp_path / "h.json").read_text())
    assert saved["handle_prior"] == 0.5 and saved["kind_prior"] == 0.125
    for args, message in (
            (["--handle-prior", "0.5"], "--handle-prior 0.5: weights the part-kind prior's map on pulls; give "
                                        "--kind-prior POWER too"),
            (["--kind-prior", "0.125", "--handle-prior", "-1"],
             "kind_prior.handle_power=-1.0: must be a finite number >= 0"),
            (["--kind-prior", "0.125", "--handle-prior", "nan"],
             "kind_prior.handle_power=nan: must be a finite number >= 0")):
        assert main(["evaluate", "--checkpoint", checkpoint, "--episodes", "1", *args]) == 2
        assert message in capsys.readouterr().err
    assert main(["evaluate", "--checkpoint", str(head_run[0] / "checkpoint.pt"), "--episodes", "1", "--kind-prior",
                 "0.125", "--handle-prior", "0.5"]) == 2
    err = capsys.readouterr().err
    assert "evaluate.kind_prior.handle_power=0.5: the part-kind head of this checkpoint" in err
    assert "has no handle output" in err


def test_held_out_figures_give_the_handle_outputs_precision_and_recall(dataset, head_run, handle_run, capsys,
                                                                    tmp_path):
    from eqv_planner.apps.cli import main
    from eqv_planner.evaluation.heldout import held_out_units, part_kind_figures
    from eqv_planner.sim.part_geometry import handle_points

    policy = Policy.from_checkpoint(handle_run[0] / "checkpoint.pt")
    h = part_kind_figures(policy=policy, data=str(dataset), setting="so3")["handle"]
    ds = Dataset(dataset)
    pred, truth = [], []
    for _, o, _ in held_out_units(data=ds, setting="so3"):
        pred.append(policy.model.part_kind_and_handle_probs(o)[1] >= 0.5)
        truth.append(handle_points(o.p_W, o.n_W, o.part_id))
    pred, truth = np.concatenate(pred), np.concatenate(truth)
    assert h["points"] == truth.sum() > 0 and h["predicted"] == pred.sum()
    assert h["recall"] == pytest.approx((pred & truth).sum() / truth.sum())
    assert h["precision"] == pytest.approx((pred & truth).sum() / pred.sum())
    # The CLI prints the figures it writes (the z setting's, its default): the printed precision is
    # the stored one's rounding, not a second computation's.
    out = tmp_path / "heldout.json"
    assert main(["evaluate", "--checkpoint", str(handle_run[0] / "checkpoint.pt"), "--episodes", "0", "--split",
                 "train", "--data", str(dataset), "--out", str(out)]) == 0
    stored = _handle_figures(json.loads(out.read_text()))
    assert f"handle output: precision {stored['precision']:.3f}, recall {stored['recall']:.3f}" in capsys.readouterr().out
    # A head without the output gives no such figure.
    assert "handle" not in part_kind_figures(policy=Policy.from_checkpoint(head_run[0] / "checkpoint.pt"),
                                             data=str(dataset))


def _handle_figures(result: dict) -> dict:
    """The handle output's figures in an evaluation JSON."""
    return result["part_kind"]["handle"]
