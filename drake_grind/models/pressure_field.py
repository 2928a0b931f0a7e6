"""Contact pressure under the tilted bowl wheel, and the sector model beside it (issue 14).

The paper (Section 2.2, Figs. 7 and 8) replaces the contact of the tilted wheel's end face by
an annular sector between the face's radii ``R1``, ``R2`` over an angle ``theta_c``, with the
load spread uniformly over it. This module holds the pure maths to check that against a
pressure field; :mod:`drake_grind.cell.contact_pressure` gets the field from Drake's
hydroelastic contact.

- :class:`LocalSurface`: a workpiece surface (:class:`~drake_grind.models.workpiece.GraphSurface`)
  seen from a frame ``L`` at one of its points, as a height ``z = h(x, y)`` over ``L``;
- :func:`wheel_pose` and :func:`touch_height`: where the tilted face sits over it;
- :class:`PressureField`: a pressure field over the face (element positions, pressures, areas)
  and what is measured on it: the load, the contact area, the angle holding a share of the
  load (:func:`smallest_arc`), the centre of pressure, the peak pressure;
- :func:`foundation_pressure_field`: the same field from the elastic-foundation law
  ``p = (E / H) d`` on a fine polar grid of the face, without Drake (the test oracle);
- :func:`sector_comparison`, :func:`comparison_table`, :func:`plot_pressure_annulus`: the
  comparison with the sector, as rows, a Markdown table and a Fig. 7b-style plot.

Frames (monogram notation as in :mod:`drake_grind.cell.robot_models`)
--------------------------------------------------------------------
- ``L``, the workpiece's local frame: origin at a surface point, ``+z_L`` the outward surface
  normal there (out of the material, toward the tool), ``+x_L`` the tilt direction (for a
  curved surface, the principal direction of the largest curvature, along which the paper
  tilts the wheel).
- ``T``, the wheel's face frame: origin at the end face's centre, ``+z_T`` along the tool axis
  out of the face (into the workpiece). ``R_LT = R_y(tilt) R_x(pi)``: untilted, ``z_T = -z_L``;
  tilted, the face's point at ``+x_T`` (azimuth ``phi = 0``) is its lowest. The face centre sits
  on the ``z_L`` axis, at the height that gives the wanted penetration.

Definitions
-----------
- Penetration ``delta``: the depth of the face's lowest point below the surface, measured along
  ``z_L`` (as in :func:`~drake_grind.models.removal_map.contact_angle_from_depth`). The face
  moves along ``z_L``, so the depth of every face point grows by exactly the same amount.
- Normal force ``F_n``: the resultant contact force along ``z_L`` (frictionless contact: the
  pressure acts along the surface normal; a robot pushing along the tilted tool axis with
  ``F_n / cos(tilt)`` holds the rest with its lateral stiffness).
- Positions, angles, the centre of pressure: on the face, i.e. contact points projected along
  the tool axis to ``z_T = 0``, azimuth ``phi = atan2(y_T, x_T)`` from the lowest point.
- Areas: on the workpiece surface (Drake's contact surface); the face's own area is
  ``cos(tilt)`` times that on a plane, which the sector model neglects (< 0.1 % below 2.5 deg,
  6.8 % at 21.5 deg).
- The angle holding a share ``q`` of the load (:func:`smallest_arc`): the shortest arc of
  azimuth ``[phi_0, phi_0 + a]`` whose elements carry ``q F``, each element's load spread
  uniformly over its own angular extent. A uniform annulus gives ``0.9 * 360 = 324 deg`` at
  ``q = 0.9``, a uniform sector of angle ``theta_c`` gives ``0.9 theta_c``. The contact angle is
  the shortest arc holding all elements of the contact (the overlap, :func:`angular_extent`);
  the contact area counts the elements with ``p > 0`` only.

All quantities are SI (m, rad, Pa, N) inside; the table and the plots use mm, deg, MPa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from drake_grind.models.annulus_mesh import graded_stations
from drake_grind.models.contact import BowlWheel
from drake_grind.models.removal_map import (
    PAPER_FEED_SPEED,
    PAPER_TRACK_SPACING,
    LoadFootprint,
    RemovalMap,
    Uniformity,
    contact_angle_from_depth,
)
from drake_grind.models.workpiece import GraphSurface, Plane
from drake_grind.validation import (
    check_choice,
    check_empty_figure,
    check_finite_array,
    check_int_range,
    check_nonnegative,
    check_positive,
    check_range,
)

__all__ = [
    "MAX_TILT",
    "LocalSurface",
    "wheel_rotation",
    "wheel_pose",
    "touch_height",
    "smallest_arc",
    "angular_extent",
    "PressureField",
    "foundation_pressure_field",
    "SectorModel",
    "sector_model",
    "rim_contact_angle",
    "sector_comparison",
    "comparison_table",
    "plot_pressure_annulus",
    "OnePass",
    "one_pass",
]

#: Largest tilt accepted, rad (as :func:`~drake_grind.models.removal_map.contact_angle_from_depth`).
MAX_TILT = math.pi / 4
_TWO_PI = 2.0 * math.pi


def _check_tilt(tilt) -> float:
    return check_range("tilt", tilt, 0.0, MAX_TILT, "rad", high_inclusive=False)


# ---------------------------------------------------------------------------
# The workpiece seen from L
# ---------------------------------------------------------------------------

class LocalSurface:
    """A workpiece surface seen from a frame ``L`` at one of its points.

    ``L`` has its origin at ``surface.point(*at)``, ``z_L`` along the outward normal there and
    ``x_L`` along ``tilt_direction`` (made tangent); :meth:`height` gives the surface as
    ``z_L = h(x_L, y_L)``.

    Parameters
    ----------
    surface : GraphSurface
        The workpiece surface (e.g. :class:`~drake_grind.models.workpiece.Plane`,
        ``Cylinder(R, axis="y")``, :class:`~drake_grind.models.workpiece.BladeSurface`).
    at : tuple of float, optional
        ``(x, y)`` of the origin of ``L`` on the surface, m, in the surface's domain. Default
        ``(0, 0)``.
    tilt_direction : array_like, optional
        A direction in the surface's frame (3-vector) to tilt the wheel along; made tangent.
        Default: the principal direction of the largest ``|curvature|`` there (the x tangent at
        an umbilic, e.g. a plane).
    label : str, optional
        A name for tables and plots. Default from the surface's class.

    Examples
    --------
    >>> from drake_grind.models.workpiece import Cylinder
    >>> s = LocalSurface(Cylinder(0.2, axis="y"))
    >>> round(float(s.height(0.0375, 0.0)) * 1e3, 4)     # mm: the gap h_max at the rim
    3.5471
    """

    def __init__(self, surface: GraphSurface, at=(0.0, 0.0), tilt_direction=None,
                 label: str | None = None):
        if not isinstance(surface, GraphSurface):
            raise ValueError(f"surface must be a GraphSurface, got {type(surface).__name__}")
        xy = check_finite_array("at", at)
        if xy.shape != (2,):
            raise ValueError(f"at must be (x, y) in m, got shape {xy.shape}")
        if not bool(surface.contains(xy[0], xy[1])):
            raise ValueError(f"at = {tuple(xy.tolist())} m is outside the surface's domain "
                             f"x {surface.x_range}, y {surface.y_range}")
        self.surface = surface
        self.at = (float(xy[0]), float(xy[1]))
        p0 = np.asarray(surface.point(*self.at), dtype=float)
        n = np.asarray(surface.normal(*self.at), dtype=float)
        k1, k2, d1, d2 = surface.principal_curvatures(*self.at)
        k1, k2 = float(k1), float(k2)
        if tilt_direction is None:
            t = np.asarray(d1 if abs(k1) >= abs(k2) else d2, dtype=float)
        else:
            t = check_finite_array("tilt_direction", tilt_direction)
            if t.shape != (3,):
                raise ValueError(f"tilt_direction must be a 3-vector, got shape {t.shape}")
        t = t - n * float(t @ n)
        if not np.linalg.norm(t) > 1e-9:
            raise ValueError("tilt_direction must not be parallel to the surface normal")
        ex = t / np.linalg.norm(t)
        ey = np.cross(n, ex)
        self.R_PL = np.column_stack([ex, ey, n])
        self.p_PL = p0
        # The second fundamental form in (x_L, y_L): k1 d1 d1^T + k2 d2 d2^T projected.
        form = k1 * np.outer(d1, d1) + k2 * np.outer(d2, d2)
        self.second_form = (float(ex @ form @ ex), float(ex @ form @ ey), float(ey @ form @ ey))
        #: Normal curvature along x_L, 1/m (positive where concave).
        self.curvature = self.second_form[0]
        self.max_abs_curvature = max(abs(k1), abs(k2))
        self.label = label or type(surface).__name__.lower()

    @property
    def is_flat(self) -> bool:
        """True for a :class:`~drake_grind.models.workpiece.Plane` (a half space in Drake)."""
        return isinstance(self.surface, Plane)

    @property
    def radius(self) -> float:
        """Curvature radius along ``x_L``, m (``inf`` when flat; negative when convex)."""
        return math.inf if self.curvature == 0.0 else 1.0 / self.curvature

    def height(self, x, y) -> np.ndarray:
        """Height ``z_L`` of the surface over ``(x_L, y_L)`` (m, broadcast), m.

        Newton's method on the surface's parameters (the graph's ``x``, ``y``), from the
        tangent-plane guess; converges in a few steps where the surface is a graph over ``L``.
        """
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        ex, ey, ez = self.R_PL.T
        u0, v0 = self.at
        # Tangent-plane guess: p(u, v) - p0 ~ (u - u0) p_u + (v - v0) p_v.
        fx0, fy0 = (float(g) for g in self.surface.gradient(u0, v0))
        a = np.array([[ex[0] + ex[2] * fx0, ex[1] + ex[2] * fy0],
                      [ey[0] + ey[2] * fx0, ey[1] + ey[2] * fy0]])
        ai = np.linalg.inv(a)
        u = u0 + ai[0, 0] * x + ai[0, 1] * y
        v = v0 + ai[1, 0] * x + ai[1, 1] * y
        for _ in range(30):
            d = np.asarray(self.surface.point(u, v)) - self.p_PL
            rx = d @ ex - x
            ry = d @ ey - y
            fx, fy = (np.broadcast_to(g, u.shape) for g in self.surface.gradient(u, v))
            j11, j12 = ex[0] + ex[2] * fx, ex[1] + ex[2] * fy
            j21, j22 = ey[0] + ey[2] * fx, ey[1] + ey[2] * fy
            det = j11 * j22 - j12 * j21
            du = (j22 * rx - j12 * ry) / det
            dv = (j11 * ry - j21 * rx) / det
            u = u - du
            v = v - dv
            if float(np.max(np.abs(du), initial=0.0) + np.max(np.abs(dv), initial=0.0)) < 1e-15:
                break
        d = np.asarray(self.surface.point(u, v)) - self.p_PL
        return d @ ez

    def normal(self, x, y, step: float = 1e-5) -> np.ndarray:
        """Unit outward normal in ``L`` over ``(x_L, y_L)``; shape ``(..., 3)`` (central
        differences of :meth:`height` with ``step``, m)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        hx = (self.height(x + step, y) - self.height(x - step, y)) / (2.0 * step)
        hy = (self.height(x, y + step) - self.height(x, y - step)) / (2.0 * step)
        n = np.stack([-hx, -hy, np.ones_like(hx)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def __repr__(self) -> str:
        return f"LocalSurface({self.label!r}, radius={self.radius!r} m)"


def wheel_rotation(tilt: float) -> np.ndarray:
    """``R_LT = R_y(tilt) R_x(pi)``: the face frame's axes in ``L`` (columns)."""
    t = _check_tilt(tilt)
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0.0, -s], [0.0, -1.0, 0.0], [-s, 0.0, -c]])


def _face_samples(wheel: BowlWheel, n_phi: int = 7200, n_r: int = 16) -> np.ndarray:
    """Points of the face in ``T``: both rims densely (``phi = 0`` and ``pi`` included) and a
    polar grid between."""
    phi = np.arange(n_phi) * (_TWO_PI / n_phi)
    r = np.linspace(wheel.inner_radius, wheel.outer_radius, n_r)
    rr, pp = np.meshgrid(r, phi[:: max(1, n_phi // 720)], indexing="ij")
    rim = np.concatenate([wheel.outer_radius * np.ones_like(phi),
                          wheel.inner_radius * np.ones_like(phi)])
    rims = np.stack([rim * np.cos(np.r_[phi, phi]), rim * np.sin(np.r_[phi, phi])], -1)
    grid = np.stack([(rr * np.cos(pp)).ravel(), (rr * np.sin(pp)).ravel()], -1)
    pts = np.concatenate([rims, grid])
    return np.column_stack([pts, np.zeros(len(pts))])


def touch_height(surface: LocalSurface, wheel: BowlWheel, tilt: float) -> float:
    """Height of the face centre on ``z_L`` at which the tilted face just touches, m.

    With the centre at ``z_c`` the depth of the face's lowest point below the surface is
    ``touch_height - z_c`` (the face moves along ``z_L``; see the module docstring).
    """
    if not isinstance(surface, LocalSurface):
        raise ValueError(f"surface must be a LocalSurface, got {type(surface).__name__}")
    q = _face_samples(wheel) @ wheel_rotation(tilt).T
    return float(np.max(surface.height(q[:, 0], q[:, 1]) - q[:, 2]))


def wheel_pose(surface: LocalSurface, wheel: BowlWheel, tilt: float, penetration: float):
    """``(R_LT, p_LT)``: the face frame in ``L`` for a given ``tilt`` (rad) and ``penetration``
    of the lowest point (m, >= 0)."""
    d = check_nonnegative("penetration", penetration, "m")
    return wheel_rotation(tilt), np.array([0.0, 0.0, touch_height(surface, wheel, tilt) - d])


# ---------------------------------------------------------------------------
# Arcs of load
# ---------------------------------------------------------------------------

def _spans(lo, hi):
    lo = check_finite_array("phi_lo", lo).ravel()
    hi = check_finite_array("phi_hi", hi).ravel()
    if lo.shape != hi.shape:
        raise ValueError(f"phi_lo and phi_hi must have the same shape, got {lo.shape} and "
                         f"{hi.shape}")
    width = hi - lo
    if np.any(width < 0.0) or np.any(width >= _TWO_PI):
        raise ValueError("every element's angular extent phi_hi - phi_lo must be in [0, 2 pi)")
    shift = np.floor(lo / _TWO_PI) * _TWO_PI
    return lo - shift, width


def angular_extent(phi_lo, phi_hi) -> float:
    """Shortest arc holding every interval ``[phi_lo_i, phi_hi_i]`` of the circle, rad.

    ``2 pi`` minus the largest gap between the intervals' union; ``2 pi`` when they cover the
    circle, 0 for no intervals.

    Examples
    --------
    >>> round(math.degrees(angular_extent([math.radians(350)], [math.radians(370)])), 6)
    20.0
    """
    lo, width = _spans(phi_lo, phi_hi)
    if lo.size == 0:
        return 0.0
    order = np.argsort(lo)
    lo, hi = lo[order], lo[order] + width[order]
    # Sweep once around (two turns, to see intervals that wrap past 2 pi).
    starts = np.r_[lo, lo + _TWO_PI]
    ends = np.r_[hi, hi + _TWO_PI]
    reach = np.maximum.accumulate(ends)
    gaps = starts[1:] - reach[:-1]
    largest = float(np.max(gaps[: lo.size], initial=0.0))
    return _TWO_PI - max(largest, 0.0)


def smallest_arc(phi_lo, phi_hi, weights, fraction: float) -> float:
    """Shortest arc of the circle that holds ``fraction`` of the weights, rad.

    Element ``i`` carries ``weights[i]`` spread uniformly over ``[phi_lo[i], phi_hi[i]]``
    (a point when they are equal; it is then given a width of 1e-9 rad). The cumulative load
    along the circle is piecewise linear, so the shortest window has an end at one of the
    intervals' end points; every such window is tried.

    Parameters
    ----------
    phi_lo, phi_hi : array_like
        Angular extent of each element, rad, ``0 <= phi_hi - phi_lo < 2 pi``.
    weights : array_like
        Non-negative loads, any unit, not all zero.
    fraction : float
        ``q`` in ``(0, 1]``; 1 gives :func:`angular_extent` of the loaded elements.

    Returns
    -------
    float
        The arc, rad, in ``[0, 2 pi]``.

    Examples
    --------
    >>> edges = np.linspace(0.0, 2 * math.pi, 361)
    >>> round(math.degrees(smallest_arc(edges[:-1], edges[1:], np.ones(360), 0.9)), 9)
    324.0
    """
    lo, width = _spans(phi_lo, phi_hi)
    w = check_finite_array("weights", weights).ravel()
    if w.shape != lo.shape:
        raise ValueError(f"weights must have one entry per element ({lo.size}), got {w.size}")
    if np.any(w < 0.0):
        raise ValueError("weights must be >= 0")
    q = check_range("fraction", fraction, 0.0, 1.0, low_inclusive=False)
    total = float(w.sum())
    if not total > 0.0:
        raise ValueError("weights must not all be zero")
    keep = w > 0.0
    lo, width, w = lo[keep], np.maximum(width[keep], 1e-9), w[keep]
    if q == 1.0:
        return angular_extent(lo, lo + width)
    # Unrolled density on [0, 4 pi): copies shifted by -2 pi, 0, +2 pi.
    starts = np.concatenate([lo - _TWO_PI, lo, lo + _TWO_PI])
    ends = starts + np.tile(width, 3)
    slope = np.tile(w / width, 3)
    x = np.concatenate([starts, ends])
    ds = np.concatenate([slope, -slope])
    order = np.argsort(x, kind="stable")
    x, ds = x[order], ds[order]
    density = np.cumsum(ds)                       # on [x[k], x[k + 1])
    c = np.concatenate([[0.0], np.cumsum(density[:-1] * np.diff(x))])
    target = q * total
    tol = 1e-12 * total

    def end_from(s_idx):
        """Smallest x with C(x) >= C(x_s) + target, for start events ``s_idx``."""
        goal = c[s_idx] + target - tol
        k = np.searchsorted(c, goal, side="left")
        k = np.clip(k, 1, len(c) - 1)
        dc = c[k] - c[k - 1]
        frac = np.where(dc > 0.0, (goal - c[k - 1]) / np.where(dc > 0.0, dc, 1.0), 1.0)
        return x[k - 1] + np.clip(frac, 0.0, 1.0) * (x[k] - x[k - 1])

    def start_from(e_idx):
        """Largest x with C(x) <= C(x_e) - target, for end events ``e_idx``."""
        goal = c[e_idx] - target + tol
        k = np.searchsorted(c, goal, side="right") - 1
        k = np.clip(k, 0, len(c) - 2)
        dc = c[k + 1] - c[k]
        frac = np.where(dc > 0.0, (goal - c[k]) / np.where(dc > 0.0, dc, 1.0), 0.0)
        return x[k] + np.clip(frac, 0.0, 1.0) * (x[k + 1] - x[k])

    s_idx = np.flatnonzero((x >= 0.0) & (x < _TWO_PI))
    arcs = end_from(s_idx) - x[s_idx]
    e_idx = np.flatnonzero((x > 0.0) & (x <= 2.0 * _TWO_PI))
    s = start_from(e_idx)
    ok = s >= 0.0
    arcs = np.concatenate([arcs, (x[e_idx] - s)[ok]])
    return float(min(max(arcs.min(), 0.0), _TWO_PI))


# ---------------------------------------------------------------------------
# The pressure field
# ---------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class PressureField:
    """A pressure field over the wheel's end face (see the module docstring for definitions).

    Attributes
    ----------
    x, y : numpy.ndarray
        Element centroids on the face, ``(x_T, y_T)``, m.
    pressure : numpy.ndarray
        Mean pressure on each element, Pa, >= 0.
    area : numpy.ndarray
        Element areas on the workpiece surface, m^2.
    phi_lo, phi_hi : numpy.ndarray
        Each element's angular extent on the face, rad (``phi_hi >= phi_lo``).
    force : numpy.ndarray
        ``(3,)`` resultant of ``p n dA`` on the wheel in ``L``, N.
    penetration : float
        ``delta``, depth of the face's lowest point below the surface, m.
    tilt : float
        Tilt of the tool axis from the surface normal, rad.
    polygons : list of numpy.ndarray, optional
        Each element's outline on the face, ``(k, 2)`` in m, for the plot.
    label : str
        What was pressed on what (for tables and plots).
    source : str
        ``"hydroelastic"`` (Drake) or ``"foundation"`` (:func:`foundation_pressure_field`).
    meta : dict
        Anything else worth keeping (modulus, mesh size, ...).
    """

    x: np.ndarray
    y: np.ndarray
    pressure: np.ndarray
    area: np.ndarray
    phi_lo: np.ndarray
    phi_hi: np.ndarray
    force: np.ndarray
    penetration: float
    tilt: float
    polygons: list | None = None
    label: str = ""
    source: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        n = np.asarray(self.pressure).size
        for name in ("x", "y", "area", "phi_lo", "phi_hi"):
            if np.asarray(getattr(self, name)).shape != (n,):
                raise ValueError(f"{name} must have one entry per element ({n}), got shape "
                                 f"{np.asarray(getattr(self, name)).shape}")

    @property
    def normal_force(self) -> float:
        """The resultant's component along ``z_L``, N (what the equilibrium matched)."""
        return float(self.force[2])

    @property
    def load(self) -> np.ndarray:
        """``p A`` of every element, N."""
        return self.pressure * self.area

    @property
    def total_load(self) -> float:
        """``sum(p A)``, N: the integrated pressure (>= :attr:`normal_force`, equal on a plane)."""
        return float(self.load.sum())

    @property
    def contact(self) -> np.ndarray:
        """Mask of the elements that carry pressure (``p > 0``)."""
        return self.pressure > 0.0

    @property
    def contact_area(self) -> float:
        """Area of the elements with ``p > 0``, m^2 (on the workpiece surface)."""
        return float(self.area[self.contact].sum())

    @property
    def peak_pressure(self) -> float:
        """Largest element pressure, Pa."""
        return float(self.pressure.max(initial=0.0))

    @property
    def mean_pressure(self) -> float:
        """``total_load / contact_area``, Pa."""
        a = self.contact_area
        return self.total_load / a if a > 0.0 else 0.0

    def centre_of_pressure(self) -> tuple[float, float]:
        """``(radius, azimuth)`` of the load-weighted centroid on the face, (m, rad)."""
        w = self.load
        if not w.sum() > 0.0:
            raise ValueError("the field carries no load")
        cx, cy = float(w @ self.x / w.sum()), float(w @ self.y / w.sum())
        return math.hypot(cx, cy), math.atan2(cy, cx)

    def load_arc(self, fraction: float = 0.9) -> float:
        """Shortest arc holding ``fraction`` of the load, rad (:func:`smallest_arc`)."""
        return smallest_arc(self.phi_lo, self.phi_hi, self.load, fraction)

    def contact_angle(self) -> float:
        """Shortest arc holding every element, rad (:func:`angular_extent`): the angle of the
        region where the face overlaps the surface, as Drake's contact surface reports it
        (with its zero-pressure elements at the rim walls), comparable with
        :func:`~drake_grind.models.removal_map.contact_angle_from_depth`."""
        m = self.area > 0.0
        return angular_extent(self.phi_lo[m], self.phi_hi[m])

    def footprint(self, spacing: float = 1e-4) -> LoadFootprint:
        """The field as a :class:`~drake_grind.models.removal_map.LoadFootprint`, for a
        pressure-weighted removal map.

        Each element's share of the load is spread evenly along its angular extent, at its
        centroid's radius, on points at most ``spacing`` (m, > 0; default 0.1 mm) apart, so
        that no cell of a removal map finer than the elements is skipped.
        """
        step = check_positive("spacing", spacing, "m")
        w = self.load
        if not w.sum() > 0.0:
            raise ValueError("the field carries no load")
        m = np.flatnonzero(w > 0.0)
        r = np.hypot(self.x[m], self.y[m])
        lo, hi = self.phi_lo[m], self.phi_hi[m]
        n = np.maximum(1, np.ceil(r * (hi - lo) / step).astype(int))
        k = np.repeat(np.arange(m.size), n)
        j = np.arange(k.size) - np.repeat(np.cumsum(n) - n, n)
        phi = lo[k] + (j + 0.5) / n[k] * (hi - lo)[k]
        share = (w[m] / w.sum())[k] / n[k]
        return LoadFootprint(r[k] * np.cos(phi), r[k] * np.sin(phi), share / share.sum(),
                             self.contact_angle(), self.contact_area)

    def radial_extent(self) -> tuple[float, float]:
        """Smallest and largest radius (m) of the loaded elements' outlines (centroids when
        there are no outlines)."""
        m = np.flatnonzero(self.contact)
        if self.polygons is None:
            r = np.hypot(self.x[m], self.y[m])
        else:
            r = np.concatenate([np.hypot(*self.polygons[i].T) for i in m])
        return float(r.min()), float(r.max())


def _cell_polygons(r_edges, phi_edges, mask):
    i, j = np.nonzero(mask)
    out = []
    for a, b in zip(i.tolist(), j.tolist(), strict=True):
        r0, r1 = r_edges[a], r_edges[a + 1]
        p0, p1 = phi_edges[b], phi_edges[b + 1]
        out.append(np.array([[r0 * math.cos(p0), r0 * math.sin(p0)],
                             [r1 * math.cos(p0), r1 * math.sin(p0)],
                             [r1 * math.cos(p1), r1 * math.sin(p1)],
                             [r0 * math.cos(p1), r0 * math.sin(p1)]]))
    return out, np.flatnonzero(mask.ravel())


def foundation_pressure_field(surface: LocalSurface, tilt: float, normal_force: float, *,
                              wheel: BowlWheel | None = None, modulus: float = 1.0e9,
                              foundation_depth: float = 2.5e-3, n_phi: int = 1440,
                              first_cell: float = 5e-6, growth: float = 1.2,
                              law: str = "hydroelastic", rtol: float = 1e-10) -> PressureField:
    """The pressure under the tilted face from the elastic-foundation law, without Drake.

    Each cell of a polar grid of the face (radially graded from both rims, ``n_phi`` angles)
    presses on the surface element it covers (``dA_face / |n . z_T|``) with a pressure set by
    ``d``, the depth of the surface behind the face along the tool axis, and the cell's radius
    ``r``:

    - ``law="hydroelastic"`` (default): ``p = (E / H) min(d, R2 - r, r - R1)``, the limit of
      Drake's field on the ring of :mod:`~drake_grind.models.annulus_mesh` as its mesh is
      refined (the extent is the distance to the ring's boundary, so it falls to zero at the
      rim walls, over a band as wide as the penetration);
    - ``law="winkler"``: ``p = (E / H) d``, the plain elastic foundation, no rim band.

    The penetration is found by Brent's method on the normal force. This is the reference the
    Drake result is checked against: the same law without a mesh.

    Parameters
    ----------
    surface : LocalSurface
        The workpiece.
    tilt : float
        Tilt, rad, in ``[0, pi/4)``.
    normal_force : float
        ``F_n``, N, > 0.
    wheel : BowlWheel, optional
        Default ``BowlWheel()``.
    modulus : float, optional
        ``E``, Pa, > 0. Default 1 GPa (the hydroelastic modulus of
        :mod:`drake_grind.cell.contact_pressure`, where the choice is explained).
    foundation_depth : float, optional
        ``H``, m, > 0. Default 2.5 mm.
    n_phi : int, optional
        Angular cells, >= 36. Default 1440 (0.25 deg).
    first_cell, growth : float, optional
        Radial grading from the rims (m, ratio). Defaults 5 um and 1.2.
    law : {"hydroelastic", "winkler"}, optional
        The pressure law (above). Default "hydroelastic".
    rtol : float, optional
        Relative tolerance on the penetration. Default 1e-10.

    Returns
    -------
    PressureField
        ``source="foundation"`` (``"winkler"`` for that law), cells with ``p > 0`` only
        (with outlines).
    """
    wheel = BowlWheel() if wheel is None else wheel
    if not isinstance(surface, LocalSurface):
        raise ValueError(f"surface must be a LocalSurface, got {type(surface).__name__}")
    tilt = _check_tilt(tilt)
    f_n = check_positive("normal_force", normal_force, "N")
    e = check_positive("modulus", modulus, "Pa")
    h = check_positive("foundation_depth", foundation_depth, "m")
    n_phi = check_int_range("n_phi", n_phi, 36)
    check_choice("law", law, ("hydroelastic", "winkler"))
    r1, r2 = wheel.inner_radius, wheel.outer_radius
    a = graded_stations((r2 - r1) / 2.0, first_cell, growth)
    r_edges = np.concatenate([r1 + a, (r2 - a[::-1])[1:]])
    phi_edges = (np.arange(n_phi + 1) - 0.5) * (_TWO_PI / n_phi)   # a cell centred on phi = 0
    rc = 0.5 * (r_edges[1:] + r_edges[:-1])
    pc = 0.5 * (phi_edges[1:] + phi_edges[:-1])
    rr, pp = np.meshgrid(rc, pc, indexing="ij")
    da_face = (0.5 * np.diff(r_edges**2))[:, None] * np.diff(phi_edges)[None, :]
    q_t = np.stack([rr * np.cos(pp), rr * np.sin(pp), np.zeros_like(rr)], axis=-1)
    rot = wheel_rotation(tilt)
    q = q_t @ rot.T                                     # relative to the face centre, in L
    z_touch = touch_height(surface, wheel, tilt)
    gap = q[..., 2] + z_touch - surface.height(q[..., 0], q[..., 1])   # >= 0 at touch
    n_s = surface.normal(q[..., 0], q[..., 1])
    axis = rot[:, 2]
    cos_s = np.abs(n_s @ axis)
    da_s = da_face / cos_s
    axial_per_vertical = n_s[..., 2] / cos_s           # depth along z_T per depth along z_L
    k_found = e / h

    wall = np.minimum(r2 - rr, rr - r1) if law == "hydroelastic" else np.inf

    def pressures(delta):
        return k_found * np.minimum(np.maximum(delta - gap, 0.0) * axial_per_vertical, wall)

    def force(delta):
        return float(np.sum(pressures(delta) * da_s * n_s[..., 2]))

    lo, hi = 0.0, 1e-7
    while force(hi) < f_n:
        lo, hi = hi, 2.0 * hi
        if hi > 0.5 * h:
            raise ValueError(f"normal_force {f_n!r} N needs a penetration beyond H/2 = "
                             f"{0.5 * h!r} m: modulus {e!r} Pa is too soft for it")
    from scipy.optimize import brentq

    delta = brentq(lambda d: force(d) - f_n, lo, hi, xtol=1e-30, rtol=max(rtol, 4e-16),
                   maxiter=200)
    p = pressures(delta)
    mask = p > 0.0
    polys, flat = _cell_polygons(r_edges, phi_edges, mask)
    dphi = np.diff(phi_edges)[None, :] * np.ones_like(rr)
    fvec = np.array([np.sum(p * da_s * n_s[..., k]) for k in range(3)])
    return PressureField(
        x=rr.ravel()[flat] * np.cos(pp.ravel()[flat]),
        y=rr.ravel()[flat] * np.sin(pp.ravel()[flat]),
        pressure=p.ravel()[flat], area=da_s.ravel()[flat],
        phi_lo=(pp - 0.5 * dphi).ravel()[flat], phi_hi=(pp + 0.5 * dphi).ravel()[flat],
        force=fvec, penetration=float(delta), tilt=tilt, polygons=polys,
        label=surface.label, source="foundation" if law == "hydroelastic" else "winkler",
        meta={"modulus_Pa": e, "foundation_depth_m": h, "cells": int(rr.size)})


# ---------------------------------------------------------------------------
# The sector model and the comparison
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class SectorModel:
    """The paper's Fig. 8 sector for a penetration (uniform load on it).

    Attributes
    ----------
    angle : float
        ``theta_c = contact_angle_from_depth(delta, tilt, R2)``, rad.
    area : float
        ``theta_c (R2^2 - R1^2) / 2``, m^2.
    pressure : float
        ``F_n / area``, Pa.
    load_arc : float
        Shortest arc holding 90 % of its load, ``0.9 theta_c``, rad.
    cop_radius : float
        Radius of its centroid, ``(2/3) (R2^3 - R1^3) / (R2^2 - R1^2) sin(a) / a`` with
        ``a = theta_c / 2``, m (azimuth 0).
    """

    angle: float
    area: float
    pressure: float
    load_arc: float
    cop_radius: float


def sector_model(wheel: BowlWheel, tilt: float, penetration: float,
                 normal_force: float) -> SectorModel:
    """:class:`SectorModel` of ``wheel`` at ``tilt`` (rad), ``penetration`` (m, > 0) and
    ``normal_force`` (N, > 0)."""
    r1, r2 = wheel.inner_radius, wheel.outer_radius
    d = check_positive("penetration", penetration, "m")
    f = check_positive("normal_force", normal_force, "N")
    th = contact_angle_from_depth(d, _check_tilt(tilt), r2)
    area = wheel.contact_area(th)
    half = th / 2.0
    sinc = math.sin(half) / half
    rbar = 2.0 / 3.0 * (r2**3 - r1**3) / (r2**2 - r1**2) * sinc
    return SectorModel(th, area, f / area, 0.9 * th, rbar)


def rim_contact_angle(depth: float, tilt: float, r_outer: float, curvature_x: float = 0.0,
                      curvature_y: float = 0.0) -> float:
    """Arc of the outer rim below a curved surface, around the lowest point, rad.

    :func:`~drake_grind.models.removal_map.contact_angle_from_depth` on a surface with
    normal curvatures ``k_x`` along the tilt direction and ``k_y`` across it (positive where
    concave). The rim point at azimuth ``phi`` sits above the lowest point by
    ``R2 sin(tilt) u + a u (2 - u)`` with ``u = 1 - cos(phi)`` and
    ``a = (k_x cos^2(tilt) - k_y) R2^2 / 2`` (the surface as its osculating paraboloid; the
    ``a`` term is ``R2^2 sin^2(phi) (k_x cos^2 - k_y) / 2``: moving along the rim away from the
    lowest point, a concave ``k_x`` drops the surface away from the face, a concave ``k_y``
    raises it). Setting that to ``depth`` and solving for ``u`` gives ``theta_c = 2 arccos(1 - u)``;
    with ``k_x = k_y = 0`` it is the plane's ``2 arccos(1 - depth / (R2 sin(tilt)))``. On a
    concave cylinder at ``m`` times ``theta_min`` (where ``R2 k_x ~ 2 theta_min``) the plane
    formula over-estimates the angle by about ``sqrt(1 + 2 / m)``. When the far rim is below
    too (``a > 0`` and ``2 R2 sin(tilt) <= depth``: an untilted wheel in a trough touches at
    both ends of the curved diameter), the result is the shortest arc holding both parts of
    the rim, ``2 pi`` minus the gap between them.

    Parameters
    ----------
    depth : float
        Penetration of the lowest point, m, >= 0.
    tilt : float
        Tilt, rad, in ``[0, pi/4)``.
    r_outer : float
        ``R2``, m, > 0.
    curvature_x, curvature_y : float, optional
        ``k_x``, ``k_y``, 1/m. Default 0 (a plane).

    Returns
    -------
    float
        ``theta_c`` in ``[0, 2 pi]``, rad; ``2 pi`` once the whole rim is below.

    Examples
    --------
    >>> round(math.degrees(rim_contact_angle(0.3e-3, math.radians(2.0), 0.0375)), 1)
    79.2
    """
    d = check_nonnegative("depth", depth, "m")
    t = _check_tilt(tilt)
    r2 = check_positive("r_outer", r_outer, "m")
    kx = check_finite_array("curvature_x", curvature_x).item()
    ky = check_finite_array("curvature_y", curvature_y).item()
    if d == 0.0:
        return 0.0
    a = 0.5 * (kx * math.cos(t) ** 2 - ky) * r2 * r2
    b = r2 * math.sin(t) + 2.0 * a
    disc = b * b - 4.0 * a * d
    if disc < 0.0 or b <= 0.0:
        return _TWO_PI
    root = math.sqrt(disc)
    u = 2.0 * d / (b + root)                 # the smaller root of a u^2 - b u + d = 0
    if u >= 2.0:
        return _TWO_PI
    near = math.acos(1.0 - u)
    if a > 0.0 and 2.0 * r2 * math.sin(t) <= d:
        far = math.acos(max(-1.0, 1.0 - (b + root) / (2.0 * a)))   # the larger root
        return _TWO_PI - (far - near)
    return 2.0 * near


def sector_comparison(field: PressureField, wheel: BowlWheel | None = None, *,
                      min_tilt: float | None = None,
                      surface: LocalSurface | None = None) -> dict:
    """One row of the comparison of ``field`` with the sector model (mm, deg, MPa, um).

    Parameters
    ----------
    field : PressureField
        A solved field (hydroelastic or foundation).
    wheel : BowlWheel, optional
        Default ``BowlWheel()``.
    min_tilt : float, optional
        ``theta_min`` of the surface, rad, to report the tilt as a multiple of it.
    surface : LocalSurface, optional
        The workpiece, for ``angle_deg_rim`` (:func:`rim_contact_angle` with its curvatures);
        None gives None there.

    Returns
    -------
    dict
        ``label``, ``tilt_deg``, ``tilt_over_min`` (None without ``min_tilt`` or when it is
        0), ``penetration_um``, ``force_N``; for the field (``*_field``) and the sector
        (``*_sector``): ``area_mm2``, ``angle_deg`` (contact angle), ``arc90_deg``,
        ``cop_radius_mm``, ``cop_azimuth_deg`` (the sector's is 0), ``peak_MPa`` (the
        sector's uniform ``F / A``); ``angle_deg_rim``, the contact angle of
        :func:`rim_contact_angle` (the plane formula with the surface's curvature);
        ``area_ratio`` (sector / field) and ``peak_ratio`` (field / sector);
        ``inner_radius_mm``, the smallest radius the load reaches.
    """
    wheel = BowlWheel() if wheel is None else wheel
    if not isinstance(field, PressureField):
        raise ValueError(f"field must be a PressureField, got {type(field).__name__}")
    s = sector_model(wheel, field.tilt, field.penetration, field.normal_force)
    r_cop, a_cop = field.centre_of_pressure()
    over = None
    if min_tilt is not None and check_nonnegative("min_tilt", min_tilt, "rad") > 0.0:
        over = field.tilt / min_tilt
    peak = field.peak_pressure
    rim = None
    if surface is not None:
        k_xx, _, k_yy = surface.second_form
        rim = math.degrees(rim_contact_angle(field.penetration, field.tilt, wheel.outer_radius,
                                             k_xx, k_yy))
    if r_cop < 1e-3 * wheel.outer_radius:
        a_cop = None                      # a symmetric field: no direction
    return {
        "label": field.label, "source": field.source,
        "tilt_deg": math.degrees(field.tilt), "tilt_over_min": over,
        "penetration_um": field.penetration * 1e6, "force_N": field.normal_force,
        "area_mm2_field": field.contact_area * 1e6, "area_mm2_sector": s.area * 1e6,
        "area_ratio": s.area / field.contact_area,
        "angle_deg_field": math.degrees(field.contact_angle()),
        "angle_deg_sector": math.degrees(s.angle), "angle_deg_rim": rim,
        "arc90_deg_field": math.degrees(field.load_arc(0.9)),
        "arc90_deg_sector": math.degrees(s.load_arc),
        "cop_radius_mm_field": r_cop * 1e3, "cop_radius_mm_sector": s.cop_radius * 1e3,
        "cop_azimuth_deg_field": None if a_cop is None else math.degrees(a_cop),
        "cop_azimuth_deg_sector": 0.0,
        "peak_MPa_field": peak * 1e-6, "peak_MPa_sector": s.pressure * 1e-6,
        "peak_ratio": peak / s.pressure,
        "inner_radius_mm": field.radial_extent()[0] * 1e3,
    }


_TABLE_COLUMNS = (
    ("surface", "label", "{}"),
    ("tilt (deg)", "tilt_deg", "{:.2f}"),
    ("x theta_min", "tilt_over_min", "{:.1f}"),
    ("delta (um)", "penetration_um", "{:.3g}"),
    ("area (mm^2) field / sector", ("area_mm2_field", "area_mm2_sector"), "{:.3g}"),
    ("contact angle (deg) field / sector / with curvature",
     ("angle_deg_field", "angle_deg_sector", "angle_deg_rim"), "{:.1f}"),
    ("90 % load arc (deg) field / sector", ("arc90_deg_field", "arc90_deg_sector"), "{:.1f}"),
    ("CoP radius (mm) field / sector", ("cop_radius_mm_field", "cop_radius_mm_sector"),
     "{:.1f}"),
    ("CoP azimuth (deg)", "cop_azimuth_deg_field", "{:.1f}"),
    ("peak p (MPa) field / sector F/A", ("peak_MPa_field", "peak_MPa_sector"), "{:.3g}"),
)


def comparison_table(rows) -> str:
    """The rows of :func:`sector_comparison` as a Markdown table (mm, deg, um, MPa).

    Examples
    --------
    >>> print(comparison_table([]).splitlines()[0][:30])
    | surface | tilt (deg) | x the
    """
    def cell(row, key, fmt):
        if isinstance(key, tuple):
            return " / ".join(cell(row, k, fmt) for k in key)
        v = row.get(key)
        return "-" if v is None else fmt.format(v)

    head = "| " + " | ".join(c[0] for c in _TABLE_COLUMNS) + " |"
    rule = "|" + "|".join("---" for _ in _TABLE_COLUMNS) + "|"
    body = ["| " + " | ".join(cell(r, k, f) for _, k, f in _TABLE_COLUMNS) + " |" for r in rows]
    return "\n".join([head, rule, *body])


# ---------------------------------------------------------------------------
# Plot (paper Fig. 7b)
# ---------------------------------------------------------------------------

def _wrap(a):
    return (np.asarray(a) + math.pi) % _TWO_PI - math.pi


def plot_pressure_annulus(field: PressureField, wheel: BowlWheel | None = None, *,
                          sector: bool = True, cmap: str = "turbo", title: str | None = None,
                          fig=None):
    """Paper Fig. 7b: the pressure over the wheel's end face, with the sector overlaid.

    Left, the whole face (mm, looking at the face from the workpiece, the lowest point to
    the right); right, the same field unrolled around the contact: azimuth (deg) against the
    distance from the outer rim ``R2 - r`` (mm), where a crescent a fraction of a millimetre
    deep is visible. The sector of :func:`sector_model` (white dashed), the arc holding 90 %
    of the load (black ticks) and the centre of pressure (cross) are drawn on both.

    Parameters
    ----------
    field : PressureField
        The field (with ``polygons``).
    wheel : BowlWheel, optional
        Default ``BowlWheel()``.
    sector : bool, optional
        Overlay the sector. Default True.
    cmap : str, optional
        Colour map of the pressure (MPa). Default "turbo" (like an FE contour plot).
    title : str, optional
        Figure title; default names the field, the tilt and the penetration.
    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into. Default: a new 11 x 4.4 in figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.collections import PolyCollection
    from matplotlib.colors import Normalize

    wheel = BowlWheel() if wheel is None else wheel
    if not isinstance(field, PressureField) or field.polygons is None:
        raise ValueError("field must be a PressureField with polygons")
    fig = check_empty_figure(fig, (11.0, 4.4))
    ax_face, ax_unrolled = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.0, 1.4]})
    r1, r2 = wheel.inner_radius, wheel.outer_radius
    on = np.flatnonzero(field.contact)
    p_mpa = field.pressure[on] * 1e-6
    norm = Normalize(0.0, max(float(p_mpa.max(initial=0.0)), 1e-12))
    polys = [field.polygons[i] for i in on]

    # Face view.
    # Drawn with a thick edge of their own colour: a crescent a tenth of a millimetre deep
    # stays visible on the 75 mm face.
    ax_face.add_collection(PolyCollection([pl * 1e3 for pl in polys], array=p_mpa, cmap=cmap,
                                          norm=norm, edgecolors="face", linewidths=2.0))
    t = np.linspace(0.0, _TWO_PI, 361)
    for r in (r1, r2):
        ax_face.plot(r * 1e3 * np.cos(t), r * 1e3 * np.sin(t), color="0.3", lw=0.8)
    s = None
    if sector and field.penetration > 0.0:
        s = sector_model(wheel, field.tilt, field.penetration, field.normal_force)
        a = np.linspace(-s.angle / 2.0, s.angle / 2.0, 181)
        ring = np.r_[r2 * np.exp(1j * a), r1 * np.exp(1j * a[::-1]), r2 * np.exp(1j * a[:1])]
        ax_face.plot(ring.real * 1e3, ring.imag * 1e3, color="k", ls="--", lw=1.0,
                     label=f"sector {math.degrees(s.angle):.1f} deg")
    rc, ac = field.centre_of_pressure()
    ax_face.plot([rc * 1e3 * math.cos(ac)], [rc * 1e3 * math.sin(ac)], "kx", ms=7,
                 label="centre of pressure")
    lim = r2 * 1e3 * 1.08
    ax_face.set_xlim(-lim, lim)
    ax_face.set_ylim(-lim, lim)
    ax_face.set_aspect("equal")
    ax_face.set_xlabel("x_T (mm), lowest point at +x")
    ax_face.set_ylabel("y_T (mm)")
    ax_face.legend(loc="lower left", fontsize=7)

    # Unrolled view around the contact.
    unrolled = []
    for pl in polys:
        ph = np.arctan2(pl[:, 1], pl[:, 0])
        ph = np.degrees(_wrap(ph[0]) + _wrap(ph - ph[0]))
        unrolled.append(np.column_stack([ph, (r2 - np.hypot(pl[:, 0], pl[:, 1])) * 1e3]))
    ax_unrolled.add_collection(PolyCollection(unrolled, array=p_mpa, cmap=cmap, norm=norm,
                                              edgecolors="none"))
    allpts = np.concatenate(unrolled) if unrolled else np.zeros((1, 2))
    half = max(float(np.abs(allpts[:, 0]).max()), 1.0)
    if s is not None:
        half = max(half, math.degrees(s.angle) / 2.0)
        for sign in (-1, 1):
            ax_unrolled.axvline(sign * math.degrees(s.angle) / 2.0, color="k", ls="--", lw=1.0)
    depth = max(float(allpts[:, 1].max()), 1e-3)
    arc90 = math.degrees(field.load_arc(0.9))
    ax_unrolled.plot([math.degrees(ac)], [(r2 - rc) * 1e3], "kx", ms=7)
    ax_unrolled.set_xlim(-1.1 * half, 1.1 * half)
    ax_unrolled.set_ylim(1.15 * depth, 0.0)
    ax_unrolled.set_xlabel("azimuth phi (deg)")
    ax_unrolled.set_ylabel("R2 - r (mm)")
    ax_unrolled.set_title(f"90 % of the load within {arc90:.1f} deg; the sector (dashed) "
                          f"reaches R2 - r = {(r2 - r1) * 1e3:.0f} mm", fontsize=9)
    fig.colorbar(ax_unrolled.collections[0], ax=ax_unrolled, label="pressure (MPa)")
    if title is None:
        title = (f"{field.label}: tilt {math.degrees(field.tilt):.2f} deg, "
                 f"F_n {field.normal_force:.1f} N, penetration {field.penetration * 1e6:.3g} um, "
                 f"peak {field.peak_pressure * 1e-6:.3g} MPa ({field.source})")
    fig.suptitle(title, fontsize=10)
    return fig



# ---------------------------------------------------------------------------
# What the footprint changes in one pass
# ---------------------------------------------------------------------------

class OnePass(NamedTuple):
    """Result of :func:`one_pass`.

    Attributes
    ----------
    removal_map : RemovalMap
        The map after the pass.
    uniformity : Uniformity
        ``(cv, ground_fraction)`` over ``region``.
    region : tuple of float
        ``(x0, y0, width, height)``, m: between the outer tracks' centre lines, a wheel radius
        in from the tracks' ends.
    track_width : float
        Width across the travel of the cells the first track grinds (more than 0.1 % of its
        deepest cut), at mid-length, m.
    """

    removal_map: RemovalMap
    uniformity: Uniformity
    region: tuple
    track_width: float


def one_pass(*, footprint: LoadFootprint | None = None, contact_angle: float | None = None,
             depth: float | None = None, tilt: float = 0.0, normal_force: float = 16.0,
             tracks: int = 3, spacing: float = PAPER_TRACK_SPACING, length: float = 0.12,
             resolution: float = 0.5e-3, feed_speed: float = PAPER_FEED_SPEED,
             wheel: BowlWheel | None = None) -> OnePass:
    """One zigzag pass over a flat patch with the removal map's sector or a load footprint.

    ``tracks`` straight tracks along x, ``spacing`` apart, ``length`` long, at ``feed_speed``
    and ``normal_force``, one cell per step, the lowest point of the face leading (the map's
    default), the default contact band, no milling marks. The same pass under the sector
    (``contact_angle`` or ``depth``) and under a footprint shows what the footprint changes.
    A crescent at the leading rim cuts a wheel radius ahead of the axis, so the tracks'
    cuts are shifted by ``+-R2`` with the travel; ``region`` is where all of them overlap.

    Parameters
    ----------
    footprint : LoadFootprint, optional
        The load footprint (e.g. ``PressureField.footprint()``); None for the sector.
    contact_angle : float, optional
        The sector's angle, rad, when neither ``footprint`` nor ``depth`` is given. Default
        the map's (pi/2, the job's).
    depth : float, optional
        Penetration for the sector angle of ``contact_angle_from_depth``, m.
    tilt : float, optional
        Tilt, rad (for ``depth``, and the footprint's cos(tilt)). Default 0.
    normal_force : float, optional
        N. Default 16.
    tracks : int, optional
        Number of tracks, >= 2. Default 3.
    spacing, length, resolution, feed_speed : float, optional
        Track spacing (m, default 20 mm, the paper's), track length (m, 0.12), cell (m, 0.5
        mm), feed (m/s, the paper's 0.089).
    wheel : BowlWheel, optional
        Default ``BowlWheel()``.

    Returns
    -------
    OnePass
    """
    wheel = BowlWheel() if wheel is None else wheel
    n = check_int_range("tracks", tracks, 2)
    sp = check_positive("spacing", spacing, "m")
    ln = check_positive("length", length, "m")
    res = check_positive("resolution", resolution, "m")
    v = check_positive("feed_speed", feed_speed, "m/s")
    margin = res * math.ceil((wheel.outer_radius + 5e-3) / res)
    width = res * math.ceil((ln + 2 * margin) / res)
    height = res * math.ceil(((n - 1) * sp + 2 * margin) / res)
    kwargs = {"footprint": footprint}
    if contact_angle is not None:
        kwargs["contact_angle"] = contact_angle
    m = RemovalMap((0.0, 0.0, width, height), res, **kwargs)
    steps = int(round(ln / res))
    dt = res / v
    col = int(np.argmin(np.abs(m.x - (margin + ln / 2))))
    track_width = 0.0
    for k in range(n):
        y = margin + k * sp
        xs = margin + np.arange(steps + 1) * res
        direction = (1.0, 0.0) if k % 2 == 0 else (-1.0, 0.0)
        for x in (xs if k % 2 == 0 else xs[::-1]):
            m.apply((x, y), direction, normal_force, dt, tilt=tilt, feed_speed=v, depth=depth)
        if k == 0:
            cut = m.removal_depth[:, col]
            track_width = float(np.count_nonzero(cut > 1e-3 * cut.max())) * res
    region = (margin + wheel.outer_radius, margin, ln - 2 * wheel.outer_radius, (n - 1) * sp)
    return OnePass(m, m.uniformity(region=region), region, track_width)
