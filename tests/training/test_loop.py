"""The training loop on a tiny real dataset: stages in order, metrics, curves and checkpoints, warm
starts and resumed runs."""

import dataclasses
import hashlib
import json

import pytest
import torch

from eqv_planner.learning.checkpoint import load_checkpoint
from eqv_planner.training.config import TrainConfig
from eqv_planner.training.loop import train


@pytest.mark.parametrize("model", ["eqvafford", "where2act"])
def test_staged_training_writes_metrics_curves_and_a_checkpoint(dataset, tmp_path, model, tiny):
    cfg = TrainConfig(model=model, data=str(dataset), **tiny)
    summary = train(config=cfg, out=tmp_path / "run", progress=False)
    assert summary.steps == 9
    rows = [json.loads(l) for l in (tmp_path / "run/metrics.jsonl").read_text().splitlines()]
    assert [r["step"] for r in rows] == list(range(1, 10))
    assert [r["stage"] for r in rows] == ["critic"] * 4 + ["actor"] * 2 + ["affordance"] * 2 + ["joint"]
    assert all("val_f1" in r and r["feature_spread"] > 0 for r in rows if r["step"] % 2 == 0)
    assert (tmp_path / "run/curves.png").stat().st_size > 1000
    loaded, meta = load_checkpoint(path=tmp_path / "run/checkpoint.pt")
    assert loaded.kind == model and meta["step"] == 9 and meta["train_config"]["data"] == str(dataset)
    with pytest.raises(ValueError, match="already holds a run"):
        train(config=cfg, out=tmp_path / "run", progress=False)


def test_warm_start_from_a_checkpoint(dataset, tmp_path, tiny):
    base = TrainConfig(data=str(dataset), **{**tiny, "steps": [2, 0, 0, 0]})
    train(config=base, out=tmp_path / "a", progress=False)
    a, _ = load_checkpoint(path=tmp_path / "a/checkpoint.pt")
    none = {**tiny, "steps": [0, 0, 0, 0]}
    train(config=TrainConfig(data=str(dataset), init_from=str(tmp_path / "a/checkpoint.pt"), **none),
          out=tmp_path / "b", progress=False)
    train(config=TrainConfig(data=str(dataset), **none), out=tmp_path / "c", progress=False)
    b, meta_b = load_checkpoint(path=tmp_path / "b/checkpoint.pt")
    c, meta_c = load_checkpoint(path=tmp_path / "c/checkpoint.pt")
    assert meta_b["init_from_sha256"] == hashlib.sha256((tmp_path / "a/checkpoint.pt").read_bytes()).hexdigest()
    assert meta_c["init_from_sha256"] == ""
    sa, sb, sc = a.state_dict(), b.state_dict(), c.state_dict()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)  # b starts (and, with no steps, ends) as a
    assert not all(torch.equal(sa[k], sc[k]) for k in sa)  # fresh weights differ
    with pytest.raises(ValueError, match="init_from=.*a 'eqvafford' checkpoint; train.model is 'where2act'"):
        train(config=TrainConfig(model="where2act", data=str(dataset), init_from=str(tmp_path / "a/checkpoint.pt"),
                                 **none), out=tmp_path / "d", progress=False)
    with pytest.raises(ValueError, match="train.init_from=.*nope.pt.*no such file"):
        train(config=TrainConfig(data=str(dataset), init_from=str(tmp_path / "nope.pt"), **none),
              out=tmp_path / "e", progress=False)


def test_a_resumed_warm_start_keeps_the_hash_of_its_start(dataset, tmp_path, tiny):
    start = tmp_path / "start.pt"
    train(config=TrainConfig(data=str(dataset), **{**tiny, "steps": [1, 0, 0, 0]}), out=tmp_path / "a", progress=False)
    (tmp_path / "a/checkpoint.pt").rename(start)
    want = hashlib.sha256(start.read_bytes()).hexdigest()
    cfg = TrainConfig(data=str(dataset), init_from=str(start), checkpoint_every_s=0.0, **{**tiny, "steps": [3, 0, 0, 0]})
    train(config=cfg, out=tmp_path / "b", progress=False)
    # As if killed after step 1 (its checkpoint kept), and the start file moved away meanwhile.
    torch.save({"step": 1, "stage": 0, "adaptive_done": 0, "optimizer": {}}, tmp_path / "b/train_state.pt")
    start.rename(tmp_path / "moved.pt")
    summary = train(config=cfg, out=tmp_path / "b", resume=True, progress=False)
    _, meta = load_checkpoint(path=tmp_path / "b/checkpoint.pt")
    assert summary.steps == 3 and meta["step"] == 3 and meta["init_from_sha256"] == want


def test_a_run_from_before_model_config_resumes_by_its_architecture(dataset, tmp_path, tiny):
    none = {**tiny, "steps": [1, 0, 0, 0]}
    cfg = TrainConfig(model="where2act", data=str(dataset), model_config={"backbone.point_input": "none"}, **none)
    train(config=cfg, out=tmp_path / "run", progress=False)
    saved = json.loads((tmp_path / "run/train_config.json").read_text())
    del saved["model_config"]  # as written before the field existed
    (tmp_path / "run/train_config.json").write_text(json.dumps(saved))
    assert train(config=cfg, out=tmp_path / "run", resume=True, progress=False).steps == 1
    with pytest.raises(ValueError, match="resume: .* built as .*model_config=.*'hidden': 64"):
        train(config=dataclasses.replace(cfg, model_config={"backbone.point_input": "none", "hidden": 64}),
              out=tmp_path / "run", resume=True, progress=False)


def test_a_torn_last_metrics_line_is_dropped_on_resume_and_the_run_goes_on(dataset, tmp_path, tiny, capsys):
    cfg = TrainConfig(data=str(dataset), checkpoint_every_s=0.0, **{**tiny, "steps": [3, 0, 0, 0]})
    train(config=cfg, out=tmp_path / "run", progress=False)
    metrics = tmp_path / "run/metrics.jsonl"
    whole = metrics.read_text()
    # As if killed after step 2's checkpoint while appending step 3's row.
    torch.save({"step": 2, "stage": 0, "adaptive_done": 0, "optimizer": {}}, tmp_path / "run/train_state.pt")
    kept = [line for line in whole.splitlines() if json.loads(line)["step"] <= 2]
    metrics.write_text("".join(line + "\n" for line in kept) + '{"step": 3, "loss_cri')
    assert train(config=cfg, out=tmp_path / "run", resume=True, progress=False).steps == 3
    assert f"{metrics}: dropped its torn last line {len(kept) + 1}" in capsys.readouterr().err
    rows = [json.loads(line) for line in metrics.read_text().splitlines()]  # every line whole again
    assert [r["step"] for r in rows] == [json.loads(line)["step"] for line in whole.splitlines()]


def test_corrupt_metrics_before_the_last_line_and_an_unreadable_train_state_are_named(dataset, tmp_path, tiny):
    cfg = TrainConfig(data=str(dataset), checkpoint_every_s=0.0, **{**tiny, "steps": [2, 0, 0, 0]})
    train(config=cfg, out=tmp_path / "run", progress=False)
    metrics, state = tmp_path / "run/metrics.jsonl", tmp_path / "run/train_state.pt"
    good = metrics.read_text()
    metrics.write_text("{not json\n" + good)
    with pytest.raises(ValueError, match=rf"{metrics}: line 1 is corrupt \(not the last line\)"):
        train(config=cfg, out=tmp_path / "run", resume=True, progress=False)
    metrics.write_text(good)
    state.write_bytes(state.read_bytes()[:20])  # truncated
    with pytest.raises(ValueError, match=rf"resume: {state} is unreadable .*train.init_from={tmp_path / 'run'}"):
        train(config=cfg, out=tmp_path / "run", resume=True, progress=False)
