"""Staged training, resume after a kill, evaluation and the report, on a tiny real dataset."""

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from eqv_planner.data.collect import CollectConfig
from eqv_planner.data.run import collect
from eqv_planner.evaluation.evaluate import TASKS, evaluate, wilson
from eqv_planner.evaluation.report import report
from eqv_planner.learning.checkpoint import load_checkpoint
from eqv_planner.training.config import TrainConfig
from eqv_planner.training.loop import train

ROOT = Path(__file__).resolve().parents[2]
TINY = dict(steps=[4, 2, 2, 1], batch_size=16, clouds_per_batch=2, n_points=256, val_every=2, val_batches=1,
            proposals=4, primitives=["pushing", "pulling", "pushing-left", "pushing-up", "pulling-up", "pulling-left"])


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("train") / "ds"
    collect(config=CollectConfig(observations=6, interactions=16, seed=3), out=out, executor="serial", progress=False)
    return out


def test_evaluate_and_report(dataset, tmp_path):
    train(config=TrainConfig(data=str(dataset), **TINY), out=tmp_path / "run", progress=False)
    held_out = tmp_path / "heldout"
    collect(config=CollectConfig(split="test_shapes", observations=6, interactions=16, seed=4), out=held_out,
            executor="serial", progress=False)
    with pytest.raises(ValueError, match=r"--data=.*split \['test_shapes'\], not of --split=test-cats"):
        evaluate(checkpoint=str(tmp_path / "run/checkpoint.pt"), setting="z", split="test-cats", episodes=1,
                 data=str(held_out), progress=False)
    results = []
    for setting in ("z", "so3"):
        r = evaluate(checkpoint=str(tmp_path / "run/checkpoint.pt"), setting=setting, split="train-cats",
                     episodes=2, data=str(held_out), out=str(tmp_path / f"eval_{setting}.json"), progress=False)
        assert r.data == str(held_out)
        assert set(r.success) == {"push door", "pull door", "push drawer", "pull drawer"}
        for s in r.success.values():
            assert s["episodes"] == 2 and 0 <= s["successes"] <= 2 and s["ci95"][0] <= s["rate"] <= s["ci95"][1]
            assert sum(s["outcomes"].values()) == 2 and s["outcomes"].get("success", 0) == s["successes"]
        results.append(str(tmp_path / f"eval_{setting}.json"))
    paths = report(results=results, out=str(tmp_path / "RESULTS"))
    md = paths[0].read_text()
    assert "| push door |" in md and "EqvAfford SO(3)" in md and "Where2Act z" in md
    assert "## Episode outcomes" in md and "## Affordance map" in md and "## Critic AUC" in md
    for task, f in r.f1.items():
        assert f["auc"] is None or (0.0 <= f["auc"] <= 1.0 and f["auc_ci95"][0] <= f["auc"] <= f["auc_ci95"][1])
    assert md.count("| EqvAfford | ") == 8 + 4  # outcomes: 2 settings x 4 tasks; affordance: 2 x 2 primitives
    assert {p: a["clouds"] for p, a in r.affordance.items()} == {"pushing": 6, "pulling": 6}
    assert "- Held-out positives / negatives, train-category test shapes: push door " in md
    assert "different held-out sets" not in md  # both settings scored the same trials
    assert paths[2].stat().st_size > 1000
    with pytest.raises(ValueError, match="--setting"):
        evaluate(checkpoint=str(tmp_path / "run/checkpoint.pt"), setting="xy", split="train-cats", episodes=1)


def test_report_says_when_cells_scored_different_held_out_sets(tmp_path):
    def cell(setting, positives):
        task = {"successes": 1, "episodes": 2, "rate": 0.5, "ci95": [0.1, 0.9]}
        f1 = {"f1": 0.5, "ci95": [0.4, 0.6], "positives": positives, "negatives": 30, "units": 9, "auc": 0.61,
              "auc_ci95": [0.5, 0.7]}
        return {"checkpoint": "c.pt", "model": "eqvafford", "setting": setting, "split": "train-cats", "episodes": 2,
                "seed": 0, "wall_time": 1.0, "success": {t: task for t in TASKS}, "f1": {t: f1 for t in TASKS}}
    paths = []
    for setting, positives in (("z", 12), ("so3", 14)):
        paths.append(tmp_path / f"{setting}.json")
        paths[-1].write_text(json.dumps(cell(setting, positives)))
    md = report(results=[str(p) for p in paths], out=str(tmp_path / "R"))[0].read_text()
    assert "push door 12 / 30 or 14 / 30" in md and "(**the cells scored different held-out sets**)" in md
    assert "measured before" not in md
    # A result from before the paired held-out sets is marked, not passed off as one of them.
    old = cell("z", 12) | {"model": "where2act", "f1": {t: {"f1": 0.25, "interactions": 8} for t in TASKS}}
    paths.append(tmp_path / "old.json")
    paths[-1].write_text(json.dumps(old))
    md = report(results=[str(p) for p in paths], out=str(tmp_path / "R"))[0].read_text()
    assert "| push door | 25.0* / – | – / – | 50.0 / – | 50.0 / – |" in md and "measured before" in md
    auc_table = md.split("## Critic AUC")[1].split("\n- ")[0]
    assert "| push door | – / – | – / – | 61.0 / – | 61.0 / – |" in auc_table  # old results hold no AUC


def test_affordance_map_stats_tell_a_part_aware_map_from_a_blind_one(dataset):
    from eqv_planner.data.dataset import Dataset
    from eqv_planner.evaluation.evaluate import affordance_map_stats

    class Stub:  # pushing: the movable mask itself; pulling: its complement
        def encode(self, obs):
            return obs

        def affordance(self, obs, primitive):
            m = np.asarray(obs.movable, dtype=float)
            return m if primitive == "pushing" else 1.0 - m

    stats = affordance_map_stats(policy=Stub(), data=dataset)
    ds = Dataset(dataset)
    share = np.mean([np.mean(ds.load(e).observation.movable) for e in ds.entries])
    assert stats["pushing"] == pytest.approx({"mean_movable": 1.0, "mean_fixed": 0.0, "top_on_movable": 1.0,
                                              "movable_share": share, "clouds": 6})
    assert stats["pulling"]["top_on_movable"] == 0.0 and stats["pulling"]["mean_fixed"] == 1.0


def test_wilson_interval():
    low, high = wilson(50, 100)
    assert low == pytest.approx(0.404, abs=1e-3) and high == pytest.approx(0.596, abs=1e-3)
    assert wilson(0, 10)[0] == 0.0 and wilson(10, 10)[1] == 1.0


def test_evaluate_on_a_model_file():
    r = evaluate(checkpoint=str(ROOT / "models/eqvafford_pushpull_z/checkpoint.pt"), setting="so3",
                 split="train-cats", episodes=2, files=[str(ROOT / "models/examples/drawer_cabinet.urdf")],
                 progress=False)
    assert r.success["pull drawer"]["episodes"] == 2 and r.success["push door"]["episodes"] == 0


def test_settings_are_paired_episode_by_episode():
    """Episode i of z and of SO(3): the same draws but for the object pose, so the same cloud in
    the object's frame (up to rendering round-off) and the same proposal seed."""
    from eqv_planner.decide.policy import Policy
    from eqv_planner.evaluation.evaluate import task_success

    policy = Policy.from_checkpoint(ROOT / "models/eqvafford_pushpull_z/checkpoint.pt")

    class Recorder:
        def __init__(self):
            self.seen = []

        def decide(self, *, observation, seed, **kw):
            self.seen.append((seed, observation.p_W.copy()))
            return policy.decide(observation=observation, seed=seed, **kw)

    rec = {s: Recorder() for s in ("z", "so3")}
    for setting, r in rec.items():
        task_success(policy=r, split="test_shapes", setting=setting, task="pull drawer", episodes=3, seed=0)

    def radii(p):  # distances to the centroid: unchanged by a rigid motion
        return np.sort(np.linalg.norm(p - p.mean(0), axis=1))

    assert len(rec["z"].seen) == len(rec["so3"].seen) == 3
    for (seed_z, p_z), (seed_r, p_r) in zip(rec["z"].seen, rec["so3"].seen):
        assert seed_z == seed_r
        n = min(len(p_z), len(p_r))
        assert np.median(np.abs(radii(p_z)[:n] - radii(p_r)[:n])) < 1e-3
        assert np.abs(p_z.mean(0) - p_r.mean(0)).max() > 1e-2  # ... and the object did move
    # Different episodes are different clouds (the check above can fail).
    a, b = rec["z"].seen[0][1], rec["z"].seen[1][1]
    n = min(len(a), len(b))
    assert np.median(np.abs(radii(a)[:n] - radii(b)[:n])) > 1e-2


SHIPPED = ROOT / "models" / "eqvafford_pushpull_z" / "checkpoint.pt"


def test_candidates_restrict_the_top_points_and_bad_masks_name_the_field(dataset):
    from eqv_planner.data.dataset import Dataset
    from eqv_planner.decide.policy import Policy

    policy = Policy.from_checkpoint(SHIPPED)
    ds = Dataset(dataset)
    obs = next(o for o in (ds.load(e).observation for e in ds.entries) if 0 < o.movable.sum() < len(o.movable))
    aff = policy.decide_with_affordance(observation=obs, primitive="pulling", proposals=2).affordance
    for mask in (obs.movable, ~obs.movable):
        ranked = policy.decide(observation=obs, primitive="pulling", top_points=3, proposals=2, candidates=mask)
        chosen = {r.point_index for r in ranked}
        best3 = set(np.flatnonzero(mask)[np.argsort(-aff[mask], kind="stable")[:3]])
        assert chosen == best3 and all(mask[k] for k in chosen)
    for bad in (obs.movable[:-1], obs.movable.astype(int), np.zeros(len(obs.movable), bool)):
        with pytest.raises(ValueError, match="candidates: .*expected an \\(%d,\\) bool mask" % len(obs.movable)):
            policy.decide(observation=obs, primitive="pulling", candidates=bad)


def test_oracle_points_act_on_the_tasks_part_kind_and_stay_out_of_the_table(tmp_path, task_success_calls, capsys):
    from eqv_planner.decide.policy import Policy
    from eqv_planner.evaluation.evaluate import task_success
    from eqv_planner.types import PART_KINDS

    class Recording(Policy):
        calls = []

        def decide(self, *, observation, candidates=None, **kw):
            ranked = super().decide(observation=observation, candidates=candidates, **kw)
            self.calls.append((observation.part_kind, candidates, ranked[0].point_index))
            return ranked

    policy = Recording.from_checkpoint(SHIPPED)
    result = task_success(policy=policy, split="test_shapes", setting="so3", task="pull drawer", episodes=3, seed=0,
                          proposals=4, oracle_points=True)
    assert len(policy.calls) == 3
    assert result["oracle_fallback"] == sum(c is None for _, c, _ in policy.calls)
    for part_kind, candidates, k in policy.calls:
        drawer = part_kind == PART_KINDS.index("drawer")
        if drawer.any():
            assert np.array_equal(candidates, drawer) and drawer[k]
        else:  # no drawer in view: all points, as the protocol
            assert candidates is None
    assert any(c is not None for _, c, _ in policy.calls)
    # Through the CLI: the flag reaches every task's episodes and is recorded.
    from eqv_planner.apps.cli import main

    task_success_calls.clear()  # the direct call above went through the recorder as well
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--setting", "z", "--episodes", "1", "--oracle-points",
                 "--out", str(tmp_path / "oracle.json")]) == 0
    assert [kw["oracle_points"] for kw in task_success_calls] == [True] * 4
    assert "oracle-points diagnostic" in capsys.readouterr().out
    saved = json.loads((tmp_path / "oracle.json").read_text())
    assert saved["oracle_points"] is True and all("oracle_fallback" in s for s in saved["success"].values())
    with pytest.raises(ValueError, match="oracle.json is an oracle-points diagnostic"):
        report(results=[str(tmp_path / "oracle.json")], out=str(tmp_path / "RESULTS"))


def test_report_tabulates_clearance_checked_cells_apart(tmp_path):
    def cell(setting, rate, clearance=None):
        task = {"successes": int(rate * 200), "episodes": 200, "rate": rate, "ci95": [rate - 0.05, rate + 0.05],
                "outcomes": {"success": int(rate * 200), "no_motion": 200 - int(rate * 200)}}
        return {"checkpoint": "c.pt", "model": "eqvafford", "setting": setting, "split": "train-cats",
                "episodes": 200, "seed": 0, "wall_time": 1.0, "success": {t: task for t in TASKS}, "f1": {},
                "clearance": clearance}
    checked = {"margin": 0.005, "fallback_points": 10}
    files = {"z": cell("z", 0.25), "so3": cell("so3", 0.26), "z_c": cell("z", 0.40, checked),
             "so3_c": cell("so3", 0.41, checked)}
    for name, r in files.items():
        (tmp_path / f"{name}.json").write_text(json.dumps(r))
    md = report(results=[str(tmp_path / f"{n}.json") for n in files], out=str(tmp_path / "R"))[0].read_text()
    protocol, rest = md.split("## Task success rate, proposals checked against the observed cloud")
    assert "| push door | – / – | – / – | 25.0 / – | 26.0 / – |" in protocol and "40.0" not in protocol
    assert "| push door | – / – | – / – | 40.0 / – | 41.0 / – |" in rest.split("## Critic F1")[0]
    assert "## Episode outcomes with the clearance check" in md and "train_cats, clearance check: c.pt" in md
    saved = json.loads((tmp_path / "R.json").read_text())
    assert saved["eqvafford/z/train_cats"]["success"]["push door"]["rate"] == 0.25
    assert saved["eqvafford/z/train_cats/clearance"]["success"]["push door"]["rate"] == 0.40
    # One table, one clearance setting.
    (tmp_path / "other.json").write_text(json.dumps(cell("so3", 0.3, {**checked, "margin": 0.0})))
    with pytest.raises(ValueError, match="other.json and .*z_c.json checked proposals with different clearance"):
        report(results=[str(tmp_path / f"{n}.json") for n in ("z_c", "other")], out=str(tmp_path / "R"))
    # Files from before the hidden-space check tabulate with new ones that do not use it, not with
    # those that do.
    (tmp_path / "new.json").write_text(json.dumps(cell("so3", 0.3, {**checked, "hidden_limit": None,
                                                                    "hidden_tolerance": 0.01})))
    report(results=[str(tmp_path / f"{n}.json") for n in ("z_c", "new")], out=str(tmp_path / "R"))
    (tmp_path / "hidden.json").write_text(json.dumps(cell("so3", 0.3, {**checked, "hidden_limit": 0.5,
                                                                       "hidden_tolerance": 0.01})))
    with pytest.raises(ValueError, match="hidden.json and .*z_c.json checked proposals with different clearance"):
        report(results=[str(tmp_path / f"{n}.json") for n in ("z_c", "hidden")], out=str(tmp_path / "R"))
    # A file that names the grasp check's margin tabulates with the others where the check was off,
    # and is refused where it was on.
    (tmp_path / "off.json").write_text(json.dumps(cell("so3", 0.3, {**checked, "grasp_margin": None})))
    report(results=[str(tmp_path / f"{n}.json") for n in ("z_c", "off")], out=str(tmp_path / "R"))
    (tmp_path / "grasp.json").write_text(json.dumps(cell("so3", 0.3, {**checked, "grasp_margin": 0.0025})))
    with pytest.raises(ValueError, match=r"grasp.json checked the pulls' grasps \(clearance.grasp_margin=0.0025\)"):
        report(results=[str(tmp_path / f"{n}.json") for n in ("z_c", "grasp")], out=str(tmp_path / "R"))


def test_clearance_ranks_clear_proposals_first_and_falls_back_to_the_next_points(dataset, tmp_path, monkeypatch,
                                                                                task_success_calls):
    import eqv_planner.decide.policy as policy_module
    from eqv_planner.data.dataset import Dataset
    from eqv_planner.decide.clearance import ClearanceConfig
    from eqv_planner.decide.policy import Policy

    policy = Policy.from_checkpoint(SHIPPED)
    ds = Dataset(dataset)
    obs = ds.load(ds.entries[0]).observation
    plain = policy.decide(observation=obs, primitive="pushing", top_points=2, proposals=8, seed=3)
    checked = policy.decide(observation=obs, primitive="pushing", top_points=2, proposals=8, seed=3,
                            clearance=ClearanceConfig())
    assert all(r.clear is None for r in plain) and all(r.clear is not None for r in checked)
    flags = [r.clear for r in checked]
    assert flags == sorted(flags, reverse=True)  # every clear proposal before every blocked one
    for group in (True, False):  # by score within each group, and the same proposals as unchecked
        scores = [r.score for r in checked if r.clear is group]
        assert scores == sorted(scores, reverse=True)
    if len(checked) == len(plain):  # a clear proposal at the top points: no fallback, the same proposals
        assert sorted(r.score for r in checked) == sorted(r.score for r in plain)
    # Where nothing at the top point is clear, the next points are tried, one at a time.
    order = np.argsort(-policy.decide_with_affordance(observation=obs, primitive="pushing", proposals=1).affordance,
                       kind="stable")
    verdicts = {int(order[0]): False, int(order[1]): False, int(order[2]): True}
    monkeypatch.setattr(policy_module, "blocked", lambda *, point_W, R_WG, **kw: np.full(
        len(R_WG), not verdicts.get(int(np.flatnonzero((obs.p_W == point_W).all(1))[0]), True)))
    ranked = policy.decide(observation=obs, primitive="pushing", proposals=4, clearance=ClearanceConfig())
    assert [r.point_index for r in ranked[:4]] == [int(order[2])] * 4 and ranked[0].clear
    assert {r.point_index for r in ranked} == {int(order[i]) for i in range(3)}  # tried, in that order, then stopped
    ranked = policy.decide(observation=obs, primitive="pushing", proposals=4,
                           clearance=ClearanceConfig(fallback_points=2))
    assert {r.point_index for r in ranked} == {int(order[0]), int(order[1])} and ranked[0].clear is False
    monkeypatch.undo()
    # Through the CLI: the flag reaches the episodes and is recorded in the result.
    from eqv_planner.apps.cli import main

    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--clearance",
                 "--out", str(tmp_path / "checked.json")]) == 0
    assert [kw["clearance"] for kw in task_success_calls] == [ClearanceConfig()] * 4
    saved = json.loads((tmp_path / "checked.json").read_text())
    assert saved["clearance"] == dataclasses.asdict(ClearanceConfig())
    assert sum(sum(s["outcomes"].values()) for s in saved["success"].values()) == 4


def test_the_hidden_space_check_blocks_hidden_hands_in_decide_and_through_the_cli(dataset, tmp_path, task_success_calls,
                                                                                   capsys):
    from eqv_planner.data.dataset import Dataset
    from eqv_planner.decide.clearance import ClearanceConfig, SeenSurface, hidden_share
    from eqv_planner.decide.policy import Policy

    policy = Policy.from_checkpoint(SHIPPED)
    ds = Dataset(dataset)
    mixed = 0  # decisions with both hidden and open hands among their proposals
    for entry in ds.entries:
        obs = ds.load(entry).observation
        seen = SeenSurface.from_observation(obs)
        for primitive in ("pushing", "pulling"):
            plain = policy.decide(observation=obs, primitive=primitive, proposals=32, seed=5,
                                  clearance=ClearanceConfig(hidden_limit=None, fallback_points=1))
            checked = policy.decide(observation=obs, primitive=primitive, proposals=32, seed=5,
                                    clearance=ClearanceConfig(hidden_limit=0.25, fallback_points=1))
            assert len(plain) == len(checked) == 32
            share = [float(hidden_share(seen=seen, point_W=r.action.p_W, R_WG=r.action.R_WG[None],
                                        primitive=primitive)[0]) for r in plain]
            clear = {r.action.R_WG.tobytes(): r.clear and h <= 0.25 for r, h in zip(plain, share)}
            # The same proposals; the hidden ones now blocked, ranked after the clear ones.
            assert {r.action.R_WG.tobytes(): r.clear for r in checked} == clear
            assert [r.clear for r in checked] == sorted(clear.values(), reverse=True)
            mixed += int(0 < sum(h > 0.25 for h in share) < 32)
    assert mixed >= 2  # so the comparison above can fail
    # Through the CLI: recorded in the result; the flags need --clearance.
    from eqv_planner.apps.cli import main

    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--clearance", "--hidden-limit", "0.5",
                 "--hidden-tolerance", "0.02", "--out", str(tmp_path / "hidden.json")]) == 0
    assert [kw["clearance"] for kw in task_success_calls] == \
        [ClearanceConfig(hidden_limit=0.5, hidden_tolerance=0.02)] * 4
    saved = json.loads((tmp_path / "hidden.json").read_text())
    assert saved["clearance"]["hidden_limit"] == 0.5 and saved["clearance"]["hidden_tolerance"] == 0.02
    task_success_calls.clear()
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--clearance", "--hidden-limit", "off",
                 "--out", str(tmp_path / "cloud.json")]) == 0
    assert [kw["clearance"] for kw in task_success_calls] == [ClearanceConfig(hidden_limit=None)] * 4
    for args, message in ((["--hidden-limit", "0.5"], "--hidden-limit 0.5: needs --clearance"),
                          (["--clearance", "--hidden-limit", "off", "--hidden-tolerance", "0.02"],
                           "--hidden-tolerance 0.02: the hidden-space check is off"),
                          (["--clearance", "--hidden-limit", "x"], "--hidden-limit x: expected a fraction"),
                          (["--clearance", "--hidden-limit", "1.5"], "clearance.hidden_limit=1.5: must be a fraction")):
        assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", *args]) == 2
        assert message in capsys.readouterr().err


def test_a_task_subset_through_the_cli(tmp_path, task_success_calls, capsys):
    """--tasks evaluates those tasks alone, and report leaves the others' cells empty."""
    from eqv_planner.apps.cli import main
    from eqv_planner.decide.clearance import ClearanceConfig

    out = tmp_path / "pulls.json"
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--clearance",
                 "--tasks", "pull door, pull drawer", "--out", str(out)]) == 0
    assert [(kw["task"], kw["clearance"]) for kw in task_success_calls] == \
        [(t, ClearanceConfig()) for t in ("pull door", "pull drawer")]
    saved = json.loads(out.read_text())
    assert list(saved["success"]) == ["pull door", "pull drawer"] and "grasp_margin" not in saved["clearance"]
    assert main(["report", str(out), "--out", str(tmp_path / "R")]) == 0
    checked = (tmp_path / "R.md").read_text().split("## Task success rate, proposals checked")[1].split("##")[0]
    eqv_z = {row.split(" | ")[0][2:]: row.split(" | ")[3] for row in checked.splitlines() if row.startswith("| pu")}
    assert eqv_z["push door"] == eqv_z["push drawer"] == "– / –"  # not evaluated
    assert all(eqv_z[t] in ("0.0 / –", "100.0 / –") for t in ("pull door", "pull drawer"))
    for args, message in ((["--tasks", "pull doors"], "--tasks=['pull doors']: expected distinct names"),
                          (["--tasks", "pull door,pull door"], "expected distinct names"),
                          (["--tasks", "pull door,"], "--tasks=['pull door', '']: expected distinct names")):
        assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", *args]) == 2
        assert message in capsys.readouterr().err
    # The grasp check is not part of clearance: its flag is gone.
    with pytest.raises(SystemExit):
        main(["evaluate", "--checkpoint", str(SHIPPED), "--clearance", "--grasp-margin", "0.01"])
    assert "unrecognized arguments: --grasp-margin" in capsys.readouterr().err


def test_the_friction_diagnostic_through_the_cli(tmp_path, task_success_calls, capsys):
    """--friction reaches every episode's scene as PhysicsConfig(friction=MU); the result says so,
    report refuses it (it is not the benchmark's physics), and a bad MU is refused naming the flag."""
    from eqv_planner.apps.cli import main
    from eqv_planner.sim.scene import PhysicsConfig

    out = tmp_path / "mu4.json"
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--tasks", "pull drawer",
                 "--friction", "4", "--out", str(out)]) == 0
    assert "friction diagnostic" in capsys.readouterr().out
    assert [(kw["task"], kw["physics"]) for kw in task_success_calls] == [("pull drawer", PhysicsConfig(friction=4.0))]
    assert json.loads(out.read_text())["friction"] == 4.0
    assert main(["report", str(out), "--out", str(tmp_path / "R")]) == 2
    assert "is a friction diagnostic (evaluate --friction 4.0" in capsys.readouterr().err
    assert not (tmp_path / "R.md").exists()
    for value in ("0", "11", "nan"):
        assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "1", "--friction", value]) == 2
        assert f"--friction={float(value)}: must be a number in [0.05, 10.0]" in capsys.readouterr().err
    assert main(["evaluate", "--checkpoint", str(SHIPPED), "--episodes", "0", "--data", str(tmp_path),
                 "--friction", "4"]) == 2
    assert "--friction=4.0: changes how episodes execute, and --episodes 0 runs none" in capsys.readouterr().err
    assert len(task_success_calls) == 1  # refused before any episode
