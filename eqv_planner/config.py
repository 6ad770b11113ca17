"""Reading config dataclasses from YAML: the one typed loader of scenarios, collection and training.

`load_config` reads a file with Drake's `yaml_load_typed` (so values take their fields' types),
merges overrides such as command-line flags over it the way Drake's `defaults=` does, names any
unknown key by its dotted path with the keys allowed there, and runs every nested config's own
`__post_init__` check once on the merged values.

Fields of a config that have been removed are named in a `removed` table: a file that still sets
one at its neutral value (where it did nothing) loads with a one-line note; any other value is
refused, since the file asks for behaviour the code no longer has.
"""

import dataclasses
import sys
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping


@dataclass(frozen=True)
class Removed:
    """A config field that no longer exists: `neutral` is the value at which it changed nothing,
    `why` says where its story is told (e.g. "tried, not adopted: docs/FINDINGS.md")."""

    neutral: object
    why: str


def drop_removed(raw: dict, *, removed: Mapping[str, Removed], prefix: str) -> dict:
    """`raw` (a config's mapping as read from a file) without the `removed` fields: each one at its
    neutral value is dropped with a note on stderr, any other value raises ValueError naming it."""
    kept = dict(raw)
    for name, gone in removed.items():
        if name not in kept:
            continue
        value = kept.pop(name)
        # bool is an int to Python, but `false` is not the neutral count 0 a file would have held.
        neutral = value == gone.neutral and type(value) is not bool
        if not neutral:
            raise ValueError(f"{prefix}{name}={value!r}: this option was removed ({gone.why}); remove it from "
                             "the config")
        print(f"note: {prefix}{name}={value!r}: this option was removed ({gone.why}); ignored at its neutral "
              "value", file=sys.stderr)
    return kept


def load_config(*, schema: type, path: str | Path | None = None, child_name: str | None = None,
                overrides: Mapping | None = None, prefix: str = "", removed: Mapping[str, Removed] | None = None):
    """A `schema` dataclass: its defaults, the YAML mapping in `path` (or its `child_name` entry)
    merged over them, then `overrides` (field -> value, nested mappings for nested configs) merged
    over that, each layer by Drake's `yaml_load_typed(defaults=...)` (mappings update, sequences
    and values replace). Then every nested config's `__post_init__` runs once, bottom up: the
    typed loader sets fields on default-built objects, which skips their checks.

    Raises ValueError for bad input (the caller names the file): a missing file, a key the schema does not have (named by its dotted path
    under `prefix`, with the allowed keys), a value of the wrong type, or a config's own check.
    """
    import yaml
    from pydrake.common.yaml import yaml_load, yaml_load_typed

    layers = []
    if path is not None:
        if not Path(path).is_file():
            raise ValueError("no such file")
        try:
            raw = yaml_load(filename=str(path))
        except yaml.YAMLError as err:
            raise ValueError(f"not valid YAML: {err}") from None
        raw = raw.get(child_name) if child_name is not None and isinstance(raw, dict) else raw
        if raw is not None and not isinstance(raw, dict):
            raise ValueError(f"expected a mapping of {schema.__name__} fields, got {type(raw).__name__}")
        layers.append(drop_removed(raw or {}, removed=removed or {}, prefix=prefix))
    layers.append(dict(overrides or {}))
    config = schema()
    for layer in layers:
        _check_keys(layer, schema, prefix)
        if layer:
            try:
                config = yaml_load_typed(schema=schema, data=_dumped(layer), defaults=config)
            except (RuntimeError, TypeError) as err:  # Drake's type errors name the field and value
                raise ValueError(str(err)) from None
    return rechecked(config)


def _dumped(layer: dict) -> str:
    """`layer` (as Drake's yaml_load reads a file) as YAML text again: keys in their order (a
    mapping's order can matter downstream, e.g. an object's params), Drake's `_tag` items as tags."""
    import yaml

    class Dumper(yaml.SafeDumper):
        pass

    def mapping(dumper, data):
        if "_tag" in data:
            return dumper.represent_mapping(data["_tag"], {k: v for k, v in data.items() if k != "_tag"})
        return dumper.represent_dict(data)

    Dumper.add_representer(dict, mapping)
    return yaml.dump(layer, Dumper=Dumper, sort_keys=False)


def _check_keys(raw, schema, where: str) -> None:
    """ValueError for the first key of `raw` that `schema` has no field for, at any depth of
    nested configs; types other than dataclasses (Drake's schema types) check their own keys."""
    schema = _dataclass_in(schema)
    if schema is None or not isinstance(raw, Mapping):
        return
    hints = typing.get_type_hints(schema)
    names = sorted(f.name for f in dataclasses.fields(schema))
    for key, value in raw.items():
        if key not in hints:
            raise ValueError(f"{where}{key}: unknown field; allowed {names}")
        _check_keys(value, hints[key], f"{where}{key}.")


def _dataclass_in(schema):
    """The dataclass `schema` is, or holds as Optional[...]; None otherwise."""
    if typing.get_origin(schema) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(schema) if a is not type(None)]
        schema = args[0] if len(args) == 1 else None
    return schema if isinstance(schema, type) and dataclasses.is_dataclass(schema) else None


def rechecked(config, path: tuple[str, ...] = ()):
    """`config` rebuilt bottom up, so that each nested dataclass's `__post_init__` runs on the
    values it holds (lists and mappings of configs included). A config names its fields from its
    own name (`kind_prior.power=...`); nested deeper (at `path`, e.g. task.kind_prior) the message
    is qualified with the fields above it (`task.kind_prior.power=...`)."""
    if isinstance(config, list):
        return [rechecked(v, path) for v in config]
    if isinstance(config, dict):
        return {k: rechecked(v, path) for k, v in config.items()}
    if not (dataclasses.is_dataclass(config) and not isinstance(config, type)):
        return config
    fields = {f.name: rechecked(getattr(config, f.name), path + (f.name,))
              for f in dataclasses.fields(config) if f.init}
    try:
        return dataclasses.replace(config, **fields)
    except ValueError as err:
        message = str(err)
        if len(path) > 1 and message.startswith((f"{path[-1]}.", f"{path[-1]}=")):
            raise ValueError(".".join(path[:-1]) + "." + message) from None
        raise
