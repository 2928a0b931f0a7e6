"""Material removal and grinding force of a bowl wheel (paper Section 2.3, Eq. 4-9).

Preston's law (paper Eq. 4, EQUATIONS.md Section 2.3)::

    dh/dt = K_p * P * V,      P = F / A,      v(r) = 2 pi n r  (+ feed)

with ``K_p`` the Preston coefficient (m^2/N = 1/Pa), ``P`` the contact
pressure, ``V`` the sliding speed of the abrasive over the workpiece, ``n`` the
wheel spin in rev/s and ``r`` the radius on the wheel's end face.

Normal grinding force, a Werner-type EMPIRICAL model (paper Eq. 8). The printed
Eq. 8 is garbled by the text extraction ("K C r (v f v s) 2 ε 1 a p ε D 1 ε");
the most plausible reading, used here, is::

    F_n = K * C^gamma * (v_f / v_s)^(2 eps - 1) * a_p^eps * D_eq^(1 - eps) * b

i.e. Werner's force per unit contact width times the contact width ``b``. It is
not derived from Preston's law, whatever the text says. ``F_t = mu F_n``
(paper Eq. 9), ``mu`` usually 0.2 to 0.5.

Defaults and where they come from (nothing else has a default; the paper gives
no values for ``K_p``, ``K``, ``C``, ``gamma``, ``eps``, the spin or the feed):

- :data:`PAPER_MU_RANGE` = (0.2, 0.5): paper, text after Eq. 9.
- :data:`DEFAULT_MU` = 0.35: ASSUMPTION, the midpoint of that range.
- :data:`PAPER_PATCH_AREA` = 0.06 m^2 (200 x 300 mm) and
  :data:`PAPER_GRINDING_TIME` = 672 s (about 11.2 min): paper Section 5 /
  EQUATIONS.md; they give about 0.89 cm^2/s.

All quantities are SI (m, s, N, Pa, rev/s); cm^2/s appears only in
:func:`grinding_efficiency_cm2_per_s`. Array arguments broadcast; scalars in
give a float out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_grind.models.contact import (
    _as_array,
    _nonnegative_array,
    _out,
    _positive_array,
    _require,
    contact_sector_area,
)
from drake_grind.validation import check_range

__all__ = [
    "PAPER_MU_RANGE",
    "DEFAULT_MU",
    "PAPER_PATCH_AREA",
    "PAPER_GRINDING_TIME",
    "contact_pressure",
    "preston_removal_rate",
    "sliding_speed",
    "wheel_surface_speed",
    "mean_sliding_speed",
    "mean_removal_rate",
    "pass_removal_depth",
    "removal_depth_history",
    "equivalent_wheel_diameter",
    "werner_normal_force",
    "calibrate_werner_k",
    "tangential_force",
    "WernerForceModel",
    "grinding_efficiency",
    "grinding_efficiency_cm2_per_s",
]

#: Usual range of ``mu = F_t / F_n``. Source: paper, text after Eq. 9.
PAPER_MU_RANGE = (0.2, 0.5)

#: Default ``mu``. ASSUMPTION: midpoint of :data:`PAPER_MU_RANGE`.
DEFAULT_MU = 0.35

#: Area of the experiment's ground patch, 200 mm x 300 mm, m^2. Source: paper Section 5.
PAPER_PATCH_AREA = 0.2 * 0.3

#: Total grinding time of the experiment, about 11.2 min, s. Source: paper Section 5.
PAPER_GRINDING_TIME = 11.2 * 60.0


# ---------------------------------------------------------------------------
# Preston (paper Eq. 4-7)
# ---------------------------------------------------------------------------

def contact_pressure(force, area):
    """Mean contact pressure ``P = F / A`` (paper Eq. 5), Pa.

    Parameters
    ----------
    force : float or array_like
        Normal force ``F``, N, >= 0.
    area : float or array_like
        Contact area ``A``, m^2, > 0 (e.g. :func:`drake_grind.models.contact.contact_sector_area`).

    Returns
    -------
    float or numpy.ndarray
        Pressure in Pa.
    """
    f = _nonnegative_array("force", force, "N")
    a = _positive_array("area", area, "m^2")
    return _out(f / a, force, area)


def preston_removal_rate(k_p, pressure, speed):
    """Preston removal rate ``dh/dt = K_p P V`` (paper Eq. 4), m/s.

    Parameters
    ----------
    k_p : float or array_like
        Preston coefficient ``K_p``, m^2/N (= 1/Pa), > 0. No default: the paper gives none.
    pressure : float or array_like
        Contact pressure ``P``, Pa, >= 0.
    speed : float or array_like
        Sliding speed ``V``, m/s, >= 0.

    Returns
    -------
    float or numpy.ndarray
        Depth removed per unit time, m/s.

    Examples
    --------
    >>> preston_removal_rate(1e-12, 1e4, 10.0)
    1e-07
    """
    k = _positive_array("k_p", k_p, "m^2/N")
    p = _nonnegative_array("pressure", pressure, "Pa")
    v = _nonnegative_array("speed", speed, "m/s")
    return _out(k * p * v, k_p, pressure, speed)


def sliding_speed(r, spin_rate, feed_speed=0.0, phase=0.0):
    """Sliding speed of the end-face element at radius ``r`` over the workpiece, m/s.

    The spin gives ``2 pi n r`` along the element's tangent (paper Eq. 7); the
    feed ``v_f`` adds vectorially::

        |v| = sqrt((2 pi n r)^2 + v_f^2 + 2 (2 pi n r) v_f cos(phase))

    With the default ``phase = 0`` (tangent parallel to the feed) this is the
    scalar sum ``2 pi n r + v_f`` of EQUATIONS.md ("plus feed"), the largest
    value over the face; ``feed_speed = 0`` gives the pure spin ``2 pi n r``.

    Parameters
    ----------
    r : float or array_like
        Radius on the end face, m, >= 0.
    spin_rate : float or array_like
        Wheel spin ``n``, rev/s, >= 0.
    feed_speed : float or array_like, optional
        Feed speed ``v_f`` of the wheel along the surface, m/s, >= 0. Default 0.
    phase : float or array_like, optional
        Angle between the element's spin velocity and the feed direction, rad.
        Default 0.

    Returns
    -------
    float or numpy.ndarray
        Speed in m/s.
    """
    r_ = _nonnegative_array("r", r, "m")
    n = _nonnegative_array("spin_rate", spin_rate, "rev/s")
    vf = _nonnegative_array("feed_speed", feed_speed, "m/s")
    ph = _as_array("phase", phase)
    vs = 2.0 * math.pi * n * r_
    if np.all(ph == 0.0):
        v = vs + vf
    else:
        v = np.sqrt(np.maximum(vs * vs + vf * vf + 2.0 * vs * vf * np.cos(ph), 0.0))
    return _out(v, r, spin_rate, feed_speed, phase)


def wheel_surface_speed(diameter, spin_rate):
    """Rim speed ``v_s = pi D n`` of a wheel of diameter ``D`` spinning at ``n`` rev/s, m/s.

    Parameters
    ----------
    diameter : float or array_like
        Wheel diameter, m, > 0.
    spin_rate : float or array_like
        Spin ``n``, rev/s, >= 0.
    """
    d = _positive_array("diameter", diameter, "m")
    n = _nonnegative_array("spin_rate", spin_rate, "rev/s")
    return _out(math.pi * d * n, diameter, spin_rate)


def _check_annulus(r_inner, r_outer):
    r1 = _nonnegative_array("r_inner", r_inner, "m")
    r2 = _as_array("r_outer", r_outer)
    r1b, r2b = np.broadcast_arrays(r1, r2)
    _require("r_outer", r2b, r2b > r1b, "> r_inner", "m")
    return r1, r2


def mean_sliding_speed(r_inner, r_outer, spin_rate):
    """Area-mean spin speed over an annular sector ``R1 <= r <= R2``, m/s.

    ``<v> = (int 2 pi n r * r dr dth) / (int r dr dth)
    = (4 pi n / 3) (R2^3 - R1^3) / (R2^2 - R1^2)``; the sector angle cancels.
    Feed is not included (it adds at most ``v_f``; see :func:`sliding_speed`).

    Parameters
    ----------
    r_inner : float or array_like
        Inner radius ``R1``, m, >= 0.
    r_outer : float or array_like
        Outer radius ``R2``, m, > ``r_inner``.
    spin_rate : float or array_like
        Spin ``n``, rev/s, >= 0.

    Returns
    -------
    float or numpy.ndarray
        Mean speed in m/s; ``2 pi n (2/3) R2`` for a full disc (``R1 = 0``).
    """
    r1, r2 = _check_annulus(r_inner, r_outer)
    n = _nonnegative_array("spin_rate", spin_rate, "rev/s")
    # (R2^3 - R1^3) / (R2^2 - R1^2) = (R2^2 + R2 R1 + R1^2) / (R2 + R1): no cancellation.
    v = (4.0 * math.pi * n / 3.0) * (r2 * r2 + r2 * r1 + r1 * r1) / (r2 + r1)
    return _out(v, r_inner, r_outer, spin_rate)


def mean_removal_rate(k_p, force, r_inner, r_outer, angle, spin_rate):
    """Area-mean Preston rate over an annular-sector patch at uniform pressure, m/s.

    ``<dh/dt> = K_p * F / A * <v>`` with ``A = theta_c (R2^2 - R1^2) / 2``
    (:func:`drake_grind.models.contact.contact_sector_area`) and ``<v>`` from
    :func:`mean_sliding_speed`. Closed form::

        <dh/dt> = K_p F (8 pi n / 3) (R2^3 - R1^3) / (theta_c (R2^2 - R1^2)^2)

    Parameters
    ----------
    k_p : float or array_like
        Preston coefficient, m^2/N, > 0.
    force : float or array_like
        Normal force on the patch, N, >= 0.
    r_inner, r_outer : float or array_like
        End-face radii ``R1 >= 0`` and ``R2 > R1``, m.
    angle : float or array_like
        Contact angle ``theta_c``, rad, in ``(0, 2 pi]``.
    spin_rate : float or array_like
        Spin ``n``, rev/s, >= 0.

    Returns
    -------
    float or numpy.ndarray
        Mean removal rate, m/s.
    """
    area = contact_sector_area(r_inner, r_outer, angle)
    p = contact_pressure(force, area)
    v = mean_sliding_speed(r_inner, r_outer, spin_rate)
    return preston_removal_rate(k_p, p, v)


def pass_removal_depth(k_p, force, area, speed, patch_length, feed_speed):
    """Depth removed at a point by one pass at constant feed, m.

    ``depth = K_p * (F / A) * V * t_dwell`` with ``t_dwell = L / v_f``, the
    time the patch of length ``L`` (along the feed) takes to pass over the point.

    Parameters
    ----------
    k_p : float or array_like
        Preston coefficient, m^2/N, > 0.
    force : float or array_like
        Normal force, N, >= 0.
    area : float or array_like
        Contact area, m^2, > 0.
    speed : float or array_like
        Sliding speed (e.g. :func:`mean_sliding_speed`), m/s, >= 0.
    patch_length : float or array_like
        Length of the patch along the feed direction at the point, m, >= 0.
    feed_speed : float or array_like
        Feed speed ``v_f``, m/s, > 0.

    Returns
    -------
    float or numpy.ndarray
        Depth in m.
    """
    rate = preston_removal_rate(k_p, contact_pressure(force, area), speed)
    length = _nonnegative_array("patch_length", patch_length, "m")
    vf = _positive_array("feed_speed", feed_speed, "m/s")
    return _out(np.asarray(rate) * length / vf, k_p, force, area, speed, patch_length,
                feed_speed)


def removal_depth_history(k_p, times, force, area, speed) -> np.ndarray:
    """Cumulative Preston depth ``h(t) = int K_p F/A V dt`` (trapezoidal rule), m.

    Exact for force and speed that are constant, or for one constant and the
    other linear in time.

    Parameters
    ----------
    k_p : float
        Preston coefficient, m^2/N, > 0.
    times : array_like
        Sample times, s, 1-D, strictly increasing, at least 2 samples.
    force : float or array_like
        Normal force, N, >= 0; a scalar or one value per sample.
    area : float or array_like
        Contact area, m^2, > 0; a scalar or one value per sample.
    speed : float or array_like
        Sliding speed, m/s, >= 0; a scalar or one value per sample.

    Returns
    -------
    numpy.ndarray
        ``h`` at each sample time, m, starting at 0.
    """
    from scipy.integrate import cumulative_trapezoid

    t = _as_array("times", times)
    if t.ndim != 1 or t.size < 2:
        raise ValueError(f"times must be a 1-D array of >= 2 samples, got shape {t.shape}")
    dt = np.diff(t)
    _require("times", dt, dt > 0.0, "strictly increasing (every step > 0 s)", "s")
    for name, val in (("force", force), ("area", area), ("speed", speed)):
        if np.ndim(val) not in (0, 1) or (np.ndim(val) == 1 and np.size(val) != t.size):
            raise ValueError(f"{name} must be a scalar or have one value per sample "
                             f"({t.size}), got shape {np.shape(val)}")
    rate = np.broadcast_to(
        preston_removal_rate(k_p, contact_pressure(force, area), speed), t.shape)
    return cumulative_trapezoid(rate, t, initial=0.0)


# ---------------------------------------------------------------------------
# Grinding force (paper Eq. 8-9)
# ---------------------------------------------------------------------------

def equivalent_wheel_diameter(wheel_diameter, workpiece_radius=math.inf, surface="concave"):
    """Equivalent wheel diameter ``D_eq`` for the force model, m.

    The standard grinding-kinematics definition (Malkin): flat workpiece
    ``D_eq = D_s``; workpiece of diameter ``D_w = 2 R``:
    concave ``D_s D_w / (D_w - D_s)``, convex ``D_s D_w / (D_w + D_s)``.
    The paper only names "the diameter of the equivalent grinding wheel"; this
    peripheral-grinding definition is an ASSUMPTION for a bowl wheel's face.

    Parameters
    ----------
    wheel_diameter : float or array_like
        Wheel diameter ``D_s``, m, > 0.
    workpiece_radius : float or array_like, optional
        Workpiece curvature radius ``R``, m, > 0; concave needs
        ``2 R > wheel_diameter``. Default ``inf`` (flat).
    surface : {"concave", "convex"}, optional
        Sense of the curvature as seen from the wheel. Default "concave" (the
        case of paper Section 2.2).

    Returns
    -------
    float or numpy.ndarray
        ``D_eq`` in m.
    """
    if surface not in ("concave", "convex"):
        raise ValueError(f"surface must be one of ['concave', 'convex'], got {surface!r}")
    ds = _positive_array("wheel_diameter", wheel_diameter, "m")
    r = _positive_array("workpiece_radius", workpiece_radius, "m", allow_inf=True)
    dw = 2.0 * r
    if surface == "concave":
        dsb, dwb = np.broadcast_arrays(ds, dw)
        _require("workpiece_radius", r * np.ones_like(dsb), dwb > dsb,
                 "> wheel_diameter/2 for a concave surface", "m")
        d_eq = ds / (1.0 - ds / dw)
    else:
        d_eq = ds / (1.0 + ds / dw)
    return _out(d_eq, wheel_diameter, workpiece_radius)


def _check_werner_constants(k, c, gamma, eps):
    k_ = _positive_array("k", k, "N/m^2 per unit of c^gamma")
    c_ = _positive_array("c", c)
    g = _as_array("gamma", gamma)
    e = _as_array("eps", eps)
    _require("eps", e, (e >= 0.0) & (e <= 1.0), "in [0, 1]")
    return k_, c_, g, e


def werner_normal_force(feed_speed, wheel_speed, depth_of_cut, equivalent_diameter,
                        contact_width, *, k, c, gamma, eps):
    """Werner-type normal grinding force (paper Eq. 8, plausible reading), N.

    ``F_n = K C^gamma (v_f / v_s)^(2 eps - 1) a_p^eps D_eq^(1 - eps) b``.

    EMPIRICAL: ``K``, ``C``, ``gamma``, ``eps`` are fitted to measured forces
    for one wheel/material pair (see :func:`calibrate_werner_k`); the paper
    gives no values. The printed Eq. 8 is garbled; this is Werner's force per
    unit width (EQUATIONS.md Section 2.3) times the contact width ``b``.

    Parameters
    ----------
    feed_speed : float or array_like
        Feed speed ``v_f``, m/s, > 0.
    wheel_speed : float or array_like
        Wheel speed ``v_s``, m/s, > 0 (e.g. :func:`wheel_surface_speed`).
    depth_of_cut : float or array_like
        Depth of cut ``a_p``, m, > 0.
    equivalent_diameter : float or array_like
        ``D_eq``, m, > 0 (:func:`equivalent_wheel_diameter`).
    contact_width : float or array_like
        Contact width ``b``, m, > 0.
    k : float
        Specific force constant ``K``; ``K C^gamma`` is in N/m^2 when lengths
        are in m, so ``K`` has units N/m^2 divided by ``[C]^gamma``; > 0.
    c : float
        Grain density coefficient ``C`` (units of the user's choosing), > 0.
    gamma : float
        Grain-density index, finite.
    eps : float
        Material index ``eps``, in [0, 1] (Werner).

    Returns
    -------
    float or numpy.ndarray
        ``F_n`` in N.
    """
    k_, c_, g, e = _check_werner_constants(k, c, gamma, eps)
    vf = _positive_array("feed_speed", feed_speed, "m/s")
    vs = _positive_array("wheel_speed", wheel_speed, "m/s")
    ap = _positive_array("depth_of_cut", depth_of_cut, "m")
    deq = _positive_array("equivalent_diameter", equivalent_diameter, "m")
    b = _positive_array("contact_width", contact_width, "m")
    f = k_ * c_**g * (vf / vs) ** (2.0 * e - 1.0) * ap**e * deq ** (1.0 - e) * b
    return _out(f, feed_speed, wheel_speed, depth_of_cut, equivalent_diameter, contact_width,
                k, c, gamma, eps)


def calibrate_werner_k(normal_force, feed_speed, wheel_speed, depth_of_cut,
                       equivalent_diameter, contact_width, *, c, gamma, eps) -> float:
    """The ``K`` for which :func:`werner_normal_force` reproduces one measured force.

    Parameters
    ----------
    normal_force : float
        Measured normal force, N, > 0.
    feed_speed, wheel_speed, depth_of_cut, equivalent_diameter, contact_width : float
        The operating point of the measurement (SI, see :func:`werner_normal_force`).
    c, gamma, eps : float
        The other model constants (see :func:`werner_normal_force`).

    Returns
    -------
    float
        ``K`` (units as in :func:`werner_normal_force`).
    """
    f = _positive_array("normal_force", normal_force, "N")
    unit = werner_normal_force(feed_speed, wheel_speed, depth_of_cut, equivalent_diameter,
                               contact_width, k=1.0, c=c, gamma=gamma, eps=eps)
    return _out(f / unit, normal_force, feed_speed, wheel_speed, depth_of_cut,
                equivalent_diameter, contact_width)


def tangential_force(normal_force, mu=DEFAULT_MU):
    """Tangential grinding force ``F_t = mu F_n`` (paper Eq. 9), N.

    Parameters
    ----------
    normal_force : float or array_like
        ``F_n``, N, >= 0.
    mu : float, optional
        Force ratio ``F_t / F_n``, in (0, 1]. The paper's usual range is
        0.2 to 0.5 (:data:`PAPER_MU_RANGE`); default 0.35 is an ASSUMPTION
        (its midpoint).

    Returns
    -------
    float or numpy.ndarray
        ``F_t`` in N.
    """
    m = check_range("mu", mu, 0.0, 1.0, low_inclusive=False)
    fn = _nonnegative_array("normal_force", normal_force, "N")
    return _out(m * fn, normal_force)


@dataclass(frozen=True)
class WernerForceModel:
    """Constants of the empirical force model (paper Eq. 8-9); no defaults but ``mu``.

    Attributes
    ----------
    k : float
        Specific force constant ``K`` (see :func:`werner_normal_force`), > 0.
    c : float
        Grain density coefficient ``C``, > 0.
    gamma : float
        Grain-density index.
    eps : float
        Material index, in [0, 1].
    mu : float
        ``F_t / F_n``, in (0, 1]; default 0.35, an ASSUMPTION (midpoint of the
        paper's 0.2 to 0.5).
    """

    k: float
    c: float
    gamma: float
    eps: float
    mu: float = DEFAULT_MU

    def __post_init__(self):
        _check_werner_constants(self.k, self.c, self.gamma, self.eps)
        for name in ("k", "c", "gamma", "eps"):
            if np.ndim(getattr(self, name)) != 0:
                raise ValueError(f"{name} must be a scalar, got shape "
                                 f"{np.shape(getattr(self, name))}")
        check_range("mu", self.mu, 0.0, 1.0, low_inclusive=False)

    def normal_force(self, feed_speed, wheel_speed, depth_of_cut, equivalent_diameter,
                     contact_width):
        """:func:`werner_normal_force` with these constants, N."""
        return werner_normal_force(feed_speed, wheel_speed, depth_of_cut, equivalent_diameter,
                                   contact_width, k=self.k, c=self.c, gamma=self.gamma,
                                   eps=self.eps)

    def tangential_force(self, feed_speed, wheel_speed, depth_of_cut, equivalent_diameter,
                         contact_width):
        """``mu`` times :meth:`normal_force`, N."""
        fn = self.normal_force(feed_speed, wheel_speed, depth_of_cut, equivalent_diameter,
                               contact_width)
        return tangential_force(fn, self.mu)


# ---------------------------------------------------------------------------
# Grinding efficiency (paper Section 5)
# ---------------------------------------------------------------------------

def grinding_efficiency(area, duration):
    """Surface area ground per unit time, m^2/s.

    Parameters
    ----------
    area : float or array_like
        Ground area, m^2, >= 0 (the paper: :data:`PAPER_PATCH_AREA`).
    duration : float or array_like
        Total grinding time, s, > 0 (the paper: :data:`PAPER_GRINDING_TIME`).

    Examples
    --------
    >>> round(grinding_efficiency(PAPER_PATCH_AREA, PAPER_GRINDING_TIME) * 1e4, 3)
    0.893
    """
    a = _nonnegative_array("area", area, "m^2")
    t = _positive_array("duration", duration, "s")
    return _out(a / t, area, duration)


def grinding_efficiency_cm2_per_s(area, duration):
    """:func:`grinding_efficiency` in cm^2/s (the paper's unit); ``area`` in m^2, ``duration`` s.

    Examples
    --------
    >>> round(grinding_efficiency_cm2_per_s(PAPER_PATCH_AREA, PAPER_GRINDING_TIME), 2)
    0.89
    """
    return _out(np.asarray(grinding_efficiency(area, duration)) * 1e4, area, duration)
