"""scripts/lib.sh (release.sh, pull_leg.sh): a failed training is not marked done, and `both`
fails when either model's job fails, after waiting for the other."""

import subprocess
from pathlib import Path

LIB = Path(__file__).resolve().parent.parent / "scripts/lib.sh"


def test_both_waits_for_both_and_fails_if_either_fails(tmp_path):
    # A stand-in for eqv-planner: `train` fails for the baseline, takes a while for EqvAfford.
    stub = tmp_path / "stub"
    stub.write_text("#!/usr/bin/env bash\n"
                    'if [[ "$*" == *where2act* ]]; then exit 3; fi\n'
                    "sleep 1; echo trained > eqvafford.done\n")
    stub.chmod(0o755)
    script = f"""
    set -euo pipefail
    source {LIB}
    bin={stub}
    job() {{ leg "$1" ""; }}
    if both t job; then echo both-ok; else echo both-failed; fi
    """
    r = subprocess.run(["bash", "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "both-failed"
    assert (tmp_path / "eqvafford.done").is_file()  # the other job ran to its end first
    assert (tmp_path / "runs/.trained_eqvafford").is_file()
    assert not (tmp_path / "runs/.trained_where2act").exists()  # a failed leg is not marked done
