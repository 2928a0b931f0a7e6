"""Contact geometry of a bowl wheel on a curved workpiece (paper Section 2.2, Figs. 3-5, 8).

A bowl (cup) wheel grinds with the flat annular end face of its rim. Laid flat
(untilted) on a concave surface of curvature radius ``R``, the end face of
diameter ``D`` touches at its rim and leaves a gap at its centre
(EQUATIONS.md Section 2.2, paper Eq. 1-2)::

    (D/2)^2 + (R - h_max)^2 = R^2   =>   h_max = R - sqrt(R^2 - D^2/4)

To make the far rim of a tilted wheel touch the surface the tilt must be at
least (paper Eq. 3)::

    theta_min = arctan(2 h_max / D)   (~ D / (4 R) rad for R >> D)

Because ``D/2 = R sin(a)`` and ``h_max = R (1 - cos(a))`` for the half-angle
``a`` the face subtends at the centre of curvature, ``2 h_max / D = tan(a/2)``
and so, exactly, ``theta_min = arcsin(D / (2 R)) / 2``. It falls steeply up to
``R`` of about 500 mm and slowly beyond (about 2.15 deg at 500 mm and 1.07 deg
at 1000 mm for ``D = 75 mm``); it tends to 0, not to the 1 deg the paper's
text says.

The contact patch of the tilted wheel (paper Fig. 8) is approximated by an
annular sector between the end face's inner and outer radii ``R1``, ``R2``
over a contact angle ``theta_c``: ``A = theta_c (R2^2 - R1^2) / 2``.

All quantities are SI (m, rad, m^2); mm and degrees appear only in
:func:`plot_gap_and_tilt`. Radii may be scalars or numpy arrays; a scalar in
gives a float out. ``radius = inf`` is accepted and means a flat workpiece
(``h_max = 0``, ``theta_min = 0``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from drake_grind.validation import check_positive, check_range

__all__ = [
    "PAPER_WHEEL_DIAMETER",
    "ASSUMED_INNER_DIAMETER",
    "max_gap",
    "min_tilt_angle",
    "radius_for_tilt_angle",
    "contact_sector_area",
    "BowlWheel",
    "GapTiltCurve",
    "gap_and_tilt_curve",
    "plot_gap_and_tilt",
]

#: End-face (outer) diameter of the bowl wheel, m. Source: paper Section 2.2 / Fig. 5 (75 mm).
PAPER_WHEEL_DIAMETER = 0.075

#: Inner diameter of the end-face annulus, m. ASSUMPTION: the paper gives only the 75 mm end
#: face (Fig. 8 names R1 without a value); 45 mm (a 15 mm rim) is typical of 75 mm cup wheels.
ASSUMED_INNER_DIAMETER = 0.045


# ---------------------------------------------------------------------------
# Array-aware checks (the helpers in _validation are scalar-only).
# ---------------------------------------------------------------------------

def _as_array(name: str, value, allow_inf: bool = False) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number or array, got {value!r}") from None
    bad = np.isnan(a) | (np.isinf(a) if not allow_inf else np.isneginf(a))
    if np.any(bad):
        i = int(np.flatnonzero(bad.ravel())[0])
        what = "NaN or -inf" if allow_inf else "non-finite"
        raise ValueError(f"{name} has {int(bad.sum())} {what} entries (first at flat index {i}); "
                         f"it must be {'a real number' if allow_inf else 'finite'}")
    return a


def _require(name: str, a: np.ndarray, ok: np.ndarray, rule: str, unit: str = "") -> None:
    """Raise naming ``name`` and ``rule`` unless every entry of ``ok`` is true."""
    if np.all(ok):
        return
    u = f" {unit}" if unit else ""
    if a.ndim == 0:
        raise ValueError(f"{name} must be {rule}, got {float(a)!r}{u}")
    bad = np.flatnonzero(~np.broadcast_to(ok, a.shape).ravel())
    raise ValueError(f"{name} must be {rule}; {bad.size} entries are not "
                     f"(first {float(a.ravel()[bad[0]])!r}{u} at flat index {bad[0]})")


def _positive_array(name: str, value, unit: str = "", allow_inf: bool = False) -> np.ndarray:
    a = _as_array(name, value, allow_inf=allow_inf)
    _require(name, a, a > 0.0, f"> 0{' ' + unit if unit else ''}", unit)
    return a


def _nonnegative_array(name: str, value, unit: str = "") -> np.ndarray:
    a = _as_array(name, value)
    _require(name, a, a >= 0.0, f">= 0{' ' + unit if unit else ''}", unit)
    return a


def _out(a: np.ndarray, *inputs):
    """Return a float if every input was a scalar, else the array."""
    if all(np.ndim(x) == 0 for x in inputs):
        return float(a)
    return a


def _check_radius(radius, wheel_diameter: float) -> np.ndarray:
    r = _as_array("radius", radius, allow_inf=True)
    half = wheel_diameter / 2.0
    _require("radius", r, r > half, f"> wheel_diameter/2 = {half!r} m", "m")
    return r


# ---------------------------------------------------------------------------
# Geometry (paper Eq. 1-3, Fig. 8)
# ---------------------------------------------------------------------------

def max_gap(radius, wheel_diameter: float = PAPER_WHEEL_DIAMETER):
    """Gap between an untilted wheel's end face and a concave surface (paper Eq. 2), m.

    ``h_max = R - sqrt(R^2 - D^2/4)``, evaluated in the algebraically equal,
    cancellation-free form ``(D^2/4) / (R + sqrt(R^2 - D^2/4))``.

    Parameters
    ----------
    radius : float or array_like
        Curvature radius ``R`` of the workpiece, m; every entry must be
        ``> wheel_diameter / 2``. ``inf`` means a flat surface.
    wheel_diameter : float, optional
        End-face diameter ``D`` of the wheel, m, > 0. Default 0.075 m (paper).

    Returns
    -------
    float or numpy.ndarray
        ``h_max`` in m, same shape as ``radius``.

    Examples
    --------
    >>> round(max_gap(0.5, 0.075) * 1e3, 4)   # mm
    1.4082
    """
    d = check_positive("wheel_diameter", wheel_diameter, "m")
    r = _check_radius(radius, d)
    q = d * d / 4.0
    h = q / (r + np.sqrt(r * r - q))   # inf radius (flat) gives 0
    return _out(h, radius)


def min_tilt_angle(radius, wheel_diameter: float = PAPER_WHEEL_DIAMETER):
    """Smallest tilt for the far rim of the end face to touch the surface (paper Eq. 3), rad.

    ``theta_min = arctan(2 h_max / D)``, which equals ``arcsin(D / (2 R)) / 2``
    exactly and ``D / (4 R)`` for ``R >> D``.

    Parameters
    ----------
    radius : float or array_like
        Curvature radius ``R`` of the workpiece, m, ``> wheel_diameter / 2``;
        ``inf`` means flat.
    wheel_diameter : float, optional
        End-face diameter ``D``, m, > 0. Default 0.075 m (paper).

    Returns
    -------
    float or numpy.ndarray
        ``theta_min`` in rad, in ``[0, pi/4)``.

    Examples
    --------
    >>> round(math.degrees(min_tilt_angle(0.5, 0.075)), 2)
    2.15
    """
    d = check_positive("wheel_diameter", wheel_diameter, "m")
    h = np.asarray(max_gap(radius, d))
    return _out(np.arctan(2.0 * h / d), radius)


def radius_for_tilt_angle(angle, wheel_diameter: float = PAPER_WHEEL_DIAMETER):
    """Inverse of :func:`min_tilt_angle`: the curvature radius at which ``angle`` just suffices, m.

    Any workpiece with a larger radius is also reached by a tilt of ``angle``.
    From ``h = (D/2) tan(angle)`` and ``(D/2)^2 + (R - h)^2 = R^2``:
    ``R = (D^2/4 + h^2) / (2 h) = D / (2 sin(2 angle))``.

    Parameters
    ----------
    angle : float or array_like
        Tilt angle, rad, in ``(0, pi/4)``.
    wheel_diameter : float, optional
        End-face diameter ``D``, m, > 0. Default 0.075 m (paper).

    Returns
    -------
    float or numpy.ndarray
        Radius ``R`` in m.
    """
    d = check_positive("wheel_diameter", wheel_diameter, "m")
    a = _as_array("angle", angle)
    _require("angle", a, (a > 0.0) & (a < math.pi / 4), f"in (0, pi/4) = (0, {math.pi / 4!r}) rad",
             "rad")
    return _out(d / (2.0 * np.sin(2.0 * a)), angle)


def contact_sector_area(r_inner, r_outer, angle):
    """Area of the annular-sector contact patch (paper Fig. 8), m^2.

    ``A = theta_c (R2^2 - R1^2) / 2``.

    Parameters
    ----------
    r_inner : float or array_like
        Inner radius ``R1`` of the end face, m, >= 0.
    r_outer : float or array_like
        Outer radius ``R2`` of the end face, m, > ``r_inner``.
    angle : float or array_like
        Contact angle ``theta_c``, rad, in ``(0, 2 pi]``; ``2 pi`` is the full
        annulus (flat workpiece, untilted wheel).

    Returns
    -------
    float or numpy.ndarray
        Area in m^2 (broadcast shape of the inputs).

    Examples
    --------
    >>> round(contact_sector_area(0.0225, 0.0375, 2 * math.pi) * 1e4, 4)   # cm^2
    28.2743
    """
    r1 = _nonnegative_array("r_inner", r_inner, "m")
    r2 = _as_array("r_outer", r_outer)
    r1b, r2b = np.broadcast_arrays(r1, r2)
    _require("r_outer", r2b, r2b > r1b, "> r_inner", "m")
    th = _as_array("angle", angle)
    _require("angle", th, (th > 0.0) & (th <= 2.0 * math.pi),
             f"in (0, 2 pi] = (0, {2.0 * math.pi!r}] rad", "rad")
    return _out(0.5 * th * (r2 * r2 - r1 * r1), r_inner, r_outer, angle)


# ---------------------------------------------------------------------------
# The wheel
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class BowlWheel:
    """A bowl (cup) grinding wheel, described by its annular end face.

    Attributes
    ----------
    outer_diameter : float
        End-face outer diameter ``D = 2 R2``, m. Default 0.075 m: paper Section 2.2 / Fig. 5.
    inner_diameter : float
        End-face inner diameter ``2 R1``, m, in ``[0, outer_diameter)``. Default 0.045 m:
        an ASSUMPTION (the paper gives only the 75 mm end face).

    Examples
    --------
    >>> w = BowlWheel()
    >>> round(math.degrees(w.min_tilt_angle(1.0)), 2)
    1.07
    """

    outer_diameter: float = PAPER_WHEEL_DIAMETER
    inner_diameter: float = ASSUMED_INNER_DIAMETER

    def __post_init__(self):
        d = check_positive("outer_diameter", self.outer_diameter, "m")
        check_range("inner_diameter", self.inner_diameter, 0.0, d, "m", high_inclusive=False)

    @property
    def outer_radius(self) -> float:
        """``R2``, m."""
        return self.outer_diameter / 2.0

    @property
    def inner_radius(self) -> float:
        """``R1``, m."""
        return self.inner_diameter / 2.0

    @property
    def face_area(self) -> float:
        """Area of the full end-face annulus ``pi (R2^2 - R1^2)``, m^2."""
        return self.contact_area(2.0 * math.pi)

    def max_gap(self, radius):
        """:func:`max_gap` with ``D = outer_diameter``; ``radius`` in m, result in m."""
        return max_gap(radius, self.outer_diameter)

    def min_tilt_angle(self, radius):
        """:func:`min_tilt_angle` with ``D = outer_diameter``; ``radius`` in m, result in rad."""
        return min_tilt_angle(radius, self.outer_diameter)

    def radius_for_tilt_angle(self, angle):
        """:func:`radius_for_tilt_angle` with ``D = outer_diameter``; ``angle`` in rad, m out."""
        return radius_for_tilt_angle(angle, self.outer_diameter)

    def contact_area(self, angle):
        """:func:`contact_sector_area` of this face over contact angle ``angle`` (rad), m^2."""
        return contact_sector_area(self.inner_radius, self.outer_radius, angle)


# ---------------------------------------------------------------------------
# Paper Fig. 5
# ---------------------------------------------------------------------------

class GapTiltCurve(NamedTuple):
    """Arrays of paper Fig. 5 (all SI).

    Attributes
    ----------
    radius : numpy.ndarray
        Workpiece curvature radius ``R``, m.
    max_gap : numpy.ndarray
        ``h_max(R)``, m.
    min_tilt_angle : numpy.ndarray
        ``theta_min(R)``, rad.
    """

    radius: np.ndarray
    max_gap: np.ndarray
    min_tilt_angle: np.ndarray


def gap_and_tilt_curve(wheel_diameter: float = PAPER_WHEEL_DIAMETER, radius_min: float = 0.05,
                       radius_max: float = 2.0, num: int = 400) -> GapTiltCurve:
    """``h_max`` and ``theta_min`` against ``R`` on an even grid (paper Fig. 5).

    Parameters
    ----------
    wheel_diameter : float, optional
        End-face diameter ``D``, m, > 0. Default 0.075 m (paper).
    radius_min, radius_max : float, optional
        Grid end points, m; ``wheel_diameter/2 < radius_min < radius_max``.
        Defaults 0.05 m and 2.0 m.
    num : int, optional
        Number of grid points, >= 2. Default 400.

    Returns
    -------
    GapTiltCurve
        ``(radius [m], max_gap [m], min_tilt_angle [rad])``.
    """
    d = check_positive("wheel_diameter", wheel_diameter, "m")
    lo = check_range("radius_min", radius_min, d / 2.0, math.inf, "m", low_inclusive=False,
                     high_inclusive=False)
    hi = check_range("radius_max", radius_max, lo, math.inf, "m", low_inclusive=False,
                     high_inclusive=False)
    if isinstance(num, bool) or int(num) != num or num < 2:
        raise ValueError(f"num must be an integer >= 2, got {num!r}")
    r = np.linspace(lo, hi, int(num))
    return GapTiltCurve(r, max_gap(r, d), min_tilt_angle(r, d))


def plot_gap_and_tilt(wheel_diameter: float = PAPER_WHEEL_DIAMETER, radius_min: float = 0.05,
                      radius_max: float = 2.0, num: int = 400,
                      mark_radii=(0.5, 1.0), fig=None):
    """Plot paper Fig. 5: ``h_max`` (mm) and ``theta_min`` (deg) against ``R`` (mm).

    By default built on :class:`matplotlib.figure.Figure` directly (no pyplot
    state, safe under the Agg backend); nothing is shown. Pass ``fig`` (e.g.
    ``plt.figure(layout="constrained")``) to draw into a pyplot-managed figure,
    which a notebook then displays the usual way.

    Parameters
    ----------
    wheel_diameter, radius_min, radius_max, num
        As in :func:`gap_and_tilt_curve` (SI).
    mark_radii : sequence of float, optional
        Radii (m) at which to mark and label ``theta_min``. Default 0.5 m and
        1.0 m (the values checked in EQUATIONS.md). Empty for none.
    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into. Default: a new 8 x 3.4 in figure.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels sharing the radius axis.
    """
    from matplotlib.figure import Figure

    c = gap_and_tilt_curve(wheel_diameter, radius_min, radius_max, num)
    if fig is None:
        fig = Figure(figsize=(8.0, 3.4), layout="constrained")
    elif not isinstance(fig, Figure):
        raise ValueError(f"fig must be a matplotlib Figure or None, got {type(fig).__name__}")
    elif fig.axes:
        raise ValueError(f"fig must be empty, it already has {len(fig.axes)} axes")
    ax_h, ax_t = fig.subplots(1, 2, sharex=True)
    r_mm = c.radius * 1e3
    ax_h.plot(r_mm, c.max_gap * 1e3, color="C0")
    ax_h.set_ylabel(r"$h_{max}$ (mm)")
    ax_t.plot(r_mm, np.degrees(c.min_tilt_angle), color="C1", label="exact")
    ax_t.plot(r_mm, np.degrees(wheel_diameter / (4.0 * c.radius)), color="0.5", ls="--",
              lw=1.0, label=r"$D/(4R)$")
    for rm in mark_radii:
        t = math.degrees(min_tilt_angle(rm, wheel_diameter))
        ax_t.plot([rm * 1e3], [t], "o", color="C1", ms=4)
        ax_t.annotate(f"{t:.2f}°", (rm * 1e3, t), textcoords="offset points", xytext=(4, 6))
    ax_t.set_ylabel(r"$\theta_{min}$ (deg)")
    ax_t.set_ylim(bottom=0.0, top=float(np.degrees(c.min_tilt_angle).max()) * 1.05)
    ax_t.legend(frameon=False)
    for ax in (ax_h, ax_t):
        ax.set_xlabel("workpiece radius R (mm)")
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"Bowl wheel on a concave surface, D = {wheel_diameter * 1e3:g} mm")
    return fig
