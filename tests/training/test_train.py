"""Staged training and resume after a kill, on a tiny real dataset."""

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


SHIPPED = ROOT / "models" / "eqvafford_pushpull_z" / "checkpoint.pt"


