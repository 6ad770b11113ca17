"""One resolver for the files shipped under models/ (works from a checkout and an installed wheel)."""

from __future__ import annotations

from pathlib import Path

_REPO = Path(__file__).resolve().parent.parent
_REPO_MODELS = _REPO / "models"


def models_dir() -> Path:
    """The models/ folder: gripper SDFormat, released checkpoints."""
    if not _REPO_MODELS.is_dir():
        raise FileNotFoundError(
            f"models/ not found at {_REPO_MODELS}; install eqv_planner from a checkout (pip install -e .)"
        )
    return _REPO_MODELS


def gripper_sdf_path() -> Path:
    return models_dir() / "eqv_gripper" / "flying_gripper.sdf"


def splits_dir() -> Path:
    """The splits/ folder: the benchmark's shape splits."""
    return _REPO / "splits"
