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
