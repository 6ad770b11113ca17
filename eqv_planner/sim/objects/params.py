"""Parameter schemas and the seeded sampler that resolves them against user overrides.

Every random choice of a family goes through `Draw`, which consumes exactly one uniform number per
draw whether or not the value is overridden: an override does not shift the draws after it, so
the other sampled values of the seed stay as they were, unless the override changes what is
drawn next (e.g. a row count changes how many row heights follow).
Only `Generator.random()` is used (no `choice`/`integers`), since its bit stream is the part of
numpy's Generator API least likely to change between numpy versions.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np


@dataclass(frozen=True)
class Choice:
    """A parameter taking one of `options`; `weights` (same length) set the sampling odds.

    An option with weight 0 is allowed as an override but never sampled.
    """

    options: tuple
    doc: str
    weights: tuple | None = None

    def allowed(self) -> str:
        return f"one of {list(self.options)}"

    def check(self, value) -> bool:
        return any(_same_kind(value, o) and value == o for o in self.options)


@dataclass(frozen=True)
class Range:
    """A number in [lo, hi]; sampled uniformly in `sample` (default [lo, hi]).

    integer: only whole numbers (ints) are valid. fixed: not sampled; the value is `fixed` unless
    overridden (for physical constants that should not vary from seed to seed).
    """

    lo: float
    hi: float
    doc: str
    integer: bool = False
    sample: tuple[float, float] | None = None
    fixed: float | None = None

    def allowed(self) -> str:
        kind = "an integer" if self.integer else "a number"
        return f"{kind} in [{self.lo}, {self.hi}]"

    def check(self, value) -> bool:
        if isinstance(value, bool) or not isinstance(value, Real):
            return False
        if self.integer and not isinstance(value, Integral):
            return False
        return math.isfinite(float(value)) and self.lo <= value <= self.hi


ParamDef = Choice | Range


def _same_kind(value, option) -> bool:
    # bool is an int in Python: never let True stand for 1, or 1 for True.
    if isinstance(option, bool) or isinstance(value, bool):
        return isinstance(option, bool) and isinstance(value, bool)
    if isinstance(option, Integral):
        return isinstance(value, Integral)
    return isinstance(value, type(option))


def validate_overrides(*, family: str, schema: dict[str, ParamDef], params: dict) -> None:
    """Raise ValueError for an unknown name or a value outside what the schema allows."""
    for name, value in params.items():
        if name not in schema:
            raise ValueError(
                f"{family}: unknown parameter {name!r}; valid parameters are {sorted(schema)}"
            )
        if not schema[name].check(value):
            raise ValueError(f"{family}: parameter {name}={value!r} is invalid; "
                             f"allowed: {schema[name].allowed()}")


def family_rng(*, family: str, seed: int) -> np.random.Generator:
    """A stream per (family, seed): crc32 is stable across runs, unlike Python's str hash."""
    if isinstance(seed, bool) or not isinstance(seed, Integral) or seed < 0:
        raise ValueError(f"seed={seed!r} is invalid; allowed: a non-negative integer")
    return np.random.default_rng([int(seed), zlib.crc32(family.encode())])


class Draw:
    """Resolves named parameters (override or seeded sample) and records them in `resolved`."""

    def __init__(self, *, family: str, schema: dict[str, ParamDef], overrides: dict,
                 rng: np.random.Generator):
        self.family = family
        self.schema = schema
        self.overrides = overrides
        self.rng = rng
        self.resolved: dict = {}

    def u(self) -> float:
        """An anonymous uniform number in [0, 1) for internal detail that is not a parameter."""
        return float(self.rng.random())

    def uniform(self, lo: float, hi: float, *, digits: int = 4) -> float:
        return round(lo + (hi - lo) * self.u(), digits)

    def __call__(self, name: str, *, lo: float | None = None, hi: float | None = None,
                 sample_lo: float | None = None, sample_hi: float | None = None,
                 options: tuple | None = None,
                 weights: tuple | None = None, digits: int = 4, why: str = ""):
        """The value of parameter `name`.

        lo/hi (Range) or options (Choice) narrow the allowed domain where other parameters
        constrain it (e.g. the width that a number of columns needs); an override outside it
        raises with `why` (the constraint) in the message. sample_lo/_hi and weights only shape
        sampling (e.g. realistic rather than merely possible column widths).
        """
        d = self.schema[name]
        if isinstance(d, Range) and d.fixed is not None:
            value = self.overrides.get(name, d.fixed)
        elif isinstance(d, Choice):
            value = self._choice(name, d, options, weights, self.u(), why)
        else:
            value = self._range(name, d, lo, hi, (sample_lo, sample_hi), self.u(), digits, why)
        self.resolved[name] = value
        return value

    def optional(self, name: str, **narrow):
        """The override of `name`, or None (then nothing is recorded), consuming one uniform
        either way: for parameters whose default is not one value (e.g. a count drawn
        separately for each column)."""
        if name not in self.overrides:
            self.u()
            return None
        return self(name, **narrow)

    def _choice(self, name, d: Choice, options, weights, u, why):
        opts = tuple(options) if options is not None else d.options
        if weights is None:
            weights = tuple(d.weights[d.options.index(o)] if d.weights else 1.0 for o in opts)
        if sum(weights) <= 0:
            weights = (1.0,) * len(opts)
        if name not in self.overrides:
            return opts[_weighted_index(u, weights)]
        value = self.overrides[name]
        if not Choice(opts, d.doc).check(value):
            raise ValueError(
                f"{self.family}: parameter {name}={value!r} is not possible here{_why(why)}; "
                f"allowed for this object: {list(opts)}")
        return value

    def _range(self, name, d: Range, lo, hi, prefer, u, digits, why):
        alo = d.lo if lo is None else max(d.lo, lo)
        ahi = d.hi if hi is None else min(d.hi, hi)
        if d.integer:
            alo, ahi = math.ceil(alo - 1e-9), math.floor(ahi + 1e-9)
        if name in self.overrides:
            value = self.overrides[name]
            if not alo - 1e-12 <= value <= ahi + 1e-12:
                raise ValueError(
                    f"{self.family}: parameter {name}={value!r} is not possible here{_why(why)}; "
                    f"allowed for this object: [{alo}, {ahi}]")
            return int(value) if d.integer else float(value)
        slo, shi = d.sample or (d.lo, d.hi)
        slo = max(slo, alo, alo if prefer[0] is None else prefer[0])
        shi = min(shi, ahi, ahi if prefer[1] is None else prefer[1])
        if slo > shi:  # the narrowed domain misses the sampling range: take its nearest point
            slo = shi = min(max(slo, alo), ahi)
        if d.integer:
            return min(int(math.floor(slo + (shi - slo + 1) * u)), int(shi))
        # Rounding must not step outside the allowed domain (the value must pass as an override).
        return min(max(round(slo + (shi - slo) * u, digits), alo), ahi)


def _why(why: str) -> str:
    return f" ({why})" if why else ""


def _weighted_index(u: float, weights) -> int:
    total = float(sum(weights))
    acc = 0.0
    for i, w in enumerate(weights):
        acc += w / total
        if u < acc and w > 0:
            return i
    return max(i for i, w in enumerate(weights) if w > 0)
