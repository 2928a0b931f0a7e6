"""Input checks shared by the package.

Every check raises ``ValueError`` whose message names the field, the value
received and the allowed range, so that a user reading one line knows what to
fix. Nothing here clamps a value.
"""

from __future__ import annotations

import math
import re

import numpy as np


def _as_float(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if math.isnan(x):
        raise ValueError(f"{name} is NaN; it must be a finite real number")
    return x


def check_finite(name: str, value) -> float:
    """Return ``value`` as a float; raise if it is NaN or infinite."""
    x = _as_float(name, value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x!r}")
    return x


def check_positive(name: str, value, unit: str = "") -> float:
    """Return ``value`` as a float; raise unless it is finite and > 0."""
    x = check_finite(name, value)
    if not x > 0.0:
        u = f" {unit}" if unit else ""
        raise ValueError(f"{name} must be > 0{u}, got {x!r}{u}")
    return x


def check_nonnegative(name: str, value, unit: str = "") -> float:
    """Return ``value`` as a float; raise unless it is finite and >= 0."""
    x = check_finite(name, value)
    if not x >= 0.0:
        u = f" {unit}" if unit else ""
        raise ValueError(f"{name} must be >= 0{u}, got {x!r}{u}")
    return x


def check_range(name: str, value, low: float, high: float, unit: str = "",
                low_inclusive: bool = True, high_inclusive: bool = True) -> float:
    """Return ``value`` as a float; raise unless ``low <= value <= high``."""
    x = check_finite(name, value)
    ok_low = x >= low if low_inclusive else x > low
    ok_high = x <= high if high_inclusive else x < high
    if not (ok_low and ok_high):
        lb = "[" if low_inclusive else "("
        hb = "]" if high_inclusive else ")"
        u = f" {unit}" if unit else ""
        raise ValueError(f"{name} must be in {lb}{low}, {high}{hb}{u}, got {x!r}{u}")
    return x


def check_int_range(name: str, value, low: int, high: int | None = None) -> int:
    """Return ``value`` as an int; raise unless it is an integer in [low, high]."""
    if isinstance(value, bool) or not float(value).is_integer():
        raise ValueError(f"{name} must be an integer, got {value!r}")
    n = int(value)
    if n < low or (high is not None and n > high):
        rng = f"[{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{name} must be an integer in {rng}, got {n}")
    return n


def check_choice(name: str, value: str, choices) -> str:
    """Return ``value``; raise unless it is one of ``choices``."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {sorted(choices)}, got {value!r}")
    return value


def check_finite_array(name: str, value) -> np.ndarray:
    """Return ``value`` as a float array; raise if any entry is NaN or infinite."""
    a = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(a)):
        bad = np.flatnonzero(~np.isfinite(a.ravel()))
        raise ValueError(
            f"{name} has {bad.size} non-finite entries (first at flat index {bad[0]})")
    return a


_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")


def check_name(name: str, value) -> str:
    """Return ``value``; raise unless it is a plain file name (it names output folders):
    letters, digits, '.', '_' and '-', starting with a letter or digit, at most 100."""
    if not isinstance(value, str) or not _NAME.fullmatch(value):
        raise ValueError(f"{name} must be a plain name (letters, digits, '.', '_', '-'; it "
                         f"names the output folder), got {value!r}")
    return value


def check_empty_figure(fig, figsize):
    """``fig`` if it is an empty matplotlib Figure, a new constrained-layout Figure of
    ``figsize`` (in) if it is None; raise otherwise (a plot never draws over another)."""
    from matplotlib.figure import Figure

    if fig is None:
        return Figure(figsize=figsize, layout="constrained")
    if not isinstance(fig, Figure):
        raise ValueError(f"fig must be a matplotlib Figure or None, got {type(fig).__name__}")
    if fig.axes:
        raise ValueError(f"fig must be empty, it already has {len(fig.axes)} axes")
    return fig


#: ROS package name of the project's models folder (``urdf/``, its ``package.xml``).
PACKAGE_NAME = "drake_grind"


def models_dir():
    """The project's models folder, the ROS package ``drake_grind`` (robots, tool, fixtures,
    example workpieces): inside the installed package (``drake_grind/urdf`` in a wheel), else
    the repository's top-level ``urdf/`` (a source tree or an editable install)."""
    from pathlib import Path

    package = Path(__file__).resolve().parent
    for candidate in (package / "urdf", package.parent / "urdf"):
        if (candidate / "package.xml").is_file():
            return candidate
    raise FileNotFoundError(
        f"the robot models (urdf/package.xml) are neither in {package / 'urdf'} nor in "
        f"{package.parent / 'urdf'}: reinstall drake_grind (pip install .) from a clone")


def check_model_file(name: str, value, suffixes):
    """Return the file ``value`` names as a ``Path``: a path (absolute or relative to the
    working directory) or a ``package://drake_grind/...`` URL (the models folder,
    :func:`models_dir`); raise naming ``name`` unless it exists and ends in one of
    ``suffixes`` (case-insensitive)."""
    from pathlib import Path

    if not isinstance(value, str) or not value:
        raise ValueError(f"{name} must name a file ({', '.join(suffixes)}), got {value!r}")
    prefix = f"package://{PACKAGE_NAME}/"
    if value.startswith("package://") and not value.startswith(prefix):
        raise ValueError(f"{name}: only {prefix}... URLs are resolved here, got {value!r}; "
                         f"give a file path for another package's model")
    path = models_dir() / value[len(prefix):] if value.startswith(prefix) else Path(value)
    if path.suffix.lower() not in suffixes:
        raise ValueError(f"{name} must end in one of {', '.join(suffixes)}, got {value!r}")
    if not path.is_file():
        raise ValueError(f"{name}: no such file '{value}'" +
                         (f" ({path})" if str(path) != value else ""))
    return path
