"""`evaluate --kind-prior` and `--handle-prior` through the CLI."""

import json

from part_kind_runs import SHIPPED

from eqv_planner.decide.policy import Policy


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
