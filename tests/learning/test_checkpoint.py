"""Checkpoints: bit-identical reload, clear errors for bad files."""

import pytest
import torch

from eqv_planner.learning.checkpoint import build_model, load_checkpoint, save_checkpoint
from eqv_planner.learning.equivariance import random_cloud


@pytest.mark.parametrize("kind", ["eqvafford", "where2act"])
def test_reload_is_bit_identical(kind, tmp_path):
    torch.manual_seed(0)
    model = build_model(kind=kind)
    model.train()
    model.encode(random_cloud(n=256, batch=2, dtype=torch.float32))  # move batch-norm statistics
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
        a, b = model.encode(x), loaded.encode(x)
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
    with pytest.raises(ValueError, match=r"garbage.pt: cannot be read"):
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
