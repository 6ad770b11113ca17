"""Checkpoints: the model's kind, config and weights, a format version, loaded with
`torch.load(weights_only=True)` (no pickled code runs)."""

import os
import tempfile
from pathlib import Path

import torch

from .baseline import Where2Act, Where2ActConfig
from .eqvafford import EqvAfford, EqvAffordConfig

FORMAT = 1
MODELS = {"eqvafford": (EqvAfford, EqvAffordConfig), "where2act": (Where2Act, Where2ActConfig)}


def build_model(*, kind: str, config: dict | None = None):
    if kind not in MODELS:
        raise ValueError(f"model kind={kind!r}: allowed {list(MODELS)}")
    cls, cfg_cls = MODELS[kind]
    return cls(cfg_cls.from_dict(config) if config else cfg_cls())


def save_checkpoint(*, path: str | Path, model, meta: dict | None = None) -> None:
    """Atomic: a temp file in the same folder, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {"format": FORMAT, "kind": model.kind, "config": model.config.to_dict(),
               "state_dict": model.state_dict(), "meta": meta or {}}
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        torch.save(payload, tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load_checkpoint(*, path: str | Path):
    """-> (model in eval mode, meta). Clear ValueErrors for missing, corrupt, truncated or
    mismatched files."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"checkpoint {path}: no such file")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # zip/pickle errors of every kind mean the same to a user
        raise ValueError(f"checkpoint {path}: cannot be read (truncated or corrupt?): {type(err).__name__}: {err}") from None
    if not isinstance(payload, dict) or "format" not in payload:
        raise ValueError(f"checkpoint {path}: not an eqv_planner checkpoint (no format field)")
    if payload["format"] != FORMAT:
        raise ValueError(f"checkpoint {path}: format {payload['format']!r}; this code reads format {FORMAT}")
    for key in ("kind", "config", "state_dict"):
        if key not in payload:
            raise ValueError(f"checkpoint {path}: missing {key!r}")
    try:
        model = build_model(kind=payload["kind"], config=payload["config"])
    except (TypeError, ValueError) as err:
        raise ValueError(f"checkpoint {path}: its config does not build a {payload['kind']!r} model: {err}") from None
    try:
        model.load_state_dict(payload["state_dict"], strict=True)
    except RuntimeError as err:
        raise ValueError(f"checkpoint {path}: weights do not match its config: {str(err).splitlines()[0]}") from None
    model.eval()
    return model, payload.get("meta", {})
