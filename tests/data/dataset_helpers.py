"""Shared by the data tests: the small collection recipe, a dataset comparison and the CLI."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from eqv_planner.data.dataset import Dataset

ROOT = Path(__file__).resolve().parents[2]
SMALL = dict(observations=4, interactions=12, seed=3)


def assert_same_data(a: Dataset, b: Dataset, *, skip_trials: set = frozenset()) -> None:
    """Every unit of a equals b's, all fields but wall_time; trials in skip_trials ((unit, j)) skipped."""
    ka, kb = {e.unit: e for e in a.entries}, {e.unit: e for e in b.entries}
    assert set(ka) == set(kb)
    for u in ka:
        ua, ub = a.load(ka[u]), b.load(kb[u])
        for name, value in ua.observation.to_arrays().items():
            np.testing.assert_array_equal(value, ub.observation.to_arrays()[name], err_msg=f"unit {u} obs {name}")
        keep = np.array([(u, j) not in skip_trials for j in range(len(ua.interactions["valid"]))])
        for name, value in ua.interactions.items():
            if name == "wall_time":
                continue
            np.testing.assert_array_equal(value[keep], ub.interactions[name][keep], err_msg=f"unit {u} {name}")


def cli(*args, env=None, timeout=600):
    return subprocess.run([sys.executable, "-m", "eqv_planner.apps.cli", *map(str, args)], cwd=ROOT,
                          env={**os.environ, **(env or {})}, capture_output=True, text=True, timeout=timeout)
