"""After the adoption: the `evaluate` command line that gives the pull tasks of each clearance
cell in models/eval again, with the grasp check, read from the cell's own settings. Usage:
cells.py OUT_DIR > commands.txt (one line per cell; run them with xargs -P 2, then merge.py)."""
import json
import shlex
import sys
from pathlib import Path

out_dir = Path(sys.argv[1])
for path in sorted(Path("models/eval").glob("*clearance*.json")):
    r = json.loads(path.read_text())
    c = r["clearance"]
    args = ["evaluate", "--checkpoint", r["checkpoint"], "--setting", r["setting"], "--split", r["split"],
            "--episodes", str(r["episodes"]), "--seed", str(r["seed"]), "--tasks", "pull door,pull drawer",
            "--clearance", "--hidden-limit", "off" if c.get("hidden_limit") is None else str(c["hidden_limit"]),
            "--grasp-margin", "0", "--out", str(out_dir / path.name)]
    if c.get("hidden_limit") is not None:
        args += ["--hidden-tolerance", str(c["hidden_tolerance"])]
    if r.get("kind_prior") is not None:
        args += ["--kind-prior", str(r["kind_prior"]), "--kind-prior-min-points", str(r["kind_prior_min_points"]),
                 "--handle-prior", str(r["handle_prior"])]
    print(".venv/bin/eqv-planner " + " ".join(shlex.quote(a) for a in args))
