"""scripts/lib.sh (release.sh, pull_leg.sh): a failed training is not marked done, and `both`
fails when either model's job fails, after waiting for the other."""

import subprocess
from pathlib import Path

LIB = Path(__file__).resolve().parent.parent / "scripts/lib.sh"


def _script(tmp_path, *, stub: str, run: str) -> str:
    """A bash script on lib.sh whose eqv-planner is `stub` (a bash body), running `run` with
    `job MODEL` = that model's leg."""
    path = tmp_path / "stub"
    path.write_text("#!/usr/bin/env bash\n" + stub)
    path.chmod(0o755)
    return f"""
    set -euo pipefail
    source {LIB}
    bin={path}
    job() {{ leg "$1" ""; }}
    {run}
    """


def test_both_waits_for_both_and_fails_if_either_fails(tmp_path):
    # A stand-in for eqv-planner: `train` fails for the baseline, takes a while for EqvAfford.
    script = _script(tmp_path, stub='if [[ "$*" == *where2act* ]]; then exit 3; fi\n'
                                    "sleep 1; echo trained > eqvafford.done\n",
                     run="if both t job; then echo both-ok; else echo both-failed; fi")
    r = subprocess.run(["bash", "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "both-failed"
    assert (tmp_path / "eqvafford.done").is_file()  # the other job ran to its end first
    assert (tmp_path / "runs/.trained_eqvafford").is_file()
    assert not (tmp_path / "runs/.trained_where2act").exists()  # a failed leg is not marked done


def test_killing_the_script_stops_its_jobs_children(tmp_path):
    """A kill of release.sh (or any script on lib.sh) must not leave a training running: a
    re-run would race it on the same run folder."""
    import signal
    import time

    script = _script(tmp_path, stub='echo $$ > "pid_$RANDOM"\nsleep 60\n', run="both t job")
    proc = subprocess.Popen(["bash", "-c", script], cwd=tmp_path, start_new_session=True)
    deadline = time.monotonic() + 30
    while len(list(tmp_path.glob("pid_*"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    pids = [int(p.read_text()) for p in tmp_path.glob("pid_*")]
    assert len(pids) == 2
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=10) == 143

    def running(pid):  # a killed process not yet reaped is a zombie: not running
        try:
            return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
        except FileNotFoundError:
            return False

    deadline = time.monotonic() + 5
    while any(map(running, pids)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [p for p in pids if running(p)], "trainings left running"
    assert not (tmp_path / "runs/.trained_eqvafford").exists()


def _leg_tree(tmp_path, markers=(), evals=()):
    """A repo-shaped folder with the real scripts/onpolicy_leg.sh and lib.sh and a stand-in
    eqv-planner that logs its arguments."""
    root = tmp_path / "repo"
    (root / "scripts").mkdir(parents=True)
    for name in ("onpolicy_leg.sh", "lib.sh"):
        (root / "scripts" / name).write_text((LIB.parent / name).read_text())
    (root / "scripts/onpolicy_leg.sh").chmod(0o755)
    stub = root / ".venv/bin/eqv-planner"
    stub.parent.mkdir(parents=True)
    stub.write_text('#!/usr/bin/env bash\necho "$*" >> calls.log\n')
    stub.chmod(0o755)
    (root / "runs").mkdir()
    for m in markers:
        (root / "runs" / f".trained_{m}").touch()
    for e in evals:
        (root / e).parent.mkdir(parents=True, exist_ok=True)
        (root / e).write_text("{}")
    return root


def _run_leg(root, *args):
    return subprocess.run(["scripts/onpolicy_leg.sh", *args], cwd=root, capture_output=True, text=True, timeout=60)


def test_the_onpolicy_leg_chains_on_the_first_leg_and_its_baseline(tmp_path):
    root = _leg_tree(tmp_path, markers=["eqvafford", "eqvafford_r3"],
                     evals=["runs/eval/where2act_z_train-cats.json", "runs/eval_v2/where2act_z_other.json"])
    r = _run_leg(root, "7")
    assert r.returncode == 0, r.stderr
    calls = (root / "calls.log").read_text().splitlines()
    assert calls[0] == "collect --out data/onpolicy_z --config configs/collect_onpolicy_z.yaml --workers 2"
    assert calls[1] == "dataset merge data/onpolicy_z data/pushpull_z"
    assert calls[2].startswith("train --config configs/train_eqvafford_pushpull_z_op.yaml --data data/pushpull_z "
                               "--out runs/eqvafford_z_op --threads 2")
    evals = [c for c in calls if c.startswith("evaluate")]
    assert len(evals) == 4 and all("--checkpoint runs/eqvafford_z_op/checkpoint.pt" in c and "--episodes 7" in c
                                   and "--out runs/eval_op/eqvafford_" in c for c in evals)
    # Both settings score the same held-out set of each split (evaluate moves the clouds).
    data = {(c.split("--setting ")[1].split()[0], c.split("--split ")[1].split()[0]): c.split("--data ")[1].split()[0]
            for c in evals}
    assert data == {(s, "train-cats"): "data/heldout_test_shapes" for s in ("z", "so3")} | \
        {(s, "test-cats"): "data/heldout_test_cats" for s in ("z", "so3")}
    assert calls[-1].startswith("report runs/eval_op/") and calls[-1].endswith("--out runs/eval_op/RESULTS")
    # The first leg's evaluations of the baseline complete the table.
    assert sorted(p.name for p in (root / "runs/eval_op").glob("where2act_*")) == ["where2act_z_train-cats.json"]


def test_the_onpolicy_leg_refuses_missing_legs_before_collecting(tmp_path):
    root = _leg_tree(tmp_path)
    r = _run_leg(root, "7")
    assert r.returncode == 2 and "the on-policy leg needs runs/eqvafford_z" in r.stderr
    (root / "runs/.trained_eqvafford").touch()
    r = _run_leg(root, "7")
    assert r.returncode == 2 and "the on-policy leg needs the more-pulls leg" in r.stderr
    (root / "runs/.trained_eqvafford_r3").touch()
    r = _run_leg(root, "7")
    assert r.returncode == 2 and "the on-policy leg needs runs/eval/where2act_*.json" in r.stderr
    assert not (root / "calls.log").exists()  # nothing collected or trained


def _logged(tmp_path, run: str):
    """`run` on lib.sh with an eqv-planner that logs its arguments: (the run, the logged calls)."""
    script = _script(tmp_path, stub='echo "$*" >> calls.log\n', run=run)
    r = subprocess.run(["bash", "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r, (tmp_path / "calls.log").read_text().splitlines()


def test_clearance_cells_are_evaluated_apart_without_held_out_data(tmp_path):
    r, calls = _logged(tmp_path, "mkdir -p ev && evaluate_settings eqvafford _op 5 ev clearance && evaluate eqvafford "
                                 "_op 5 ev z && if evaluate eqvafford _op 5 ev z typo; then echo accepted; fi")
    assert "accepted" not in r.stdout and "6th argument 'typo': allowed 'clearance', 'kind_prior'" in r.stderr
    checked = [c for c in calls if "--clearance" in c]
    assert len(checked) == 4 and not any("--data" in c for c in checked)
    assert sorted(c.split("--out ")[1] for c in checked) == sorted(
        f"ev/eqvafford_{s}_{sp}_clearance.json" for s in ("z", "so3") for sp in ("train-cats", "test-cats"))
    protocol = [c for c in calls if "--clearance" not in c]
    assert len(protocol) == 2 and all("--data data/heldout_test_" in c for c in protocol)
    assert all("--checkpoint runs/eqvafford_z_op/checkpoint.pt" in c and "--episodes 5" in c for c in calls)


def test_kind_prior_cells_are_evaluated_apart_with_the_power(tmp_path):
    _, calls = _logged(tmp_path, "mkdir -p ev && evaluate_settings eqvafford _part_kind 5 ev kind_prior && "
                                 "KIND_PRIOR=0.5 KIND_PRIOR_MIN_POINTS=25 evaluate eqvafford _part_kind 5 ev z "
                                 "kind_prior+clearance")
    prior = [c for c in calls if "--clearance" not in c]
    assert len(prior) == 4 and all("--kind-prior 0.25 --kind-prior-min-points 0" in c and "--data" not in c
                                   for c in prior)
    assert sorted(c.split("--out ")[1] for c in prior) == sorted(
        f"ev/eqvafford_{s}_{sp}_kind_prior.json" for s in ("z", "so3") for sp in ("train-cats", "test-cats"))
    both = [c for c in calls if "--clearance" in c]
    assert len(both) == 2 and all("--kind-prior 0.5 --kind-prior-min-points 25" in c and "_z_" in c
                                  and c.endswith("_kind_prior+clearance.json")
                                  for c in both)
    assert all("--checkpoint runs/eqvafford_z_part_kind/checkpoint.pt" in c for c in calls)
    # The handle power goes with the prior (default 0: off).
    assert all("--handle-prior 0 " in c for c in calls)
    before = len(calls)
    _, calls = _logged(tmp_path, "mkdir -p ev2 && KIND_PRIOR_HANDLE=0.5 evaluate eqvafford _part_kind 5 ev2 z kind_prior")
    calls = calls[before:]  # the log holds the first run's calls too
    assert len(calls) == 2 and all("--kind-prior 0.25 --kind-prior-min-points 0 --handle-prior 0.5 " in c for c in calls)


def test_release2_data_stage_collects_into_the_cache_and_records_its_commit(tmp_path):
    """The stage's datasets and done marks live in the cache (not the work tree), a second run
    collects nothing again, and the stage records the commit it ran from."""
    import os

    root = Path(__file__).resolve().parent.parent
    calls = tmp_path / "calls.txt"
    stub = tmp_path / "eqv-planner"
    stub.write_text(f"#!/usr/bin/env bash\necho \"$*\" >> {calls}\n")
    stub.chmod(0o755)
    env = {**os.environ, "EQV_PLANNER_CACHE": str(tmp_path / "cache"), "EQV_PLANNER_BIN": str(stub)}
    for _ in range(2):
        proc = subprocess.run(["scripts/release2.sh", "data"], cwd=root, env=env, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
    data = tmp_path / "cache/release2/data"
    lines = calls.read_text().splitlines()
    collects = [line for line in lines if line.startswith("collect")]
    assert collects == [
        f"collect --out {data}/pushpull_z --config configs/collect_v2_pushpull_z.yaml --workers 2",
        f"collect --out {data}/pull_z --config configs/collect_v2_pull_z.yaml --workers 2",
        f"collect --out {data}/push_z --config configs/collect_v2_push_z.yaml --workers 2",
        f"collect --out {data}/heldout_test_shapes --split test_shapes --config configs/heldout_v2.yaml --workers 2",
        f"collect --out {data}/heldout_test_cats --split test_cats --config configs/heldout_v2.yaml --workers 2"]
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True).stdout.strip()
    assert (tmp_path / "cache/release2/stages/data.txt").read_text().splitlines()[0] == head
    assert not list(root.glob("runs/.collected_heldout_test_cats"))  # no marks in the work tree
    proc = subprocess.run(["scripts/release2.sh", "publish"], cwd=root, env=env, capture_output=True, text=True)
    assert proc.returncode == 2 and "release2: unknown stage 'publish'; stages: data, train, part_kind, eval, report, goals, status" in proc.stderr


def _evaluate_stub(tmp_path) -> tuple[Path, Path]:
    """A stand-in for eqv-planner that logs its arguments (to the second path) and writes {} to
    the --out an evaluation names."""
    calls = tmp_path / "calls.txt"
    stub = tmp_path / "eqv-planner"
    stub.write_text(f'#!/usr/bin/env bash\necho "$*" >> {calls}\n'
                    'while (($#)); do [[ $1 == --out ]] && echo {{}} > "$2"; shift; done\n')
    stub.chmod(0o755)
    return stub, calls


def test_release2_goals_stage_runs_each_cell_once_and_tabulates_them(tmp_path):
    """A cell per setting and split, with the suite's prior and memory; a cell already there (a
    finished one from an earlier sitting) is not run again; then report over the cells."""
    import os

    root = Path(__file__).resolve().parent.parent
    stub, calls = _evaluate_stub(tmp_path)
    goals = tmp_path / "goals"
    goals.mkdir()
    (goals / "eqvafford_so3_test-cats.json").write_text("{}")  # finished in an earlier sitting
    env = {**os.environ, "EQV_PLANNER_CACHE": str(tmp_path / "cache"), "EQV_PLANNER_BIN": str(stub),
           "GOALS_DIR": str(goals), "GOAL_EPISODES": "3"}
    proc = subprocess.run(["scripts/release2.sh", "goals"], cwd=root, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    lines = calls.read_text().splitlines()
    cells = sorted(line for line in lines if line.startswith("evaluate"))
    assert len(cells) == 3 and all(
        "--goals --checkpoint models/eqvafford_pushpull_z_part_kind/checkpoint.pt --kind-prior 0.125 "
        "--kind-prior-min-points 50 --memory" in c and "--episodes 3" in c for c in cells)
    assert {c.split("--setting ")[1].split(" --out")[0] for c in cells} == {
        "z --split train-cats --episodes 3", "so3 --split train-cats --episodes 3", "z --split test-cats --episodes 3"}
    assert lines[-1].startswith("report ") and lines[-1].count("eqvafford_") == 4
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True).stdout.strip()
    assert (tmp_path / "cache/release2/stages/goals.txt").read_text().splitlines()[0] == head


def _setup_torch_calls(tmp_path, *, args=(), gpu: bool, torch: str = "") -> tuple[int, list[str], str]:
    """Runs a copy of scripts/setup.sh with stand-ins for dpkg-query, nvidia-smi and the venv's
    python (torch: '' none installed, 'cpu' or 'cuda' build) and returns its exit code, the pip
    calls it made and its stderr."""
    import os
    import shutil

    root = Path(__file__).resolve().parent.parent
    repo = tmp_path / "repo"
    (repo / "scripts").mkdir(parents=True)
    shutil.copy(root / "scripts/setup.sh", repo / "scripts/setup.sh")
    stubs = tmp_path / "bin"
    stubs.mkdir()
    calls = tmp_path / "calls.txt"
    scripts = {"dpkg-query": "echo 'install ok installed'",
               "nvidia-smi": "echo 'GPU 0: NVIDIA H100 80GB HBM3 (UUID: GPU-0)'" if gpu else "exit 9"}
    (repo / ".venv/bin").mkdir(parents=True)
    scripts[str(repo / ".venv/bin/python")] = (
        f'[[ $1 == -m ]] && {{ echo "${{*:2}}" >> {calls}; exit 0; }}\n'
        f'case $2 in *torch.version.cuda*) [[ "{torch}" == cuda ]] ;; *"import torch"*) [[ -n "{torch}" ]] ;;'
        ' *) echo "torch 2.13.0 drake 1.51.1" ;; esac')
    for name, body in scripts.items():
        path = stubs / name if "/" not in name else Path(name)
        path.write_text("#!/usr/bin/env bash\n" + body + "\n")
        path.chmod(0o755)
    env = {**os.environ, "PATH": f"{stubs}:{os.environ['PATH']}"}
    proc = subprocess.run(["scripts/setup.sh", *args], cwd=repo, env=env, capture_output=True, text=True)
    pips = calls.read_text().splitlines() if calls.exists() else []
    return proc.returncode, pips, proc.stderr


PIP = "pip -q --disable-pip-version-check "
CUDA_TORCH = PIP + "install torch==2.13.0 --index-url https://download.pytorch.org/whl/cu128"
PACKAGE = PIP + "install -e .[test]"


def test_setup_installs_the_cuda_torch_where_a_gpu_is_seen_and_the_cpu_build_elsewhere(tmp_path):
    assert _setup_torch_calls(tmp_path / "gpu", gpu=True)[:2] == (0, [CUDA_TORCH, PACKAGE])
    # A venv made before on the CPU build is moved to the CUDA build; one on the CUDA build is kept.
    assert _setup_torch_calls(tmp_path / "gpu_cpu", gpu=True, torch="cpu")[1] == [
        PIP + "uninstall -y torch", CUDA_TORCH, PACKAGE]
    assert _setup_torch_calls(tmp_path / "gpu_cuda", gpu=True, torch="cuda")[1] == [PACKAGE]
    assert _setup_torch_calls(tmp_path / "cpu", gpu=False)[1] == [PIP + "install torch==2.13.0+cpu", PACKAGE]
    assert _setup_torch_calls(tmp_path / "cpu_cpu", gpu=False, torch="cpu")[1] == [PACKAGE]
    # The options overrule what the driver says.
    assert _setup_torch_calls(tmp_path / "forced", args=["--cuda"], gpu=False)[1] == [CUDA_TORCH, PACKAGE]
    assert _setup_torch_calls(tmp_path / "cpu_only", args=["--cpu"], gpu=True)[1] == [
        PIP + "install torch==2.13.0+cpu", PACKAGE]
    rc, pips, err = _setup_torch_calls(tmp_path / "bad", args=["--gpu"], gpu=True)
    assert (rc, pips) == (2, []) and "setup: unknown option --gpu (allowed: --test, --cuda, --cpu)" in err


def _train_stub(tmp_path) -> tuple[Path, Path]:
    """A stand-in for eqv-planner that logs its arguments (to the second path); train writes its
    run's files into --out (the checkpoint holds the run's folder), dataset stats prints "units 3"
    and dataset merge notes its source in the destination's merged.txt."""
    calls = tmp_path / "calls.txt"
    stub = tmp_path / "eqv-planner"
    stub.write_text(f'#!/usr/bin/env bash\necho "$*" >> {calls}\n'
                    '[[ $1 == dataset && $2 == stats ]] && echo "units 3"\n'
                    '[[ $1 == dataset && $2 == merge ]] && mkdir -p "$4" && echo "+$3" >> "$4/merged.txt"\n'
                    '[[ $1 == train ]] && while (($#)); do [[ $1 == --out ]] && mkdir -p "$2" && '
                    'echo "$2" > "$2/checkpoint.pt" && echo {} > "$2/train_config.json" && echo > "$2/metrics.jsonl"; '
                    'shift; done\nexit 0\n')
    stub.chmod(0o755)
    return stub, calls


def test_release2_train_stage_trains_each_model_on_its_own_copy_and_ships_the_small_artefacts(tmp_path):
    """The offline sets finished first, then merged once per model (adaptive rounds append to
    it); the same recipe per model; a killed training resumed, a finished one not run again; the
    checkpoint, metrics, config, data summary and commit into models/v2/MODEL."""
    import os

    root = Path(__file__).resolve().parent.parent
    stub, calls = _train_stub(tmp_path)
    release = tmp_path / "cache/release2"
    (release / "stages").mkdir(parents=True)
    (release / "data/pushpull_z").mkdir(parents=True)
    (release / "data/pushpull_z/dataset.json").write_text("{}")  # a killed collection of the offline data
    (release / "runs/where2act").mkdir(parents=True)
    (release / "runs/where2act/train_state.pt").write_text("killed")  # a killed training
    ship = tmp_path / "v2"
    env = {**os.environ, "EQV_PLANNER_CACHE": str(tmp_path / "cache"), "EQV_PLANNER_BIN": str(stub),
           "MODELS_DIR": str(ship)}

    def stage(*args):
        return subprocess.run(["scripts/release2.sh", "train", *args], cwd=root, env=env, capture_output=True,
                              text=True)

    for model in ("eqvafford", "eqvafford", "where2act"):
        proc = stage(model)
        assert proc.returncode == 0, proc.stderr
    lines = calls.read_text().splitlines()
    # The offline sets are finished once, before the first training; the held-out sets wait for the data stage.
    assert [line for line in lines if line.startswith("collect")] == [
        f"collect --out {release}/data/pushpull_z --config configs/collect_v2_pushpull_z.yaml --workers 2 --resume",
        f"collect --out {release}/data/pull_z --config configs/collect_v2_pull_z.yaml --workers 2",
        f"collect --out {release}/data/push_z --config configs/collect_v2_push_z.yaml --workers 2"]
    assert lines[0].startswith("collect") and lines[3].startswith("dataset merge")
    trains = [line for line in lines if line.startswith("train")]
    assert trains == [
        f"train --config configs/train_v2_eqvafford.yaml --data {release}/data/offline_z_eqvafford "
        f"--out {release}/runs/eqvafford --threads 2",
        f"train --config configs/train_v2_where2act.yaml --data {release}/data/offline_z_where2act "
        f"--out {release}/runs/where2act --threads 2 --resume"]
    for model in ("eqvafford", "where2act"):  # each model's own merge of the three offline sets, made once
        assert (release / f"data/offline_z_{model}/merged.txt").read_text().split() == [
            f"+{release}/data/{part}" for part in ("pushpull_z", "pull_z", "push_z")]
        assert sorted(p.name for p in (ship / model).iterdir()) == [
            "checkpoint.pt", "commit.txt", "data.txt", "metrics.jsonl", "train_config.json"]
        assert (ship / model / "data.txt").read_text() == "units 3\n"
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True).stdout.strip()
    assert (ship / "eqvafford/commit.txt").read_text().splitlines()[0] == head
    assert not list(release.glob("data/*.tmp"))
    proc = stage("pointnet")
    assert proc.returncode == 2 and "release2 train: MODEL 'pointnet': allowed eqvafford, where2act" in proc.stderr


def test_release2_eval_stage_runs_each_cell_once_and_report_tabulates_them(tmp_path):
    """Three tables' cells per setting and split (the deployed protocol with the held-out set of the
    split, the paper's protocol, benchmark v1's physics), at benchmark v2 but the last, and for
    EqvAfford a fourth, its part-kind checkpoint with the prior and the clearance check; a cell
    already there is kept; report reads every cell."""
    import os

    root = Path(__file__).resolve().parent.parent
    stub, calls = _evaluate_stub(tmp_path)
    release = tmp_path / "cache/release2"
    (release / "stages").mkdir(parents=True)
    for done in ("data", "train_eqvafford", "train_where2act", "train_eqvafford_part_kind",
                 "train_eqvafford_part_kind_balanced", "train_eqvafford_part_kind_handle"):
        (release / f"stages/{done}.txt").write_text(f"abc {done}\n")
    for part in ("pushpull_z", "pull_z", "push_z", "heldout_test_shapes", "heldout_test_cats"):
        (release / f".collected_{part}").write_text("")  # every set collected
    for model in ("eqvafford", "where2act"):
        (release / f"data/offline_z_{model}").mkdir(parents=True)  # and merged for each model
    cells = tmp_path / "eval"
    cells.mkdir()
    (cells / "eqvafford_so3_test-cats_paper.json").write_text("{}")  # finished in an earlier sitting
    ship = tmp_path / "v2"
    env = {**os.environ, "EQV_PLANNER_CACHE": str(tmp_path / "cache"), "EQV_PLANNER_BIN": str(stub),
           "EVAL_DIR": str(cells), "EPISODES": "3", "RESULTS": str(tmp_path / "RESULTS"), "MODELS_DIR": str(ship)}
    for stage in (["eval", "eqvafford"], ["report"]):
        proc = subprocess.run(["scripts/release2.sh", *stage], cwd=root, env=env, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
    lines = calls.read_text().splitlines()
    evaluations = [line for line in lines if line.startswith("evaluate")]
    by_out = {line.split("--out ")[1]: line for line in evaluations}
    assert len(evaluations) == 15 and len(by_out) == 15 and all("--episodes 3" in line for line in evaluations)
    # The prior's cells read the part-kind checkpoint, the others the policy's.
    for out, line in by_out.items():
        name = "eqvafford_part_kind" if "_kind_prior" in out else "eqvafford"
        assert line.startswith(f"evaluate --checkpoint {ship}/{name}/checkpoint.pt --setting "), line
    # The trained model and its head are shipped into this tree first, not trained again, nor their data collected.
    assert not [line for line in lines if line.startswith(("train", "collect", "dataset merge"))]
    assert (ship / "eqvafford/commit.txt").read_text() == "abc train_eqvafford\n"
    assert (ship / "eqvafford_part_kind/commit.txt").read_text() == "abc train_eqvafford_part_kind_handle\n"
    held = f"--benchmark v2 --data {release}/data/heldout_test_shapes --out"
    assert held in by_out[f"{cells}/eqvafford_z_train-cats.json"]
    assert "--benchmark v2 --protocol paper --out" in by_out[f"{cells}/eqvafford_so3_train-cats_paper.json"]
    robustness = by_out[f"{cells}/eqvafford_z_test-cats_v1_physics.json"]
    assert "--split test-cats --episodes 3 --benchmark v1 --out" in robustness
    prior = "--kind-prior 0.125 --kind-prior-min-points 50 --handle-prior 1"
    assert f"--benchmark v2 --data {release}/data/heldout_test_cats {prior} --clearance --out" in by_out[
        f"{cells}/eqvafford_z_test-cats_kind_prior+clearance.json"]
    assert f"{cells}/eqvafford_so3_test-cats_paper.json" not in by_out
    assert lines[-1].startswith("report ") and lines[-1].count(".json") == 16
    assert lines[-1].endswith(f"--out {tmp_path}/RESULTS")
    # The baseline has no part-kind head: its cells are the first three tables'.
    proc = subprocess.run(["scripts/release2.sh", "eval", "where2act"], cwd=root, env=env, capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stderr
    added = [line.split("--out ")[1] for line in calls.read_text().splitlines()[len(lines):] if "evaluate" in line]
    assert sorted(Path(out).name for out in added) == sorted(
        f"where2act_{setting}_{split}{variant}.json" for setting in ("z", "so3") for split in ("train-cats", "test-cats")
        for variant in ("", "_paper", "_v1_physics"))
    proc = subprocess.run(["scripts/release2.sh", "eval", "pointnet"], cwd=root, env=env, capture_output=True,
                          text=True)
    assert proc.returncode == 2 and "release2 eval: MODEL 'pointnet': allowed eqvafford, where2act" in proc.stderr


def test_release2_part_kind_stage_chains_release_1s_three_trainings_from_the_v2_policy(tmp_path):
    """Each head training starts from the one before (the first from release 2's EqvAfford), on
    the push/pull set's labelled clouds with release 1's configs; a killed one resumes, finished
    ones are not run again; the last is shipped into models/v2/eqvafford_part_kind."""
    import os

    root = Path(__file__).resolve().parent.parent
    stub, calls = _train_stub(tmp_path)
    release = tmp_path / "cache/release2"
    (release / "stages").mkdir(parents=True)
    (release / "stages/train_eqvafford.txt").write_text("abc\n")
    for part in ("pushpull_z", "pull_z", "push_z"):
        (release / f".collected_{part}").write_text("")
    (release / "data/offline_z_eqvafford").mkdir(parents=True)
    (release / "runs/eqvafford_part_kind_balanced").mkdir(parents=True)
    (release / "runs/eqvafford_part_kind_balanced/train_state.pt").write_text("killed")
    ship = tmp_path / "v2"
    env = {**os.environ, "EQV_PLANNER_CACHE": str(tmp_path / "cache"), "EQV_PLANNER_BIN": str(stub),
           "MODELS_DIR": str(ship)}
    for _ in range(2):
        proc = subprocess.run(["scripts/release2.sh", "part_kind"], cwd=root, env=env, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
    trains = [line for line in calls.read_text().splitlines() if line.startswith("train")]
    runs, labels = release / "runs", release / "data/pushpull_z"
    assert trains == [
        f"train --config configs/train_eqvafford_part_kind.yaml --data {labels} --init-from "
        f"{runs}/eqvafford/checkpoint.pt --out {runs}/eqvafford_part_kind --threads 2",
        f"train --config configs/train_eqvafford_part_kind_balanced.yaml --data {labels} --init-from "
        f"{runs}/eqvafford_part_kind/checkpoint.pt --out {runs}/eqvafford_part_kind_balanced --threads 2 --resume",
        f"train --config configs/train_eqvafford_part_kind_handle.yaml --data {labels} --init-from "
        f"{runs}/eqvafford_part_kind_balanced/checkpoint.pt --out {runs}/eqvafford_part_kind_handle --threads 2"]
    dest = ship / "eqvafford_part_kind"
    assert (dest / "checkpoint.pt").read_text() == f"{runs}/eqvafford_part_kind_handle\n"
    assert (dest / "data.txt").read_text() == "units 3\n"
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True).stdout.strip()
    assert (dest / "commit.txt").read_text().splitlines()[0] == head


def test_release2_status_says_which_stages_are_done_and_how_far_each_dataset_is(tmp_path):
    import os

    root = Path(__file__).resolve().parent.parent
    stub, _ = _train_stub(tmp_path)
    release = tmp_path / "cache/release2"
    (release / "stages").mkdir(parents=True)
    (release / "stages/train_eqvafford.txt").write_text("0123456789abcdef\n2026-12-22T01:00:00Z\n")
    (release / ".collected_pushpull_z").write_text("")
    (release / "data/pull_z").mkdir(parents=True)
    (release / "data/pull_z/dataset.json").write_text("{}")  # under way
    env = {**os.environ, "EQV_PLANNER_CACHE": str(tmp_path / "cache"), "EQV_PLANNER_BIN": str(stub)}
    proc = subprocess.run(["scripts/release2.sh", "status"], cwd=root, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    rows = {line.split()[0]: " ".join(line.split()[1:]) for line in proc.stdout.splitlines()}
    assert rows["train_eqvafford"] == "done 2026-12-22T01:00:00Z, commit 0123456789ab"
    assert rows["train_where2act"] == rows["train_eqvafford_part_kind_handle"] == rows["goals"] == "not done"
    assert rows["data/pushpull_z"] == "collected"
    assert rows["data/pull_z"] == "under way: units 3"
    assert rows["data/push_z"] == rows["data/heldout_test_cats"] == "not started"
    assert list(rows)[:6] == ["data", "train_eqvafford", "train_where2act", "train_eqvafford_part_kind",
                              "train_eqvafford_part_kind_balanced", "train_eqvafford_part_kind_handle"]
