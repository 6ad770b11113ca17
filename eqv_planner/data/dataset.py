"""Reading a collected dataset: verified units, statistics, balanced batches."""

import hashlib
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from eqv_planner.perception.observation import Observation
from eqv_planner.types import PRIMITIVES

from .storage import KIND_CHARS, NO_PART_CHAR, UnitEntry, read_index, read_meta

KIND_NAMES = {**{c: kind for kind, c in KIND_CHARS.items()}, NO_PART_CHAR: "none"}


@dataclass(frozen=True)
class Unit:
    entry: UnitEntry
    observation: Observation
    interactions: dict  # records.FIELDS arrays, (K, ...)


class Dataset:
    """A dataset directory. Only the index is read up front; shards load on demand (LRU)."""

    def __init__(self, root: str | Path, *, cache_units: int = 64) -> None:
        self.root = Path(root)
        self.meta = read_meta(self.root)
        if self.meta is None:
            raise ValueError(f"{self.root} is not a dataset (no dataset.json)")
        self.entries = [e for e in read_index(self.root / "index.jsonl") if e.status == "ok"]
        self.failed = [e for e in read_index(self.root / "index.jsonl") if e.status != "ok"]
        self._cache: OrderedDict = OrderedDict()
        self._cache_units = cache_units

    def select(self, keep) -> "Dataset":
        """A view holding only the entries for which keep(entry) is true (shards shared)."""
        view = object.__new__(Dataset)
        view.__dict__.update(self.__dict__)
        view.entries = [e for e in self.entries if keep(e)]
        return view

    def __len__(self) -> int:
        return len(self.entries)

    def check(self) -> None:
        """Every indexed shard exists, matches its checksum and holds as many trials as indexed."""
        for e in self.entries:
            self.load(e, verify=True)

    def load(self, entry: UnitEntry, *, verify: bool = False) -> Unit:
        if entry.key in self._cache and not verify:
            self._cache.move_to_end(entry.key)
            return self._cache[entry.key]
        path = self.root / entry.file
        if not path.is_file():
            raise ValueError(f"{self.root}: shard {entry.file} of unit {entry.key} is missing")
        data = path.read_bytes()
        if verify and hashlib.sha256(data).hexdigest() != entry.sha256:
            raise ValueError(f"{path}: checksum mismatch (file changed or truncated)")
        import io

        with np.load(io.BytesIO(data)) as z:
            obs = Observation.from_arrays({k[4:]: z[k] for k in z.files if k.startswith("obs/")})
            inter = {k[4:]: z[k] for k in z.files if k.startswith("int/")}
        if len(inter["valid"]) != entry.n:
            raise ValueError(f"{path}: holds {len(inter['valid'])} interactions, the index says {entry.n}")
        unit = Unit(entry=entry, observation=obs, interactions=inter)
        self._cache[entry.key] = unit
        while len(self._cache) > self._cache_units:
            self._cache.popitem(last=False)
        return unit

    def stats(self) -> dict:
        """Counts of positives / negatives / invalid per primitive, part kind, family, split."""
        table = {"primitive": {}, "part_kind": {}, "family": {}, "split": {}, "setting": {}}
        total = {"positive": 0, "negative": 0, "invalid": 0}

        def bump(group, key, label):
            row = table[group].setdefault(key, {"positive": 0, "negative": 0, "invalid": 0})
            row[label] += 1

        names = {"p": "positive", "n": "negative", "x": "invalid"}
        for e in self.entries:
            for lab, prim, kind in zip(e.labels, e.primitives, e.kinds):
                label = names[lab]
                total[label] += 1
                bump("primitive", PRIMITIVES[int(prim)], label)
                bump("part_kind", KIND_NAMES[kind], label)
                bump("family", e.family, label)
                bump("split", e.split, label)
                bump("setting", e.setting, label)
        return {"units": len(self.entries), "failed_units": len(self.failed), "total": total, **table}
