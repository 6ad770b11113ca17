"""The part-kind head's held-out figures: recall per kind, the handle output's precision and recall."""

import json

import numpy as np
import pytest
from part_kind_runs import SHIPPED

from eqv_planner.data.dataset import Dataset
from eqv_planner.decide.policy import Policy
from eqv_planner.evaluation.report import report


def test_held_out_part_kind_figures_are_the_same_in_z_and_so3(part_kind_dataset, head_run, tmp_path, capsys):
    from eqv_planner.apps.cli import main
    from eqv_planner.evaluation.heldout import part_kind_figures
    from eqv_planner.evaluation.protocol import EvalConfig, evaluate

    out, _ = head_run
    figures = {}
    for setting in ("z", "so3"):
        r = evaluate(config=EvalConfig(checkpoint=str(out / "checkpoint.pt"), setting=setting, split="train",
                                       episodes=0, data=str(part_kind_dataset)), out=str(tmp_path / f"{setting}.json"),
                     progress=False)
        assert r.success == {} and r.part_kind["clouds"] == len(Dataset(part_kind_dataset))
        assert r.f1 and r.affordance  # the same pass gave the critic's and the map's figures
        figures[setting] = r.part_kind
    # The one pass counts what the head-only pass counts.
    assert part_kind_figures(policy=Policy.from_checkpoint(out / "checkpoint.pt"), data=str(part_kind_dataset),
                             setting="so3") == figures["so3"]
    n_points = sum(len(Dataset(part_kind_dataset).load(e).observation.p_W) for e in Dataset(part_kind_dataset).entries)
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
                 "--data", str(part_kind_dataset)]) == 0
    assert "part-kind head: recall fixed " in capsys.readouterr().out
    # The release has no head: no such figures.
    assert evaluate(config=EvalConfig(checkpoint=str(SHIPPED), split="train", episodes=0, data=str(part_kind_dataset)),
                    progress=False).part_kind == {}


def test_held_out_figures_give_the_handle_outputs_precision_and_recall(part_kind_dataset, head_run, handle_run, capsys,
                                                                    tmp_path):
    from eqv_planner.apps.cli import main
    from eqv_planner.evaluation.heldout import held_out_units, part_kind_figures
    from eqv_planner.sim.part_geometry import handle_points

    policy = Policy.from_checkpoint(handle_run[0] / "checkpoint.pt")
    h = part_kind_figures(policy=policy, data=str(part_kind_dataset), setting="so3")["handle"]
    ds = Dataset(part_kind_dataset)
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
                 "train", "--data", str(part_kind_dataset), "--out", str(out)]) == 0
    stored = _handle_figures(json.loads(out.read_text()))
    assert f"handle output: precision {stored['precision']:.3f}, recall {stored['recall']:.3f}" in capsys.readouterr().out
    # A head without the output gives no such figure.
    assert "handle" not in part_kind_figures(policy=Policy.from_checkpoint(head_run[0] / "checkpoint.pt"),
                                             data=str(part_kind_dataset))


def _handle_figures(result: dict) -> dict:
    """The handle output's figures in an evaluation JSON."""
    return result["part_kind"]["handle"]
