"""Shared by the part-kind tests: the shipped checkpoints and a tiny training recipe (the
fixtures that train on them are in conftest.py)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "models/eqvafford_pushpull_z/checkpoint.pt"
SHIPPED_HEAD = ROOT / "models/eqvafford_pushpull_z_part_kind/checkpoint.pt"
# The part-kind head the shipped head's handle stage started from (configs/train_eqvafford_part_kind_handle.yaml).
KIND_HEAD_SHA256 = "113ff7ba3bf1e785e8f542b99f7a79c09424ffdb03d47021e06ea1856774a06f"
TINY = dict(batch_size=16, clouds_per_batch=2, n_points=256, val_every=5, val_batches=1, proposals=4)
