"""Balanced training batches from a dataset, loading only the shards a batch needs.

A batch is M interactions over U ≤ M distinct clouds (`cloud_index` maps each interaction to
its cloud), so a model encodes each cloud once and scores many interactions on it. Negatives
are drawn preferably from the positives' own clouds. Where2Act's flipped-direction negatives
(approach z_G reversed, label 0) are an option here, never stored.
"""

from dataclasses import dataclass

import numpy as np

from eqv_planner.sim.part_geometry import handle_points
from eqv_planner.types import PRIMITIVES
from eqv_planner.validation import is_real

from .dataset import Dataset

# z_G -> -z_G with y_G kept (x_G = y_G × z_G flips too): still a rotation.
FLIP_G = np.diag([-1.0, 1.0, -1.0])


@dataclass
class InteractionBatch:
    """points, normals (U, N, 3) float32 world-frame clouds; part_id (U, N) int32 (labels, for
    evaluation only); X_WC (U, 4, 4) their camera poses; cloud_index (M,) int64; point_index (M,)
    int64 into the cloud; p_W (M, 3); R_WG (M, 3, 3); primitive (M,) int64; label (M,) float32;
    flipped (M,) bool."""

    points: np.ndarray
    normals: np.ndarray
    part_id: np.ndarray
    X_WC: np.ndarray
    cloud_index: np.ndarray
    point_index: np.ndarray
    p_W: np.ndarray
    R_WG: np.ndarray
    primitive: np.ndarray
    label: np.ndarray
    flipped: np.ndarray


def check_flip_fraction(value, *, clouds_per_batch, prefix: str = "") -> None:
    """The one check of a flipped-negative share, for the loader and for TrainConfig (`prefix`
    "train." names its fields)."""
    if not (is_real(value) and 0.0 < value <= 1.0):
        raise ValueError(f"{prefix}flip_fraction={value!r}: must be a number in (0, 1]")
    if value != 0.5 and not clouds_per_batch:
        raise ValueError(f"{prefix}flip_fraction={value!r}: applies to cloud batches ({prefix}clouds_per_batch > 0); "
                         "without them each positive gets one flipped negative")


class BalancedLoader:
    """Endless balanced batches: `next(iter(loader))`.

    positive_fraction: share of positives among the batch's interactions (default 1:1).
    primitives: restrict to these primitive names (None: all).
    flip_negatives: add each positive's flipped approach as a negative (counted as a negative).
    flip_fraction: with flip_negatives and clouds_per_batch, the share of a cloud's negative draws
    that are flipped positives (the rest are its real trials); default 0.5.
    invalid_as_negative: use invalid trials as negatives too (default: valid trials only).
    """

    def __init__(self, dataset: Dataset, *, batch_size: int = 64, positive_fraction: float = 0.5,
                 primitives: list[str] | None = None, flip_negatives: bool = False,
                 invalid_as_negative: bool = False, seed: int = 0, clouds_per_batch: int | None = None,
                 n_points: int = 0, flip_fraction: float = 0.5) -> None:
        if not 0.0 < positive_fraction < 1.0:
            raise ValueError(f"positive_fraction={positive_fraction!r}: must be in (0, 1)")
        check_flip_fraction(flip_fraction, clouds_per_batch=clouds_per_batch)
        if batch_size < 2:
            raise ValueError(f"batch_size={batch_size!r}: must be >= 2")
        allowed = set(range(len(PRIMITIVES)))
        if primitives is not None:
            bad = [p for p in primitives if p not in PRIMITIVES]
            if bad:
                raise ValueError(f"primitives={primitives}: {bad} not in {list(PRIMITIVES)}")
            allowed = {PRIMITIVES.index(p) for p in primitives}
        self.dataset, self.batch_size, self.positive_fraction = dataset, batch_size, positive_fraction
        self.clouds_per_batch, self.n_points = clouds_per_batch, n_points
        self.flip_negatives, self.flip_fraction, self.rng = flip_negatives, float(flip_fraction), np.random.default_rng(seed)
        pos, neg = [], []
        neg_labels = "nx" if invalid_as_negative else "n"
        for u, e in enumerate(dataset.entries):
            for j, (lab, prim) in enumerate(zip(e.labels, e.primitives)):
                if int(prim) in allowed:
                    if lab == "p":
                        pos.append((u, j))
                    elif lab in neg_labels:
                        neg.append((u, j))
        self.positives, self.negatives = np.array(pos, dtype=np.int64), np.array(neg, dtype=np.int64)
        if not len(self.positives) or not (len(self.negatives) or flip_negatives):
            raise ValueError(
                f"{dataset.root}: {len(self.positives)} positives and {len(self.negatives)} negatives for "
                f"primitives {primitives or 'all'}: need both to balance batches"
            )
        self._neg_by_unit: dict[int, np.ndarray] = {}
        for u, j in self.negatives:
            self._neg_by_unit.setdefault(int(u), []).append(int(j))
        self._neg_by_unit = {u: np.array(js) for u, js in self._neg_by_unit.items()}

    def __iter__(self):
        while True:
            yield self.batch()

    def batch(self) -> InteractionBatch:
        if self.clouds_per_batch:
            return self._cloud_batch()
        rng = self.rng
        n_pos = max(1, int(round(self.batch_size * self.positive_fraction)))
        n_neg = self.batch_size - n_pos
        picks = [(int(u), int(j), False) for u, j in self.positives[rng.integers(len(self.positives), size=n_pos)]]
        negatives = []
        if self.flip_negatives:
            negatives += [(u, j, True) for u, j, _ in picks[: n_neg]]
        units = list(dict.fromkeys(u for u, _, _ in picks))
        while len(negatives) < n_neg:
            u = units[int(rng.integers(len(units)))] if rng.random() < 0.5 else None
            if u is not None and u in self._neg_by_unit:
                js = self._neg_by_unit[u]
                negatives.append((u, int(js[rng.integers(len(js))]), False))
            elif len(self.negatives):
                uu, jj = self.negatives[rng.integers(len(self.negatives))]
                negatives.append((int(uu), int(jj), False))
            else:
                negatives.append(picks[int(rng.integers(len(picks)))][:2] + (True,))
        return self._assemble(picks + negatives)

    def _cloud_batch(self) -> InteractionBatch:
        """clouds_per_batch clouds that hold positives, batch_size / clouds interactions each,
        balanced within each cloud (positives with replacement; negatives from the same cloud,
        flipped positives in flip_fraction of the draws and where the cloud has none)."""
        rng = self.rng
        if not hasattr(self, "_pos_by_unit"):
            self._pos_by_unit = {}
            for u, j in self.positives:
                self._pos_by_unit.setdefault(int(u), []).append(int(j))
            self._pos_units = np.array(sorted(self._pos_by_unit))
        U = min(self.clouds_per_batch, len(self._pos_units))
        units = rng.choice(self._pos_units, size=U, replace=False)
        per = max(2, self.batch_size // U)
        n_pos = max(1, int(round(per * self.positive_fraction)))
        items = []
        for u in units:
            pos = self._pos_by_unit[int(u)]
            picks = [(int(u), pos[i], False) for i in rng.integers(len(pos), size=n_pos)]
            negs = self._neg_by_unit.get(int(u))
            for _ in range(per - n_pos):
                if negs is not None and (not self.flip_negatives or rng.random() < 1.0 - self.flip_fraction):
                    items.append((int(u), int(negs[rng.integers(len(negs))]), False))
                else:
                    items.append((int(u), pos[int(rng.integers(len(pos)))], True))
            items += picks
        return self._assemble(items)

    def _assemble(self, items: list[tuple[int, int, bool]]) -> InteractionBatch:
        units = list(dict.fromkeys(u for u, _, _ in items))
        slot = {u: k for k, u in enumerate(units)}
        loaded = [self.dataset.load(self.dataset.entries[u]) for u in units]
        M = len(items)
        point_index, p_W = np.empty(M, np.int64), np.empty((M, 3))
        R_WG, primitive = np.empty((M, 3, 3)), np.empty(M, np.int64)
        label, flipped = np.empty(M, np.float32), np.empty(M, bool)
        for m, (u, j, flip) in enumerate(items):
            inter = loaded[slot[u]].interactions
            point_index[m], p_W[m], primitive[m] = inter["point_index"][j], inter["p_W"][j], inter["primitive"][j]
            R_WG[m] = inter["R_WG"][j] @ FLIP_G if flip else inter["R_WG"][j]
            label[m] = 0.0 if flip else float(inter["success"][j])
            flipped[m] = flip
        cloud_index = np.array([slot[u] for u, _, _ in items], dtype=np.int64)
        keep = [np.arange(len(x.observation.p_W)) for x in loaded]
        if self.n_points and self.n_points < len(keep[0]):
            # Keep the batch's interaction points, fill up with random others (seeded).
            for c in range(len(loaded)):
                needed = np.unique(point_index[cloud_index == c])
                rest = np.setdiff1d(keep[c], needed)
                fill = self.rng.choice(rest, size=max(self.n_points - needed.size, 0), replace=False)
                keep[c] = np.concatenate([needed, fill])
                remap = np.full(len(loaded[c].observation.p_W), -1)
                remap[keep[c]] = np.arange(keep[c].size)
                point_index[cloud_index == c] = remap[point_index[cloud_index == c]]
        return InteractionBatch(
            points=np.stack([x.observation.p_W[k] for x, k in zip(loaded, keep)]).astype(np.float32),
            normals=np.stack([x.observation.n_W[k] for x, k in zip(loaded, keep)]).astype(np.float32),
            part_id=np.stack([x.observation.part_id[k] for x, k in zip(loaded, keep)]),
            X_WC=np.stack([x.observation.X_WC for x in loaded]), cloud_index=cloud_index,
            point_index=point_index, p_W=p_W, R_WG=R_WG, primitive=primitive, label=label, flipped=flipped,
        )


@dataclass
class CloudBatch:
    """points, normals (U, N, 3) float32; part_kind (U, N) int64 PART_KINDS codes, handle (U, N)
    bool (labels: the part-kind head's supervision; handles found on the whole cloud)."""

    points: np.ndarray
    normals: np.ndarray
    part_kind: np.ndarray
    handle: np.ndarray


class CloudLoader:
    """Endless batches of whole labelled clouds for the part-kind head: `clouds` units a batch,
    uniform over the dataset (no trials needed, and none favoured), each cut to n_points random
    points (0: all; clouds of different sizes need n_points)."""

    def __init__(self, dataset: Dataset, *, clouds: int, n_points: int, seed: int) -> None:
        if not len(dataset):
            raise ValueError(f"{dataset.root}: no units to draw clouds from")
        if not (type(clouds) is int and clouds >= 1):
            raise ValueError(f"clouds={clouds!r}: must be an integer >= 1")
        self.dataset, self.clouds, self.n_points = dataset, min(clouds, len(dataset)), n_points
        self.rng = np.random.default_rng(seed)

    def batch(self) -> CloudBatch:
        units = self.rng.choice(len(self.dataset), size=self.clouds, replace=False)
        obs = [self.dataset.load(self.dataset.entries[int(u)]).observation for u in units]
        keep = [np.sort(self.rng.choice(len(o.p_W), size=self.n_points, replace=False))
                if self.n_points and self.n_points < len(o.p_W) else np.arange(len(o.p_W)) for o in obs]
        return CloudBatch(points=np.stack([o.p_W[k] for o, k in zip(obs, keep)]).astype(np.float32),
                          normals=np.stack([o.n_W[k] for o, k in zip(obs, keep)]).astype(np.float32),
                          part_kind=np.stack([o.part_kind[k] for o, k in zip(obs, keep)]).astype(np.int64),
                          handle=np.stack([handle_points(o.p_W, o.n_W, o.part_id)[k] for o, k in zip(obs, keep)]))
