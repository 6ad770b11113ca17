"""The part-kind and handle stages of `train` on a tiny real dataset."""

import dataclasses
import json

import numpy as np
import pytest
import torch
from part_kind_runs import SHIPPED, TINY

from eqv_planner.data.dataset import Dataset
from eqv_planner.learning.checkpoint import load_checkpoint
from eqv_planner.training.config import TrainConfig
from eqv_planner.training.loop import train
from eqv_planner.types import PART_KINDS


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


def test_a_killed_part_kind_stage_resumes_from_its_head(part_kind_dataset, head_run, tmp_path, monkeypatch):
    import eqv_planner.training.stages as train_module

    cfg = TrainConfig(data=str(part_kind_dataset), init_from=str(SHIPPED), steps=[0, 0, 0, 0], part_kind_steps=6,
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


def test_a_balanced_part_kind_stage_weighs_each_kind_by_its_share_of_the_training_points(part_kind_dataset, tmp_path,
                                                                                         monkeypatch):
    import eqv_planner.training.stages as train_module

    real, seen = train_module.part_kind_loss, []
    monkeypatch.setattr(train_module, "part_kind_loss", lambda *a: seen.append(a[2]) or real(*a))
    cfg = TrainConfig(data=str(part_kind_dataset), init_from=str(SHIPPED), steps=[0, 0, 0, 0], part_kind_steps=2,
                      checkpoint_every_s=0.0, part_kind_balance=1.0, **TINY)
    train(config=cfg, out=tmp_path / "run", progress=False)
    ds = Dataset(str(part_kind_dataset))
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


def test_part_kind_steps_are_checked_by_name(part_kind_dataset):
    with pytest.raises(ValueError, match=r"train.part_kind_balance=-0.5: must be a number in \[0, 2\]"):
        TrainConfig(data=str(part_kind_dataset), part_kind_balance=-0.5)
    with pytest.raises(ValueError, match="train.part_kind_balance=True"):
        TrainConfig(data=str(part_kind_dataset), part_kind_balance=True)
    with pytest.raises(ValueError, match=r"train.lr_schedule='linear': allowed \['constant', 'cosine'\]"):
        TrainConfig(data=str(part_kind_dataset), lr_schedule="linear")
    with pytest.raises(ValueError, match="train.part_kind_steps=-1: must be an integer >= 0"):
        TrainConfig(data=str(part_kind_dataset), part_kind_steps=-1)
    with pytest.raises(ValueError, match="train.part_kind_steps=5: .*'eqvafford' only, not 'where2act'"):
        TrainConfig(model="where2act", data=str(part_kind_dataset), part_kind_steps=5)
    with pytest.raises(ValueError, match=r"train.steps=\[1, 2, 3, 4, 5\]: 4 non-negative counts"):
        TrainConfig(data=str(part_kind_dataset), steps=[1, 2, 3, 4, 5])


def test_a_part_kind_run_through_the_cli_reports_the_heads_recall_and_no_critic_f1(part_kind_dataset, tmp_path, capsys):
    from eqv_planner.apps.cli import main

    config = tmp_path / "head.yaml"
    config.write_text("\n".join([f"data: {part_kind_dataset}", f"init_from: {SHIPPED}", "steps: [0, 0, 0, 0]",
                                 "part_kind_steps: 2", "part_kind_balance: 0.5", "lr_schedule: cosine",
                                 *(f"{k}: {v}" for k, v in TINY.items())]) + "\n")
    assert main(["train", "--config", str(config), "--out", str(tmp_path / "run"), "--threads", "1"]) == 0
    out = capsys.readouterr()
    assert "2 steps, part-kind recall fixed " in out.out and "validation F1" not in out.out
    assert "part-kind loss weights fixed " in out.err + out.out
    rows = [json.loads(line) for line in (tmp_path / "run/metrics.jsonl").read_text().splitlines()]
    assert [r["lr"] for r in rows] == pytest.approx([1e-3, 0.5e-3])
    # A handle stage through the CLI, its start given there (--init-from): its precision and recall in the summary.
    config.write_text("\n".join([f"data: {part_kind_dataset}", f"init_from: {SHIPPED}", "steps: [0, 0, 0, 0]",
                                 "handle_steps: 2", *(f"{k}: {v}" for k, v in TINY.items())]) + "\n")
    assert main(["train", "--config", str(config), "--out", str(tmp_path / "handle"), "--threads", "1",
                 "--init-from", str(tmp_path / "run/checkpoint.pt")]) == 0
    out = capsys.readouterr()
    assert "2 steps, handle precision " in out.out and " recall " in out.out and "handle points " in out.err + out.out
    saved = json.loads((tmp_path / "handle/train_config.json").read_text())
    assert saved["init_from"] == str(tmp_path / "run/checkpoint.pt")


def test_the_handle_stage_trains_the_handle_output_alone_and_logs_it(part_kind_dataset, head_run, handle_run):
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

    counts = handle_counts(Dataset(part_kind_dataset).select(lambda e: not train_module.is_validation(e)))
    weight = float(counts[0] / counts[1])
    model.eval()
    got, constant = [], []
    for e in Dataset(part_kind_dataset).entries:
        o = Dataset(part_kind_dataset).load(e).observation
        labels = torch.as_tensor(handle_points(o.p_W, o.n_W, o.part_id))[None]
        with torch.no_grad():
            logits = model.part_kind_and_handle_logits(*observation_tensors(o))[1]
        got.append(float(handle_loss(logits, labels, weight)))
        constant.append(float(handle_loss(torch.zeros_like(logits), labels, weight)))
    assert np.mean(got) < 0.9 * np.mean(constant), (np.mean(got), np.mean(constant))


def test_a_handle_stage_needs_a_part_kind_head_and_is_checked_by_name(part_kind_dataset, tmp_path):
    with pytest.raises(ValueError, match="train.handle_steps=-1: must be an integer >= 0"):
        TrainConfig(data=str(part_kind_dataset), handle_steps=-1)
    with pytest.raises(ValueError, match="train.handle_steps=5: .*'eqvafford' only, not 'where2act'"):
        TrainConfig(model="where2act", data=str(part_kind_dataset), handle_steps=5)
    cfg = TrainConfig(data=str(part_kind_dataset), init_from=str(SHIPPED), steps=[0, 0, 0, 0], handle_steps=5, **TINY)
    with pytest.raises(ValueError, match="train.handle_steps=5: the handle output reads a part-kind head's features"):
        train(config=cfg, out=tmp_path / "run", progress=False)


def test_one_run_trains_a_part_kind_head_then_its_handle_output(part_kind_dataset, tmp_path):
    cfg = TrainConfig(data=str(part_kind_dataset), init_from=str(SHIPPED), steps=[0, 0, 0, 0], part_kind_steps=2,
                      handle_steps=2, checkpoint_every_s=0.0, **TINY)
    train(config=cfg, out=tmp_path / "run", progress=False)
    rows = [json.loads(line) for line in (tmp_path / "run/metrics.jsonl").read_text().splitlines()]
    assert [r["stage"] for r in rows] == ["part_kind", "part_kind", "handle", "handle"]
    assert "val_recall_door" in rows[1] and "val_handle_recall" in rows[3]
    model, meta = load_checkpoint(path=tmp_path / "run/checkpoint.pt")
    assert model.has_handle() and meta["stage"] == "handle"
