"""The report: the protocol's table, a table per stated change of it, one setting each, and the
shipped evaluations' table as shipped."""

import json
from pathlib import Path

import pytest

from eqv_planner.evaluation.episodes import TASKS
from eqv_planner.evaluation.report import report

ROOT = Path(__file__).resolve().parents[2]


def test_the_shipped_evaluations_give_the_shipped_table(tmp_path):
    files = report(results=sorted(str(p) for p in (ROOT / "models/eval").glob("*.json")), out=str(tmp_path / "R"))
    assert files.markdown.read_bytes() == (ROOT / "models/RESULTS.md").read_bytes()
    assert json.loads(files.json.read_text()) == json.loads((ROOT / "models/RESULTS.json").read_text())
    assert files.png.stat().st_size > 1000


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
    md = report(results=[str(p) for p in paths], out=str(tmp_path / "R")).markdown.read_text()
    assert "push door 12 / 30 or 14 / 30" in md and "(**the cells scored different held-out sets**)" in md
    assert "F1 without held-out counts" not in md
    # A result without held-out counts (not the paired sets) is marked, not passed off as one of them.
    old = cell("z", 12) | {"model": "where2act", "f1": {t: {"f1": 0.25, "interactions": 8} for t in TASKS}}
    paths.append(tmp_path / "old.json")
    paths[-1].write_text(json.dumps(old))
    md = report(results=[str(p) for p in paths], out=str(tmp_path / "R")).markdown.read_text()
    assert "| push door | 25.0* / – | – / – | 50.0 / – | 50.0 / – |" in md and "F1 without held-out counts" in md
    auc_table = md.split("## Critic AUC")[1].split("\n- ")[0]
    assert "| push door | – / – | – / – | 61.0 / – | 61.0 / – |" in auc_table  # old results hold no AUC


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
    md = report(results=[str(tmp_path / f"{n}.json") for n in files], out=str(tmp_path / "R")).markdown.read_text()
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
    # Files that record no hidden_limit tabulate with those whose hidden_limit is null, not with those
    # that check the hidden space.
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


def test_report_tabulates_kind_prior_cells_apart(tmp_path):
    def cell(setting, rate, kind_prior=None, clearance=None, min_points=None):
        task = {"successes": int(rate * 200), "episodes": 200, "rate": rate, "ci95": [rate - 0.05, rate + 0.05],
                "outcomes": {"success": int(rate * 200), "no_motion": 200 - int(rate * 200)}}
        return {"checkpoint": "c.pt", "model": "eqvafford", "setting": setting, "split": "train-cats",
                "episodes": 200, "seed": 0, "wall_time": 1.0, "success": {t: task for t in TASKS}, "f1": {},
                "clearance": clearance, "kind_prior": kind_prior,
                **({} if min_points is None else {"kind_prior_min_points": min_points})}
    checked = {"margin": 0.005, "fallback_points": 10}
    files = {"z": cell("z", 0.25), "z_p": cell("z", 0.60, 0.25), "so3_p": cell("so3", 0.61, 0.25),
             "z_pc": cell("z", 0.66, 0.25, checked)}
    for name, r in files.items():
        (tmp_path / f"{name}.json").write_text(json.dumps(r))
    md = report(results=[str(tmp_path / f"{n}.json") for n in files], out=str(tmp_path / "R")).markdown.read_text()
    protocol, rest = md.split("## Task success rate, the part-kind prior (`evaluate --kind-prior`)")
    assert "| push door | – / – | – / – | 25.0 / – | – / – |" in protocol and "60.0" not in protocol
    prior, both = rest.split("## Task success rate, the part-kind prior and the clearance check")
    assert "P(the task's part kind)^0.25" in prior
    assert "| push door | – / – | – / – | 60.0 / – | 61.0 / – |" in prior and "66.0" not in prior
    assert "| push door | – / – | – / – | 66.0 / – | – / – |" in both.split("## Critic F1")[0]
    assert "proposals checked against the observed cloud" not in md  # no clearance-only cell was given
    assert "train_cats, kind prior: c.pt" in md and "train_cats, kind prior + clearance check: c.pt" in md
    saved = json.loads((tmp_path / "R.json").read_text())
    assert saved["eqvafford/z/train_cats/kind_prior"]["success"]["push door"]["rate"] == 0.60
    assert saved["eqvafford/z/train_cats/kind_prior+clearance"]["success"]["push door"]["rate"] == 0.66
    (tmp_path / "other.json").write_text(json.dumps(cell("so3", 0.3, 1.0)))
    with pytest.raises(ValueError, match="other.json and .*z_p.json used different kind-prior powers"):
        report(results=[str(tmp_path / f"{n}.json") for n in ("z_p", "other")], out=str(tmp_path / "R"))
    # A gated prior: its text says so; a file that records no gate is a gate of 0.
    (tmp_path / "gated.json").write_text(json.dumps(cell("so3", 0.3, 0.25, min_points=25)))
    (tmp_path / "gated_both.json").write_text(json.dumps(cell("z", 0.3, 0.25, checked, min_points=25)))
    md = report(results=[str(tmp_path / f"{n}.json") for n in ("gated", "gated_both")], out=str(tmp_path / "G")).markdown
    assert "P(the task's part kind)^0.25 where the head finds at least 25 points of that kind" in md.read_text()
    assert "--kind-prior 0.25 --kind-prior-min-points 25 --clearance" in md.read_text()
    with pytest.raises(ValueError, match="gated.json and .*z_p.json used different kind-prior powers, gates or handle powers"):
        report(results=[str(tmp_path / f"{n}.json") for n in ("z_p", "gated")], out=str(tmp_path / "R"))
    (tmp_path / "zero.json").write_text(json.dumps(cell("so3", 0.3, 0.25, min_points=0)))
    report(results=[str(tmp_path / f"{n}.json") for n in ("z_p", "zero")], out=str(tmp_path / "R"))


def test_report_states_the_handle_power_and_keeps_one_per_table(tmp_path):
    def cell(setting, handle=None, clearance=None):
        task = {"successes": 50, "episodes": 200, "rate": 0.25, "ci95": [0.2, 0.3], "outcomes": {"success": 50}}
        return {"checkpoint": "c.pt", "model": "eqvafford", "setting": setting, "split": "test-cats", "episodes": 200,
                "seed": 0, "wall_time": 1.0, "success": {t: task for t in TASKS}, "f1": {}, "clearance": clearance,
                "kind_prior": 0.125, "kind_prior_min_points": 50, **({} if handle is None else {"handle_prior": handle})}
    for name, r in {"h": cell("z", 0.5), "hc": cell("so3", 0.5, {"margin": 0.005, "fallback_points": 10}),
                    "old": cell("so3")}.items():
        (tmp_path / f"{name}.json").write_text(json.dumps(r))
    md = report(results=[str(tmp_path / "h.json"), str(tmp_path / "hc.json")], out=str(tmp_path / "R")).markdown.read_text()
    assert "and, for the pulls, by its P(handle)^0.5 on every cloud" in md
    assert "--kind-prior 0.125 --kind-prior-min-points 50 --handle-prior 0.5 --clearance" in md
    with pytest.raises(ValueError, match="old.json and .*h.json used different kind-prior powers, gates or handle"):
        report(results=[str(tmp_path / "h.json"), str(tmp_path / "old.json")], out=str(tmp_path / "R"))
    md = report(results=[str(tmp_path / "old.json")], out=str(tmp_path / "O")).markdown.read_text()
    assert "P(handle)" not in md and "--handle-prior" not in md  # a file that records no handle power: none


@pytest.mark.parametrize("text, message", [
    ('{"foo": 1}', "x.json: not an evaluation result (no 'success', 'model', "),
    ("[1, 2]", "x.json: not an evaluation result (a JSON list, not an object)"),
    ("not json", "x.json: not JSON (Expecting value: line 1 column 1"),
    (None, "x.json: cannot be read (No such file or directory)"),
])
def test_report_of_a_file_evaluate_did_not_write_exits_2_naming_it(tmp_path, text, message):
    import subprocess
    import sys

    if text is not None:
        (tmp_path / "x.json").write_text(text)
    proc = subprocess.run([sys.executable, "-m", "eqv_planner.apps.cli", "report", "--out", "R", "x.json"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and message in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert "report reads the JSON files written by eqv-planner evaluate" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ([] if text is None else ["x.json"])


def test_report_names_a_field_of_an_evaluation_result_out_of_range(tmp_path):
    task = {"successes": 1, "episodes": 2, "rate": 0.5, "ci95": [0.1, 0.9]}
    good = {"checkpoint": "c.pt", "model": "eqvafford", "setting": "z", "split": "train-cats", "episodes": 2,
            "seed": 0, "wall_time": 1.0, "success": {t: task for t in TASKS}}
    for change, message in (({"model": "pointnet"}, r"r.json: model='pointnet': allowed \['where2act', 'eqvafford'\]"),
                            ({"setting": "xy"}, r"r.json: setting='xy': allowed \['z', 'so3'\]"),
                            ({"success": {"push door": 0.5}}, r"r.json: success=\{'push door': 0.5\}: expected task")):
        (tmp_path / "r.json").write_text(json.dumps(good | change))
        with pytest.raises(ValueError, match=message):
            report(results=[str(tmp_path / "r.json")], out=str(tmp_path / "R"))
    assert not (tmp_path / "R.md").exists()


def test_report_of_benchmark_v2_tabulates_v1_physics_as_its_robustness_row(tmp_path):
    def cell(setting, rate, benchmark=None, **extra):
        task = {"successes": int(rate * 200), "episodes": 200, "rate": rate, "ci95": [rate - 0.05, rate + 0.05],
                "outcomes": {"success": int(rate * 200), "no_motion": 200 - int(rate * 200)}}
        r = {"checkpoint": "c.pt", "model": "eqvafford", "setting": setting, "split": "train-cats",
             "episodes": 200, "seed": 0, "wall_time": 1.0, "success": {t: task for t in TASKS}, "f1": {}, **extra}
        return r if benchmark is None else {**r, "benchmark": benchmark}
    files = {"z": cell("z", 0.60, "v2"), "so3": cell("so3", 0.61, "v2"), "z_v1": cell("z", 0.35),
             "so3_v1": cell("so3", 0.36, "v1")}  # a file from before the field ran v1
    for name, r in files.items():
        (tmp_path / f"{name}.json").write_text(json.dumps(r))
    out = report(results=[str(tmp_path / f"{n}.json") for n in files], out=str(tmp_path / "R"))
    md = out.markdown.read_text()
    main, robust = md.split("## Task success rate, benchmark v1's physics, the robustness row")
    assert "## Task success rate, benchmark v2 (Where2Act's physics: Coulomb friction 4)" in main
    assert "| push door | – / – | – / – | 60.0 / – | 61.0 / – |" in main and "35.0" not in main
    assert "| push door | – / – | – / – | 35.0 / – | 36.0 / – |" in robust.split("## Critic F1")[0]
    assert sorted(json.loads(out.json.read_text())) == [
        "eqvafford/so3/train_cats", "eqvafford/so3/train_cats/v1_physics", "eqvafford/z/train_cats",
        "eqvafford/z/train_cats/v1_physics"]
    # Without a v2 file the tables are v1's, as before the field.
    md = report(results=[str(tmp_path / "z_v1.json")], out=str(tmp_path / "R1")).markdown.read_text()
    assert "## Task success rate\n" in md and "robustness" not in md
    # The robustness row is the deployed protocol alone.
    (tmp_path / "paper_v1.json").write_text(json.dumps(cell("z", 0.3, protocol="paper")))
    with pytest.raises(ValueError, match=r"paper_v1.json ran benchmark v1 beside benchmark v2's files"):
        report(results=[str(tmp_path / "z.json"), str(tmp_path / "paper_v1.json")], out=str(tmp_path / "R2"))


def test_report_lists_each_cells_feature_spread_with_its_lowest_level(tmp_path):
    task = {"successes": 1, "episodes": 2, "rate": 0.5, "ci95": [0.1, 0.9]}
    cells = {"w": {"model": "where2act", "feature_spread": {"sa0": 0.5, "fp0": 0.0004, "fp3": 0.9}},
             "e": {"model": "eqvafford", "feature_spread": {"out": 1.4}}, "old": {"model": "eqvafford", "seed": 1}}
    paths = []
    for name, extra in cells.items():
        r = {"checkpoint": "c.pt", "model": "eqvafford", "setting": "z" if name != "old" else "so3",
             "split": "train-cats", "episodes": 2, "seed": 0, "wall_time": 1.0, "success": {t: task for t in TASKS},
             "f1": {}, **extra}
        paths.append(tmp_path / f"{name}.json")
        paths[-1].write_text(json.dumps(r))
    md = report(results=[str(p) for p in paths], out=str(tmp_path / "R")).markdown.read_text()
    table = md.split("## Feature spread over points (held-out clouds)")[1].split("\n## ")[0]
    assert "below 0.001 every point looks alike there" in table
    assert "| EqvAfford z train_cats | out 1.4 | out 1.4 |" in table
    assert "| Where2Act z train_cats | fp0 0.0004 | sa0 0.5, fp0 0.0004, fp3 0.9 |" in table
    assert "so3" not in table  # a file from before the figure has none
