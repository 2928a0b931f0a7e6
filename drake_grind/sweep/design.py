"""What a sweep varies: ``--vary`` specifications, the grid or the samples they make, and
the check of every set against the scenario's own ``validate()``."""

from __future__ import annotations

import copy
import dataclasses as dc
import math

import numpy as np

from drake_grind.scenario_keys import coerce_value, get_value, key_type, set_value
from drake_grind.sweep.budget import SweepLimits, design_size

__all__ = ["Vary", "make_design", "validate_sets", "set_scenario", "SAMPLING_METHODS",
           "MAX_SETS"]

SAMPLING_METHODS = ("lhs", "random")
#: Largest number of sets one sweep may have (a typo in a grid should not mean 10^9 runs).
MAX_SETS = SweepLimits.max_sets


def _scalar(text: str):
    """A value from the command line: an int, a float, true/false, or else the string."""
    t = text.strip()
    if len(t) >= 2 and t[0] == t[-1] and t[0] in "'\"":
        return t[1:-1]
    low = t.lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    try:
        return int(t)
    except ValueError:
        pass
    try:
        return float(t)
    except ValueError:
        return t


@dc.dataclass
class Vary:
    """One ``--vary`` item: a key and either a range or a list of values.

    ``key=start:stop:num`` is ``num`` values from ``start`` to ``stop`` (both included),
    evenly spaced, or geometrically with a trailing ``:log``; ``key=v1,v2,...`` (or one
    value) lists them. With ``--samples`` a range is sampled in ``[start, stop]`` (its
    ``num`` is not needed) and a list by its items.

    Examples
    --------
    >>> Vary.parse("environment.k_e=1e4:4e4:4").values()
    [10000.0, 20000.0, 30000.0, 40000.0]
    >>> Vary.parse("controller.adaptation.r1=1:1000:4:log").values()
    [1.0, 10.0, 100.0, 1000.0]
    >>> Vary.parse("robot.model=ideal,delay").values()
    ['ideal', 'delay']
    """

    key: str
    items: list | None = None
    start: float | None = None
    stop: float | None = None
    num: int | None = None
    log: bool = False
    text: str = ""

    @classmethod
    def parse(cls, text: str) -> Vary:
        if "=" not in text:
            raise ValueError(f"--vary {text!r} must look like key=start:stop:num or "
                             "key=v1,v2,...")
        key, spec = (s.strip() for s in text.split("=", 1))
        if not key or not spec:
            raise ValueError(f"--vary {text!r}: empty key or values")
        if ":" in spec:
            parts = spec.split(":")
            log = parts[-1].strip().lower() == "log"
            if log:
                parts = parts[:-1]
            if len(parts) not in (2, 3):
                raise ValueError(f"--vary {text!r}: a range is start:stop:num (or "
                                 "start:stop:num:log; start:stop with --samples)")
            try:
                start, stop = float(parts[0]), float(parts[1])
            except ValueError:
                raise ValueError(f"--vary {text!r}: start and stop must be numbers") from None
            if not (math.isfinite(start) and math.isfinite(stop)):
                raise ValueError(f"--vary {text!r}: start and stop must be finite")
            num = None
            if len(parts) == 3:
                try:
                    num = int(parts[2])
                except ValueError:
                    raise ValueError(f"--vary {text!r}: num must be an integer") from None
                if num < 1:
                    raise ValueError(f"--vary {text!r}: num must be >= 1, got {num}")
            if log and not (start > 0 and stop > 0):
                raise ValueError(f"--vary {text!r}: a :log range needs start and stop > 0")
            return cls(key=key, start=start, stop=stop, num=num, log=log, text=text)
        items = [_scalar(v) for v in spec.split(",") if v.strip()]
        if not items:
            raise ValueError(f"--vary {text!r}: no values")
        return cls(key=key, items=items, text=text)

    @property
    def is_range(self) -> bool:
        return self.items is None

    def count(self) -> int:
        """The number of grid values, from the specification (nothing is built)."""
        if not self.is_range:
            return len(self.items)
        if self.num is None:
            raise ValueError(f"--vary {self.text!r}: a grid needs start:stop:num (the number "
                             "of values), or give --samples N")
        return self.num

    def values(self) -> list:
        """The grid values (a range needs its ``num``)."""
        if not self.is_range:
            return list(self.items)
        self.count()  # a range without its num
        if self.log:
            return np.geomspace(self.start, self.stop, self.num).tolist()
        return np.linspace(self.start, self.stop, self.num).tolist()

    def at(self, u: np.ndarray) -> list:
        """The values at fractions ``u`` in [0, 1) of this item's range or list."""
        if not self.is_range:
            idx = np.minimum((u * len(self.items)).astype(int), len(self.items) - 1)
            return [self.items[i] for i in idx]
        if self.log:
            lo, hi = math.log(self.start), math.log(self.stop)
            return np.exp(lo + u * (hi - lo)).tolist()
        return (self.start + u * (self.stop - self.start)).tolist()


def make_design(schema, varies: list[Vary], *, samples: int | None = None,
                method: str = "lhs", seed: int = 0,
                max_sets: int = MAX_SETS) -> dict[str, list]:
    """The sets of a sweep: key -> one value per set (of the field's type).

    Without ``samples``: the full grid (every combination, the last key fastest). With
    it: ``samples`` sets, a Latin hypercube (``lhs``, scipy's, seeded) or independent
    uniform draws (``random``) over the ranges and lists.

    Raises
    ------
    ValueError
        For an unknown or repeated key, a value of the wrong type, or a design larger
        than ``max_sets`` (counted from the specification before any value is made:
        :func:`~drake_grind.sweep.budget.design_size`).
    """
    if not varies:
        raise ValueError("a sweep needs at least one --vary key=...")
    keys = [v.key for v in varies]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise ValueError(f"--vary: key {dup[0]!r} is given more than once")
    types = {v.key: key_type(schema, v.key) for v in varies}
    n = design_size(varies, samples)  # arithmetic: nothing is built above the limit
    if n > max_sets:
        raise ValueError(f"the design has {n:,} sets (more than {max_sets:,}); use fewer "
                         "values or --samples")
    if samples is None:
        # Each key's values once (coerced to the field's type), then every combination by
        # index, the last key fastest: key j's value of set i is grid_j[(i // stride_j) %
        # len_j], stride_j the product of the later keys' lengths.
        grids = [_coerced(v.key, types[v.key], v.values()) for v in varies]
        lengths = [len(g) for g in grids]
        index = np.arange(n, dtype=np.int64)
        out, stride = {}, n
        for v, g, m in zip(varies, grids, lengths, strict=True):
            stride //= m
            cells = np.empty(m, dtype=object)
            cells[:] = g
            out[v.key] = cells[(index // stride) % m].tolist()
        return out
    if method not in SAMPLING_METHODS:
        raise ValueError(f"--sampling must be one of {SAMPLING_METHODS}, got {method!r}")
    if method == "lhs":
        from scipy.stats import qmc

        u = qmc.LatinHypercube(d=len(varies), seed=seed).random(samples)
    else:
        u = np.random.default_rng(seed).random((samples, len(varies)))
    return {v.key: _coerced(v.key, types[v.key], v.at(u[:, j])) for j, v in enumerate(varies)}


def _coerced(key: str, tp, vals: list) -> list:
    """``vals`` as values of the field's type (a spaced or sampled range of an integer
    field: the nearest integers)."""
    if tp is int:
        vals = [round(v) if isinstance(v, float) else v for v in vals]
    try:
        return [coerce_value(key, tp, v) for v in vals]
    except ValueError as e:
        raise ValueError(f"--vary {key}: {e}") from None


def set_scenario(base, values: dict, i: int | None = None):
    """A copy of the scenario ``base`` with the set's ``values`` (key -> value, or key ->
    list indexed by ``i``), validated."""
    sc = copy.deepcopy(base)
    for key, v in values.items():
        set_value(sc, key, v if i is None else v[i])
    sc.validate()
    return sc


def validate_sets(base, design: dict[str, list]) -> None:
    """Check every set with the scenario's own ``validate()`` (one working copy, ~20 us a
    set); raises ValueError naming the first offending set, its values and the key."""
    for key in design:
        get_value(base, key)  # list items must exist in the base
    work = copy.deepcopy(base)
    keys = list(design)
    n = len(design[keys[0]]) if keys else 0
    for i in range(n):
        for key in keys:
            set_value(work, key, design[key][i])
        try:
            work.validate()
        except ValueError as e:
            shown = ", ".join(f"{k}={design[k][i]!r}" for k in keys)
            raise ValueError(f"set {i} ({shown}): {e}") from None
