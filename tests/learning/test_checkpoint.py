"""Checkpoints: bit-identical reload, clear errors for bad files."""

import os
import pickle

import pytest
import torch
from bad_checkpoints import CODE, MALFORMED, code_holding, malformed
from cameras import level_cameras

from eqv_planner.learning.checkpoint import build_model, load_checkpoint, save_checkpoint
from eqv_planner.learning.equivariance import random_cloud


@pytest.mark.parametrize("kind", ["eqvafford", "where2act"])
def test_reload_is_bit_identical(kind, tmp_path):
    torch.manual_seed(0)
    model = build_model(kind=kind)
    model.train()
    model.encode(random_cloud(n=256, batch=2, dtype=torch.float32), X_WC=level_cameras(2))  # batch-norm statistics
    model.eval()
    path = tmp_path / "m.pt"
    save_checkpoint(path=path, model=model, meta={"trained_on": "nothing", "steps": 0})
    loaded, meta = load_checkpoint(path=path)
    assert meta == {"trained_on": "nothing", "steps": 0} and not loaded.training
    x = random_cloud(n=300, batch=1, dtype=torch.float32, seed=1)
    prim = torch.tensor([2])
    cloud, point = torch.zeros(5, dtype=torch.long), torch.arange(5)
    z = torch.randn(5, 3, model.latent_dim)
    with torch.no_grad():
        a, b = model.encode(x, X_WC=level_cameras(1)), loaded.encode(x, X_WC=level_cameras(1))
        assert torch.equal(model.affordance(a, prim), loaded.affordance(b, prim))
        Ra = model.propose(a, cloud, point, prim.expand(5), z)
        assert torch.equal(Ra, loaded.propose(b, cloud, point, prim.expand(5), z))
        assert torch.equal(model.score(a, cloud, point, Ra[:, 0], prim.expand(5)),
                           loaded.score(b, cloud, point, Ra[:, 0], prim.expand(5)))
    assert not list(tmp_path.glob("*.tmp"))


def test_bad_checkpoints_raise_clear_errors(tmp_path):
    model = build_model(kind="eqvafford")
    good = tmp_path / "good.pt"
    save_checkpoint(path=good, model=model)
    with pytest.raises(ValueError, match=r"nope.pt: no such file"):
        load_checkpoint(path=tmp_path / "nope.pt")
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(good.read_bytes()[: len(good.read_bytes()) // 2])
    with pytest.raises(ValueError, match=r"truncated.pt: cannot be read"):
        load_checkpoint(path=truncated)
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"not a checkpoint at all")
    with pytest.raises(ValueError, match=r"garbage.pt: cannot be read as a checkpoint: not a file torch.save writes"):
        load_checkpoint(path=garbage)
    other = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(3)}, other)
    with pytest.raises(ValueError, match="not an eqv_planner checkpoint"):
        load_checkpoint(path=other)
    payload = torch.load(good, weights_only=True)
    for change, message in (({"format": 99}, "format 99"), ({"kind": "pointnet"}, "pointnet"),
                            ({"config": {**payload["config"], "hidden": 64}}, "weights do not match")):
        path = tmp_path / "changed.pt"
        torch.save({**payload, **change}, path)
        with pytest.raises(ValueError, match=message):
            load_checkpoint(path=path)


@pytest.mark.parametrize("how", CODE)
def test_a_code_holding_file_is_refused_and_its_code_never_runs(how, tmp_path, monkeypatch):
    marker = tmp_path / "MARKER"
    path = code_holding(tmp_path / f"{how}.pt", marker=marker, how=how)
    monkeypatch.setenv("TORCH_FORCE_NO_WEIGHTS_ONLY_LOAD", "1")  # explicit weights_only=True wins over it
    with pytest.raises(ValueError) as err:
        load_checkpoint(path=path)
    assert not marker.exists()
    message = str(err.value)
    assert message.startswith(f"{path}: ") and "weights_only" not in message
    assert ("cannot be read as a checkpoint: not a file torch.save writes" if how == "raw_framed" else
            "not a trusted checkpoint of this project: it holds pickled code (a reference to io.open)") in message
    # The payload is live: a loader that runs code makes the marker.
    if how.startswith("raw"):
        pickle.loads(path.read_bytes())
    else:
        torch.load(path, weights_only=False)
    assert marker.exists()


@pytest.mark.parametrize("how, message", [
    ("no_backbone", r"no_backbone.pt: checkpoint config has no 'backbone' "
                    r"\(keys: hidden, input_frame, latent_dim, primitive_dim\); "
                    r"is this a checkpoint written by eqv-planner train\?"),
    ("mislabelled", r"mislabelled.pt: checkpoint config has no 'backbone' \(keys: encoder, .*\): it is a 'eqvafford' "
                    r"model's config in a checkpoint of kind 'where2act'"),
    ("no_config", r"no_config.pt: checkpoint has no 'config' \(keys: format, kind, meta, state_dict\)"),
])
def test_a_checkpoint_missing_a_key_names_the_file_and_the_key(how, message, tmp_path):
    assert how in MALFORMED
    with pytest.raises(ValueError, match=message):
        load_checkpoint(path=malformed(tmp_path / f"{how}.pt", how=how))


def test_an_empty_config_is_a_config_missing_every_key_not_the_defaults(tmp_path):
    model = build_model(kind="eqvafford")  # weights that fit the default architecture
    path = tmp_path / "empty.pt"
    torch.save({"format": 1, "kind": "eqvafford", "config": {}, "state_dict": model.state_dict(), "meta": {}}, path)
    with pytest.raises(ValueError, match=r"empty.pt: checkpoint config has no 'encoder' \(keys: \)"):
        load_checkpoint(path=path)


def test_a_checkpoint_is_written_with_the_mode_a_plain_open_gives(tmp_path):
    model = build_model(kind="eqvafford")
    for umask in (0o022, 0o077):
        old = os.umask(umask)
        try:
            save_checkpoint(path=tmp_path / f"m{umask:o}.pt", model=model)
            (tmp_path / f"plain{umask:o}").write_bytes(b"")
        finally:
            os.umask(old)
        assert (tmp_path / f"m{umask:o}.pt").stat().st_mode & 0o777 == 0o666 & ~umask
        assert (tmp_path / f"plain{umask:o}").stat().st_mode & 0o777 == 0o666 & ~umask
    assert not list(tmp_path.glob(".*.tmp"))
