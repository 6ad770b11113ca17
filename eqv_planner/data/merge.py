"""`eqv-planner dataset merge SRC DST`: append SRC's runs to DST as new runs.

For data collected in several places (machines, sessions, an extra run for one primitive) that
one training should read. Shards are copied byte for byte (their checksums stay valid; the
`unit_json` inside a shard keeps its source run number); each new run's entry in dataset.json
records where it came from. Safe to re-run: a run already merged is completed, never
duplicated, so a merge killed half-way is finished by running it again (and a source run that
grew since gets only its new units).
"""

import hashlib
import json
import os
import time
from dataclasses import dataclass, replace
from pathlib import Path

from eqv_planner.jsonio import write_bytes_atomic

from .storage import FORMAT, read_index


@dataclass
class MergeSummary:
    src: str
    dst: str
    runs: list  # [(source run, destination run)]
    units_copied: int
    units_present: int  # already in DST from an earlier (possibly killed) merge
    interactions: int  # in the copied units


def _read_meta(root: Path, *, role: str) -> dict | None:
    path = root / "dataset.json"
    if not path.is_file():
        return None
    meta = json.loads(path.read_text())
    if meta.get("format") != FORMAT:
        raise ValueError(f"{role}={root}: format {meta.get('format')!r}; this code merges format {FORMAT}")
    return meta


def merge(*, src: str | Path, dst: str | Path) -> MergeSummary:
    """Append every run of dataset `src` to dataset `dst` (created when missing)."""
    src, dst = Path(src), Path(dst)
    src_meta = _read_meta(src, role="src")
    if src_meta is None:
        raise ValueError(f"src={src}: not a dataset (no dataset.json)")
    if dst.exists() and src.resolve() == dst.resolve():
        raise ValueError(f"dst={dst}: is src itself; merge into another dataset directory")
    dst_meta = _read_meta(dst, role="dst") or {"format": FORMAT, "runs": []}
    dst.mkdir(parents=True, exist_ok=True)
    src_entries = read_index(src / "index.jsonl")
    dst_index = dst / "index.jsonl"
    present = {e.key for e in read_index(dst_index, repair=True)}
    pairs, copied, already, n_int = [], 0, 0, 0
    for run in src_meta["runs"]:
        entries = sorted((e for e in src_entries if e.run == run["run"]), key=lambda e: e.unit)
        # A source run is known by where it lies and when it started: merging it again (after a
        # kill, or after it grew) copies only the units DST lacks.
        origin = {"dataset": str(src.resolve()), "run": run["run"], "started": run.get("started", "")}
        target = next((r for r in dst_meta["runs"] if r.get("merged_from") == origin), None)
        if target is None:
            target = {**{k: v for k, v in run.items() if k != "merged_from"}, "run": len(dst_meta["runs"]),
                      "merged_from": origin, "merged": time.strftime("%Y-%m-%dT%H:%M:%S")}
            dst_meta["runs"].append(target)
            write_bytes_atomic(dst / "dataset.json", json.dumps(dst_meta, indent=1).encode())
        new_run = target["run"]
        pairs.append((run["run"], new_run))
        (dst / "shards" / f"r{new_run:03d}").mkdir(parents=True, exist_ok=True)
        with open(dst_index, "a") as index:
            for e in entries:
                if (new_run, e.unit) in present:
                    already += 1
                    continue
                rel = ""
                if e.file:
                    data = (src / e.file).read_bytes()
                    if hashlib.sha256(data).hexdigest() != e.sha256:
                        raise ValueError(f"src={src}: shard {e.file} does not match its checksum; not merged")
                    rel = f"shards/r{new_run:03d}/{Path(e.file).name}"
                    write_bytes_atomic(dst / rel, data)
                index.write(json.dumps(replace(e, run=new_run, file=rel).__dict__) + "\n")
                index.flush()
                os.fsync(index.fileno())
                copied += 1
                n_int += e.n
    with open(dst / "collect.log", "a") as log:
        log.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S')} merge from {src}: runs {pairs} (source, here), "
                  f"{copied} units copied ({n_int} interactions), {already} already here\n")
    return MergeSummary(src=str(src), dst=str(dst), runs=pairs, units_copied=copied, units_present=already,
                        interactions=n_int)
