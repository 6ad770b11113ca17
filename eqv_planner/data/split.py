"""The benchmark: train / held-out categories, train / test shapes, and the z and so3 settings.

In the spirit of Where2Act (10 train / 5 test categories, 586 train / 187 test shapes of train
categories, 199 shapes of test categories), on our procedural families. The split is a
versioned JSON file in the repo (`splits/`), regenerated bit-for-bit by `make_split`.
"""

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from eqv_planner.assets import splits_dir
from eqv_planner.sim.objects import ObjectSpec
from eqv_planner.sim.sampling import random_rotation

SPLIT_VERSION = 1
TRAIN_CATEGORIES = ("storage_cabinet", "drawer_chest", "wardrobe", "refrigerator", "microwave", "oven")
TEST_CATEGORIES = ("table_with_drawers", "safe", "washing_machine", "dishwasher")
SPLITS = ("train", "test_shapes", "test_cats")  # train-cat train shapes, train-cat test shapes, test cats
SETTINGS = ("z", "so3")
SPLIT_DIR = splits_dir()


def split_path(version: int = SPLIT_VERSION) -> Path:
    return SPLIT_DIR / f"benchmark_v{version}.json"


def make_split(*, train_shapes: int = 100, test_shapes: int = 30, test_cat_shapes: int = 50) -> dict:
    """Deterministic split: per train category seeds 0..train+test-1, shuffled by a fixed
    generator and cut in two; per test category seeds 0..test_cat_shapes-1."""
    rng = np.random.default_rng(20261214)
    splits = {name: [] for name in SPLITS}
    for family in TRAIN_CATEGORIES:
        seeds = rng.permutation(train_shapes + test_shapes)
        splits["train"] += [{"family": family, "seed": int(s)} for s in sorted(seeds[:train_shapes])]
        splits["test_shapes"] += [{"family": family, "seed": int(s)} for s in sorted(seeds[train_shapes:])]
    for family in TEST_CATEGORIES:
        splits["test_cats"] += [{"family": family, "seed": s} for s in range(test_cat_shapes)]
    return {
        "version": SPLIT_VERSION,
        "train_categories": list(TRAIN_CATEGORIES),
        "test_categories": list(TEST_CATEGORIES),
        "splits": splits,
    }


def split_text(data: dict) -> str:
    """The split as JSON with one shape per line (readable diffs when a version changes)."""
    lines = ["{", f'  "version": {data["version"]},']
    lines.append(f'  "train_categories": {json.dumps(data["train_categories"])},')
    lines.append(f'  "test_categories": {json.dumps(data["test_categories"])},')
    lines.append('  "splits": {')
    names = list(data["splits"])
    for k, name in enumerate(names):
        entries = [f"    {json.dumps(e)}" for e in data["splits"][name]]
        lines.append(f'   "{name}": [')
        lines.append(",\n".join(entries))
        lines.append("   ]" + ("," if k < len(names) - 1 else ""))
    lines += ["  }", "}"]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Split:
    version: int
    splits: dict  # name -> list of ObjectSpec

    def specs(self, name: str) -> list[ObjectSpec]:
        if name not in self.splits:
            raise ValueError(f"split={name!r}: allowed {list(self.splits)}")
        return self.splits[name]

    def spec(self, name: str, index: int) -> ObjectSpec:
        specs = self.specs(name)
        if not 0 <= index < len(specs):
            raise ValueError(f"index={index}: split {name!r} has {len(specs)} shapes (0..{len(specs) - 1})")
        return specs[index]

    def counts(self) -> dict[str, dict[str, int]]:
        """split -> family -> number of shapes."""
        out = {}
        for name, specs in self.splits.items():
            per = {}
            for s in specs:
                per[s.family] = per.get(s.family, 0) + 1
            out[name] = per
        return out


def load_split(*, path: str | Path | None = None) -> Split:
    path = Path(path) if path else split_path()
    if not path.is_file():
        raise ValueError(f"split file {str(path)!r} does not exist")
    data = json.loads(path.read_text())
    if data.get("version") != SPLIT_VERSION:
        raise ValueError(f"{path}: split version {data.get('version')!r}; this code reads version {SPLIT_VERSION}")
    return Split(
        version=data["version"],
        splits={k: [ObjectSpec(family=e["family"], seed=e["seed"]) for e in v] for k, v in data["splits"].items()},
    )


@dataclass
class PoseConfig:
    """Object placement: yaw (z) or uniform rotation (so3), plus a random translation."""

    translation_range: float = 1.0  # [m] each coordinate uniform in [-r, r]

    def __post_init__(self) -> None:
        if not (np.isfinite(self.translation_range) and 0.0 <= self.translation_range <= 100.0):
            raise ValueError(f"pose.translation_range={self.translation_range!r}: must be in [0, 100] m")


def sample_object_pose(*, setting: str, rng: np.random.Generator, config: PoseConfig | None = None) -> RigidTransform:
    """X_WO for the `z` setting (rotation about world z only) or `so3` (uniform in SO(3))."""
    config = config or PoseConfig()
    if setting == "z":
        R = RotationMatrix.MakeZRotation(rng.uniform(-np.pi, np.pi))
    elif setting == "so3":
        R = RotationMatrix(random_rotation(rng))
    else:
        raise ValueError(f"setting={setting!r}: allowed {list(SETTINGS)}")
    return RigidTransform(R, rng.uniform(-config.translation_range, config.translation_range, 3))
