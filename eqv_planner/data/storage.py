"""Dataset storage: one shard file per unit (observation + its K interactions), an append-only
index, atomic writes. Format (version 1):

    PATH/dataset.json           {"format": 1, "runs": [{"run", "kind", "config", "started"}]}
    PATH/index.jsonl            one line per stored unit: run, unit, file, sha256, n, labels
                                ('p'/'n'/'x' per trial), primitives (PRIMITIVES index digits),
                                kinds (target part kind per trial: f/d/r, '-' none), family,
                                seed, setting, split, status
    PATH/shards/rRRR/uUUUUUUU.npz   "obs/<field>" Observation.to_arrays(), "int/<field>"
                                records.FIELDS, "unit_json" (task, run, status)
    PATH/collect.log            what each run did

A shard is written to a temp file, fsynced and renamed; then its index line is appended and
fsynced. A crash leaves at worst a shard without an index line (re-collected on resume: units
are deterministic) or a torn last index line (ignored and truncated on resume). Units whose
observation failed get an index line with status != "ok" and no file.
"""

import hashlib
import io
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eqv_planner.jsonio import write_bytes_atomic
from eqv_planner.locking import LOCK_NAME, DirectoryLock
from eqv_planner.perception.observation import Observation

from . import records as rec

FORMAT = 1
# A trial's target part kind as the index's `kinds` holds it, one letter per trial ("-": no part).
KIND_CHARS = {"fixed": "f", "door": "d", "drawer": "r"}
NO_PART_CHAR = "-"


def shard_bytes(*, observation: Observation, arrays: dict, unit_meta: dict) -> bytes:
    buf = io.BytesIO()
    payload = {f"obs/{k}": v for k, v in observation.to_arrays().items()}
    payload.update({f"int/{k}": v for k, v in arrays.items()})
    payload["unit_json"] = np.array(json.dumps(unit_meta, sort_keys=True))
    np.savez(buf, **payload)
    return buf.getvalue()


@dataclass(frozen=True)
class UnitEntry:
    """One index line."""

    run: int
    unit: int
    file: str  # relative to the dataset root; "" when status != "ok"
    sha256: str
    n: int
    labels: str
    primitives: str
    kinds: str
    family: str
    seed: int
    setting: str
    split: str
    status: str

    @property
    def key(self) -> tuple[int, int]:
        return (self.run, self.unit)


def read_meta(root: Path) -> dict | None:
    """root/dataset.json, checked to be this format; None when there is none."""
    path = Path(root) / "dataset.json"
    if not path.is_file():
        return None
    meta = json.loads(path.read_text())
    if meta.get("format") != FORMAT:
        raise ValueError(f"{path}: format {meta.get('format')!r}; this code reads and writes format {FORMAT}")
    return meta


def write_meta(root: Path, meta: dict) -> None:
    write_bytes_atomic(Path(root) / "dataset.json", json.dumps(meta, indent=1).encode())


def append_entry(index_path: Path, entry: UnitEntry) -> None:
    """One index line, fsynced: after a crash the unit is either indexed or re-done."""
    with open(index_path, "a") as f:
        f.write(json.dumps(entry.__dict__) + "\n")
        f.flush()
        os.fsync(f.fileno())


class DatasetWriter:
    """Appends units of one run to a dataset directory, holding its lock (locking.DirectoryLock)
    from construction to `close()`: a second writer of the same directory is refused before it
    reads the dataset's state. Use it as a context manager."""

    def __init__(self, *, root: str | Path, kind: str, config: dict, resume: bool) -> None:
        self.root = Path(root)
        created = not self.root.exists()
        self.lock = DirectoryLock(self.root, what="dataset").acquire()
        try:
            self._open(kind=kind, config=config, resume=resume)
        except BaseException:
            self.lock.release()
            if created and [p.name for p in self.root.iterdir()] == [LOCK_NAME]:  # leave no empty dataset behind
                self.lock.path.unlink()
                self.root.rmdir()
            raise
        if self.lock.previous:
            self.log(f"took over the lock of pid {self.lock.previous.get('pid')} on {self.lock.previous.get('host')}, "
                     "which ended without releasing it")

    def close(self) -> None:
        self.lock.release()

    def __enter__(self) -> "DatasetWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _open(self, *, kind: str, config: dict, resume: bool) -> None:
        meta = read_meta(self.root)
        if meta is None:
            if resume:
                raise ValueError(f"--resume: {self.root} holds no dataset (no dataset.json)")
            meta = {"format": FORMAT, "runs": []}
        runs = meta["runs"]
        if resume:
            if not runs:
                raise ValueError(f"--resume: {self.root} has no run to resume")
            last = runs[-1]
            if last["config"] != config or last["kind"] != kind:
                raise ValueError(
                    f"--resume: the last run of {self.root} was made with another configuration; "
                    "resume with the same --config, or drop --resume to append a new run"
                )
            self.run = last["run"]
        else:
            self.run = len(runs)
            runs.append({"run": self.run, "kind": kind, "config": config, "started": time.strftime("%Y-%m-%dT%H:%M:%S")})
        (self.root / "shards" / f"r{self.run:03d}").mkdir(parents=True, exist_ok=True)
        write_meta(self.root, meta)
        self.index_path = self.root / "index.jsonl"
        self.entries = read_index(self.index_path, repair=True)
        self.log_path = self.root / "collect.log"

    def done_units(self) -> set[int]:
        """Units of this run already stored (units lost to crashed workers are tried again)."""
        return {e.unit for e in self.entries if e.run == self.run and e.status not in ("worker_crashed", "timeout")}

    def log(self, message: str) -> None:
        with open(self.log_path, "a") as f:
            f.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S')} run {self.run}: {message}\n")

    def write_unit(self, *, task, split: str, observation: Observation | None, records: list[dict],
                   status: str, part_kinds: str = "") -> UnitEntry:
        """Store one unit (or, when its observation failed, just its index line)."""
        rel, digest, arrays = "", "", None
        if status == "ok":
            arrays = rec.stack(records)
            rel = f"shards/r{self.run:03d}/u{task.index:07d}.npz"
            data = shard_bytes(observation=observation, arrays=arrays,
                               unit_meta={"run": self.run, "unit": task.index, "family": task.spec.family,
                                          "seed": task.spec.seed, "params": task.spec.params,
                                          "setting": task.setting, "split": split})
            write_bytes_atomic(self.root / rel, data)
            digest = hashlib.sha256(data).hexdigest()
        entry = UnitEntry(
            run=self.run, unit=task.index, file=rel, sha256=digest, n=len(records),
            labels=rec.labels_string(arrays) if arrays is not None else "",
            primitives="".join(str(int(p)) for p in arrays["primitive"]) if arrays is not None else "",
            kinds=_kinds_string(arrays, part_kinds) if arrays is not None else "",
            family=task.spec.family, seed=task.spec.seed, setting=task.setting, split=split, status=status,
        )
        append_entry(self.index_path, entry)
        self.entries.append(entry)
        return entry


def _kinds_string(arrays: dict, part_kinds: str) -> str:
    """part_kinds: one char per part id of the object ('f', 'd', 'r')."""
    return "".join(NO_PART_CHAR if t < 0 else part_kinds[t] for t in arrays["target_part"])


def read_index(path: Path, *, repair: bool = False) -> list[UnitEntry]:
    """Index entries; a torn last line (crash mid-append) is dropped (and cut off if repair)."""
    if not path.exists():
        return []
    lines = path.read_bytes().split(b"\n")
    entries, good_bytes = [], 0
    for k, line in enumerate(lines):
        if not line.strip():
            good_bytes += len(line) + 1
            continue
        try:
            entries.append(UnitEntry(**json.loads(line)))
        except (json.JSONDecodeError, TypeError):
            if k < len(lines) - 1 and any(l.strip() for l in lines[k + 1:]):
                raise ValueError(f"{path}: line {k + 1} is corrupt (not the last line): {line[:80]!r}")
            if repair:
                with open(path, "r+b") as f:
                    f.truncate(good_bytes)
            break
        good_bytes += len(line) + 1
    # A unit re-collected after a crash appears once per write: the last one wins.
    latest = {e.key: e for e in entries}
    return list(latest.values())
