"""Reading config dataclasses from YAML: the one typed loader of scenarios, collection and training.

Fields of a config that have been removed are named in a `removed` table: a file that still sets
one at its neutral value (where it did nothing) loads with a one-line note; any other value is
refused, since the file asks for behaviour the code no longer has.
"""

import sys
from dataclasses import dataclass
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
