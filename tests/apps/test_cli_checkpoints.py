"""Every command that loads a checkpoint, given one that holds code or lacks what a checkpoint
has: exit 2 with a message naming the file and what is wrong, the code never run, and no advice
to load it with its code allowed to run (torch's weights_only=False)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from bad_checkpoints import CODE, MALFORMED, code_holding, malformed, saved

from eqv_planner.apps.cli import main

ROOT = Path(__file__).resolve().parents[2]


def _file(path: Path, text: str) -> str:
    path.write_text(text)
    return str(path)


# Command line for each command that loads a checkpoint, given the checkpoint and a scratch folder.
COMMANDS = {
    "run": lambda ckpt, d: ["run", _file(d / "s.yaml", "s:\n  object: {family: microwave, seed: 0}\n"
                                         "  task: {mode: goal, goal: close_door, max_steps: 1}\n"
                                         f"  checkpoint: {ckpt}\n")],
    "evaluate": lambda ckpt, d: ["evaluate", "--checkpoint", str(ckpt), "--episodes", "1"],
    "train init_from": lambda ckpt, d: ["train", "--config", _file(d / "t.yaml", f"init_from: {ckpt}\n"),
                                        "--out", str(d / "run")],
    "collect policy": lambda ckpt, d: ["collect", "--config", _file(d / "c.yaml", f"policy: {ckpt}\n"),
                                       "--observations", "1", "--out", str(d / "ds")],
    "bench decide": lambda ckpt, d: ["bench", "decide", "--checkpoint", str(ckpt), "--repeats", "1"],
}
MESSAGES = {
    "zip": "zip.pt: not a trusted checkpoint of this project: it holds pickled code (a reference to io.open)",
    "legacy": "legacy.pt: not a trusted checkpoint of this project: it holds pickled code (a reference to io.open)",
    "raw": "raw.pt: not a trusted checkpoint of this project: it holds pickled code (a reference to io.open)",
    "raw_framed": "raw_framed.pt: cannot be read as a checkpoint: not a file torch.save writes (unsupported pickle "
                  "opcode 149), and it is not handed to a loader that would run code it may hold",
    "state_dict": "state_dict.pt: not a trusted checkpoint of this project: it holds pickled code (a reference to "
                  "io.open), and loading it would run that code, so loading is refused",
    "no_backbone": "no_backbone.pt: checkpoint config has no 'backbone' "
                   "(keys: hidden, input_frame, latent_dim, primitive_dim); "
                   "is this a checkpoint written by eqv-planner train?",
    "mislabelled": "mislabelled.pt: checkpoint config has no 'backbone' (keys: encoder, hidden, latent_dim, "
                   "part_kind, part_kind_handle, primitive_dim): it is a 'eqvafford' model's config in a checkpoint "
                   "of kind 'where2act'; is this a checkpoint written by eqv-planner train?",
    "no_config": "no_config.pt: checkpoint has no 'config' (keys: format, kind, meta, state_dict); is this a "
                 "checkpoint written by eqv-planner train?",
}


@pytest.fixture(scope="module")
def bad(tmp_path_factory):
    """name -> a bad checkpoint (CODE: code-holding, MALFORMED), and the marker their code would make."""
    d = tmp_path_factory.mktemp("bad_checkpoints")
    marker = d / "MARKER"
    files = {how: code_holding(d / f"{how}.pt", marker=marker, how=how) for how in CODE}
    files |= {how: malformed(d / f"{how}.pt", how=how) for how in MALFORMED}
    return files, marker


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_refuses_a_bad_checkpoint_naming_it_and_runs_none_of_its_code(command, bad, tmp_path, capsys,
                                                                                    monkeypatch):
    files, marker = bad
    # Even where the environment asks torch to load every file with its code allowed to run.
    monkeypatch.setenv("TORCH_FORCE_NO_WEIGHTS_ONLY_LOAD", "1")
    for how, path in files.items():
        work = tmp_path / how
        work.mkdir()
        assert main(COMMANDS[command](path, work)) == 2, how
        err = capsys.readouterr().err
        assert MESSAGES[how] in err and "weights_only" not in err, (how, err)
        assert not marker.exists(), how


def test_the_load_refused_in_a_subprocess_prints_one_message_and_no_traceback(bad, tmp_path):
    files, marker = bad
    env = dict(os.environ, TORCH_FORCE_NO_WEIGHTS_ONLY_LOAD="1")
    proc = subprocess.run([sys.executable, "-m", "eqv_planner.apps.cli", "evaluate", "--checkpoint",
                           str(files["state_dict"]), "--episodes", "1"], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 2 and proc.stderr.strip().splitlines() == [
        f"eqv-planner: error: {files['state_dict']}: not a trusted checkpoint of this project: it holds pickled code "
        "(a reference to io.open), and loading it would run that code, so loading is refused; use a checkpoint "
        "written by eqv-planner train"], proc.stderr
    assert not marker.exists()


def test_a_warm_start_from_another_kind_names_both(tmp_path, capsys):
    ckpt = saved(tmp_path / "w.pt", kind="where2act")
    config = _file(tmp_path / "t.yaml", f"model: eqvafford\ninit_from: {ckpt}\n")
    assert main(["train", "--config", config, "--out", str(tmp_path / "run")]) == 2
    assert "a 'where2act' checkpoint; train.model is 'eqvafford'" in capsys.readouterr().err


@pytest.mark.parametrize("bad_file", ["train_state.pt", "checkpoint.pt"])
def test_train_resume_refuses_a_code_holding_state_or_checkpoint(bad_file, tmp_path, capsys):
    """A run directory whose train state, or (for a state that holds no weights) whose
    checkpoint, holds code: the resume is refused and the code never runs."""
    import dataclasses
    import json

    import torch

    from eqv_planner.training.config import TrainConfig

    run, marker = tmp_path / "run", tmp_path / "MARKER"
    run.mkdir()
    (run / "train_config.json").write_text(json.dumps(dataclasses.asdict(TrainConfig())))
    if bad_file == "train_state.pt":
        code_holding(run / "train_state.pt", marker=marker, how="state_dict")
        saved(run / "checkpoint.pt", kind="eqvafford")
    else:  # a state written before states held the weights: they come from checkpoint.pt
        torch.save({"step": 1, "stage": 0, "adaptive_done": 0, "optimizer": {}}, run / "train_state.pt")
        code_holding(run / "checkpoint.pt", marker=marker, how="state_dict")
    assert main(["train", "--out", str(run), "--resume"]) == 2
    err = capsys.readouterr().err
    expected = (f"no readable train state in {run} (train_state.pt: unreadable: it holds objects other than "
                "tensors and numbers" if bad_file == "train_state.pt" else
                f"{run / 'checkpoint.pt'}: not a trusted checkpoint of this project: it holds pickled code")
    assert expected in err, err
    assert "weights_only" not in err and not marker.exists()
