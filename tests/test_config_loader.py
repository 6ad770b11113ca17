"""eqv_planner.config.load_config, the one typed loader: layers merged as Drake's defaults=, nested
checks run once on the merged values (with the nested field's full name), unknown keys named by
their dotted path, removed fields at their neutral value noted and otherwise refused."""

from dataclasses import dataclass, field
from typing import List, Optional

import pytest

from eqv_planner.config import Removed, load_config


@dataclass
class Inner:
    rate: float = 1.0
    names: List[str] = field(default_factory=lambda: ["a"])

    def __post_init__(self) -> None:
        if not self.rate > 0:
            raise ValueError(f"inner.rate={self.rate!r}: must be > 0")


@dataclass
class Outer:
    seed: int = 0
    inner: Inner = field(default_factory=Inner)
    extra: Optional[Inner] = None


@dataclass
class Top:
    outer: Outer = field(default_factory=Outer)


def test_the_file_then_the_overrides_are_merged_over_the_defaults(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("seed: 3\ninner: {rate: 2.5, names: [x, y]}\n")
    config = load_config(schema=Outer, path=path, overrides={"inner": {"rate": 4.0}})
    # Mappings update field by field, values and sequences replace: the file's names stay.
    assert (config.seed, config.inner.rate, config.inner.names, config.extra) == (3, 4.0, ["x", "y"], None)
    assert load_config(schema=Outer, overrides={"seed": 7}) == Outer(seed=7)


def test_nested_checks_run_on_the_merged_values_and_name_the_nested_field(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("inner: {rate: 2.0}\n")
    # The file's value passes; the override's does not, and the message names it from the top.
    with pytest.raises(ValueError, match=r"^inner.rate=-1.0: must be > 0$"):
        load_config(schema=Outer, path=path, overrides={"inner": {"rate": -1.0}})
    # Deeper down, the config's own name is qualified with the fields above it.
    path.write_text("outer: {inner: {rate: 0.0}}\n")
    with pytest.raises(ValueError, match=r"^outer.inner.rate=0.0: must be > 0$"):
        load_config(schema=Top, path=path)
    config = load_config(schema=Top, path=path, overrides={"outer": {"inner": {"rate": 1.5}}})
    assert config.outer.inner.rate == 1.5  # checked on the merged value, not the file's
    assert load_config(schema=Outer, overrides={"extra": {"rate": 2.0}}).extra == Inner(rate=2.0)


def test_unknown_keys_are_named_by_their_dotted_path_with_the_allowed_keys(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("inner: {rte: 2.0}\n")
    with pytest.raises(ValueError, match=r"^run.inner.rte: unknown field; allowed \['names', 'rate'\]$"):
        load_config(schema=Outer, path=path, prefix="run.")
    with pytest.raises(ValueError, match=r"^sed: unknown field; allowed \['extra', 'inner', 'seed'\]$"):
        load_config(schema=Outer, overrides={"sed": 1})


@pytest.mark.parametrize("text, message", [
    ("[1, 2]\n", "expected a mapping of Outer fields, got list"),
    ("seed: [\n", "not valid YAML"),
    ("seed: 1.5\n", "seed"),
])
def test_bad_files_are_value_errors(tmp_path, text, message):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message.replace("[", r"\[")):
        load_config(schema=Outer, path=path)
    with pytest.raises(ValueError, match="no such file"):
        load_config(schema=Outer, path=tmp_path / "missing.yaml")


def test_a_removed_field_is_noted_at_its_neutral_value_and_refused_otherwise(tmp_path, capsys):
    removed = {"old_knob": Removed(neutral=0, why="tried, not adopted")}
    path = tmp_path / "c.yaml"
    path.write_text("seed: 2\nold_knob: 0\n")
    assert load_config(schema=Outer, path=path, removed=removed, prefix="run.") == Outer(seed=2)
    assert "note: run.old_knob=0: this option was removed (tried, not adopted)" in capsys.readouterr().err
    for value in ("3", "false"):  # YAML's false is no count
        path.write_text(f"old_knob: {value}\n")
        with pytest.raises(ValueError, match=r"run.old_knob=.*: this option was removed \(tried, not adopted\); "
                                             "remove it from the config"):
            load_config(schema=Outer, path=path, removed=removed, prefix="run.")
