"""Workpiece surfaces as graphs ``z = f(x, y)`` and their curvature zones (paper Sec. 5, Fig. 19).

Every surface here is the graph of a height function over a rectangular domain
of a workpiece frame ``P`` (SI: metres). The material lies BELOW the surface;
the outward normal points to ``+z``-ish, toward the tool::

    p(x, y) = (x, y, f(x, y))
    n(x, y) = (-f_x, -f_y, 1) / W,        W = sqrt(1 + f_x^2 + f_y^2)

Curvature follows from the first and second fundamental forms of the graph::

    I  = [[E, F], [F, G]] = [[1 + f_x^2, f_x f_y], [f_x f_y, 1 + f_y^2]]
    II = [[L, M], [M, N]] = [[f_xx, f_xy], [f_xy, f_yy]] / W

    H = (E N - 2 F M + G L) / (2 (E G - F^2)),   K = (L N - M^2) / (E G - F^2)
    k1, k2 = H +- sqrt(H^2 - K)   (evaluated as the eigenvalues of the shape operator I^-1 II)

Sign convention: with ``n`` pointing out of the material, a curvature is
POSITIVE where the surface bends toward the tool (a concave surface, like the
inside of a bowl or the pressure side of a blade: the wheel's rim touches first,
paper Section 2.2) and NEGATIVE where it bends away (convex). ``k1 >= k2`` BY
VALUE (not by magnitude), so a concave cylinder has ``k1 = 1/R``, ``k2 = 0``
and a convex one ``k1 = 0``, ``k2 = -1/R``.

The paper sorts the blade into three zones by "absolute curvature" (EQUATIONS.md
Section 5). It does not say which curvature; here it is the larger principal
magnitude ``max(|k1|, |k2|)`` (:meth:`GraphSurface.max_abs_curvature`): that is
what decides the wheel's gap and minimum tilt (:mod:`drake_grind.models.contact`) in the
worst direction of feed. The zones, in 1/mm as printed in the paper::

    Zone 1   0.001   to 0.0033   (R 303 mm to 1 m)
    Zone 2   0.00058 to 0.001    (R 1 m to 1.72 m)
    Zone 3   0.00016 to 0.00058  (R 1.72 m to 6.25 m)

Contents: the abstract :class:`GraphSurface`; the analytic :class:`Plane`,
:class:`Cylinder` and :class:`Sphere` (exact curvature, for tests); the
parametric :class:`BladeSurface` filling the paper's 1000 x 680 x 470 mm blade
envelope with all three zones; :func:`zone_of`, :func:`zone_map` and :func:`plot_zones`
(paper Fig. 19b). Measured or CAD heights on a grid are
:class:`~drake_grind.models.height_grid.HeightGridSurface`, in their own module.

All quantities are SI (m, 1/m, rad) except in names ending ``_mm`` / ``_per_mm``
and in the plot, which is drawn in mm.
"""

from __future__ import annotations

import abc
import math

import numpy as np

from drake_grind.validation import (
    check_choice,
    check_finite,
    check_finite_array,
    check_int_range,
    check_positive,
    check_range,
)

__all__ = [
    "CURVATURE_ZONES_PER_MM",
    "GraphSurface",
    "Plane",
    "Cylinder",
    "Sphere",
    "BladeSurface",
    "zone_of",
    "zone_map",
    "plot_zones",
]

#: Curvature zones of the paper's blade (EQUATIONS.md Section 5): zone id -> (low, high) of the
#: absolute curvature ``max(|k1|, |k2|)`` in 1/mm. See :func:`zone_of` for the shared boundaries.
CURVATURE_ZONES_PER_MM = {1: (0.001, 0.0033), 2: (0.00058, 0.001), 3: (0.00016, 0.00058)}

#: Default wheel end-face diameter used to judge a height grid's spacing, m (paper, 75 mm).
_WHEEL_DIAMETER = 0.075


def _xy(x, y):
    """Return ``x``, ``y`` as float arrays broadcast to a common shape."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    return np.broadcast_arrays(x, y)


def _check_interval(name: str, value) -> tuple[float, float]:
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (low, high) in m, got {value!r}") from None
    lo = check_finite(f"{name}[0]", lo)
    hi = check_finite(f"{name}[1]", hi)
    if not hi > lo:
        raise ValueError(f"{name} must have low < high, got ({lo!r}, {hi!r}) m")
    return lo, hi


# ---------------------------------------------------------------------------
# The abstract graph surface
# ---------------------------------------------------------------------------

class GraphSurface(abc.ABC):
    """A workpiece surface ``z = f(x, y)`` over a rectangle of the workpiece frame ``P``.

    Subclasses implement :meth:`height`, :meth:`gradient` and :meth:`hessian`;
    everything else (points, normals, principal curvatures and directions) is
    derived here. All methods are vectorised: ``x`` and ``y`` are floats or
    numpy arrays that broadcast together, and results have their broadcast shape
    (0-d arrays for scalar inputs), with a trailing axis of 3 for vectors.
    Evaluation does not check :meth:`contains`; outside the domain the values are
    whatever the formula or spline gives there.

    Parameters
    ----------
    x_range, y_range : tuple of float
        The domain ``(low, high)`` in x and y, m, ``low < high``.
    """

    def __init__(self, x_range, y_range):
        self._x_range = _check_interval("x_range", x_range)
        self._y_range = _check_interval("y_range", y_range)

    # --- to implement ------------------------------------------------------------------
    @abc.abstractmethod
    def height(self, x, y):
        """Height ``f(x, y)``, m, for ``x``, ``y`` in m."""

    @abc.abstractmethod
    def gradient(self, x, y):
        """First derivatives ``(f_x, f_y)`` (dimensionless) at ``x``, ``y`` in m."""

    @abc.abstractmethod
    def hessian(self, x, y):
        """Second derivatives ``(f_xx, f_xy, f_yy)``, 1/m, at ``x``, ``y`` in m."""

    # --- domain ------------------------------------------------------------------------
    @property
    def x_range(self) -> tuple[float, float]:
        """Domain in x, ``(low, high)``, m."""
        return self._x_range

    @property
    def y_range(self) -> tuple[float, float]:
        """Domain in y, ``(low, high)``, m."""
        return self._y_range

    def contains(self, x, y):
        """Whether ``(x, y)`` (m) lies in the closed domain rectangle; boolean array."""
        x, y = _xy(x, y)
        (x0, x1), (y0, y1) = self._x_range, self._y_range
        return (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)

    # --- geometry ----------------------------------------------------------------------
    def point(self, x, y):
        """Surface point ``(x, y, f(x, y))`` in ``P``, m; shape ``(..., 3)``."""
        x, y = _xy(x, y)
        return np.stack([x, y, np.broadcast_to(self.height(x, y), x.shape)], axis=-1)

    def normal(self, x, y):
        """Unit outward normal ``(-f_x, -f_y, 1) / sqrt(1 + f_x^2 + f_y^2)``; shape ``(..., 3)``."""
        x, y = _xy(x, y)
        fx, fy = (np.broadcast_to(g, x.shape) for g in self.gradient(x, y))
        w = np.sqrt(1.0 + fx * fx + fy * fy)
        return np.stack([-fx / w, -fy / w, 1.0 / w], axis=-1)

    def _forms(self, x, y):
        """Fundamental forms: ``E, F, G, L, M, N`` and the derivatives (all broadcast)."""
        x, y = _xy(x, y)
        fx, fy = (np.broadcast_to(g, x.shape) for g in self.gradient(x, y))
        fxx, fxy, fyy = (np.broadcast_to(h, x.shape) for h in self.hessian(x, y))
        w = np.sqrt(1.0 + fx * fx + fy * fy)
        e, f, g = 1.0 + fx * fx, fx * fy, 1.0 + fy * fy
        return (e, f, g, fxx / w, fxy / w, fyy / w), (fx, fy)

    @staticmethod
    def _hr(e, f, g, l_, m, n):
        """Mean curvature ``H`` and half-gap ``r = (k1 - k2) / 2 >= 0``, from the shape operator.

        ``S = I^-1 II`` has eigenvalues ``H +- r`` with
        ``r = sqrt(((s11 - s22) / 2)^2 + s12 s21)``; this form keeps ``r`` accurate
        to rounding at an umbilic, where ``sqrt(H^2 - K)`` would lose half the digits.
        """
        det = e * g - f * f
        s11 = (g * l_ - f * m) / det
        s12 = (g * m - f * n) / det
        s21 = (e * m - f * l_) / det
        s22 = (e * n - f * m) / det
        h = 0.5 * (s11 + s22)
        q = 0.5 * (s11 - s22)
        return h, np.sqrt(np.maximum(q * q + s12 * s21, 0.0))

    def mean_curvature(self, x, y):
        """Mean curvature ``H = (k1 + k2) / 2``, 1/m (positive where concave, see module doc)."""
        forms, _ = self._forms(x, y)
        return self._hr(*forms)[0]

    def gaussian_curvature(self, x, y):
        """Gaussian curvature ``K = k1 k2``, 1/m^2."""
        e, f, g, l_, m, n = self._forms(x, y)[0]
        return (l_ * n - m * m) / (e * g - f * f)

    def principal_curvatures(self, x, y):
        """Principal curvatures and directions at ``(x, y)``.

        Parameters
        ----------
        x, y : float or array_like
            Coordinates in ``P``, m (broadcast together).

        Returns
        -------
        k1, k2 : numpy.ndarray
            Principal curvatures, 1/m, ordered ``k1 >= k2`` BY VALUE; positive
            where the surface is concave (bends toward the outward normal).
        d1, d2 : numpy.ndarray
            Unit principal directions in ``P``, shape ``(..., 3)``, tangent to
            the surface. ``d1`` (of ``k1``) is oriented with a non-negative x
            component (non-negative y component where its x component is 0);
            ``d2 = n x d1``, so ``(d1, d2, n)`` is a right-handed orthonormal
            frame. At an umbilic (``k1 == k2``, e.g. a plane or a sphere) every
            tangent is principal and ``d1`` is the x tangent ``(1, 0, f_x)``
            normalised.
        """
        (e, f, g, l_, m, n), (fx, fy) = self._forms(x, y)
        h, r = self._hr(e, f, g, l_, m, n)
        k1, k2 = h + r, h - r
        # Null vector (du, dv) of II - k1 I: either row gives one; take the better conditioned.
        a, b, c = l_ - k1 * e, m - k1 * f, n - k1 * g
        use_first = np.hypot(a, b) >= np.hypot(b, c)
        du = np.where(use_first, -b, c)
        dv = np.where(use_first, a, -b)
        umbilic = (k1 - k2) <= 1e-10 * (np.abs(k1) + np.abs(k2))
        du = np.where(umbilic, 1.0, du)
        dv = np.where(umbilic, 0.0, dv)
        d1 = np.stack([du, dv, du * fx + dv * fy], axis=-1)
        d1 /= np.linalg.norm(d1, axis=-1, keepdims=True)
        sx, sy = d1[..., 0], d1[..., 1]
        flip = (sx < 0.0) | ((np.abs(sx) <= 1e-12) & (sy < 0.0))
        d1 = np.where(flip[..., None], -d1, d1)
        w = np.sqrt(1.0 + fx * fx + fy * fy)
        nrm = np.stack([-fx / w, -fy / w, 1.0 / w], axis=-1)
        d2 = np.cross(nrm, d1)
        return k1, k2, d1, d2

    def max_abs_curvature(self, x, y):
        """The "absolute curvature" of the paper's zones: ``max(|k1|, |k2|)``, 1/m.

        The larger principal magnitude, ``|H| + (k1 - k2) / 2``: the tightest
        bend in any direction, which sets the wheel's worst-case gap and tilt
        (:func:`drake_grind.models.contact.min_tilt_angle` with ``R = 1/k``).
        """
        forms, _ = self._forms(x, y)
        h, r = self._hr(*forms)
        return np.abs(h) + r

    def kernel_params(self):
        """``(kind, params)`` for the compiled contact kernel
        (:mod:`drake_grind.models.wheel_contact`), or None (the numpy path)."""
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}(x_range={self._x_range}, y_range={self._y_range})"


# ---------------------------------------------------------------------------
# Analytic surfaces (exact curvature, for tests)
# ---------------------------------------------------------------------------

class Plane(GraphSurface):
    """The plane ``z = offset + slope_x x + slope_y y``; curvature 0 everywhere.

    Parameters
    ----------
    slope_x, slope_y : float, optional
        Slopes ``dz/dx``, ``dz/dy`` (dimensionless). Default 0 (horizontal).
    offset : float, optional
        Height at the origin, m. Default 0.
    x_range, y_range : tuple of float, optional
        Domain, m. Default ``(-0.5, 0.5)`` each.
    """

    def __init__(self, slope_x: float = 0.0, slope_y: float = 0.0, offset: float = 0.0,
                 x_range=(-0.5, 0.5), y_range=(-0.5, 0.5)):
        super().__init__(x_range, y_range)
        self.slope_x = check_finite("slope_x", slope_x)
        self.slope_y = check_finite("slope_y", slope_y)
        self.offset = check_finite("offset", offset)

    def kernel_params(self):
        return 0, np.array([self.slope_x, self.slope_y, self.offset])

    def height(self, x, y):
        x, y = _xy(x, y)
        return self.offset + self.slope_x * x + self.slope_y * y

    def gradient(self, x, y):
        x, _ = _xy(x, y)
        return np.full(x.shape, self.slope_x), np.full(x.shape, self.slope_y)

    def hessian(self, x, y):
        x, _ = _xy(x, y)
        z = np.zeros(x.shape)
        return z, z.copy(), z.copy()


class Cylinder(GraphSurface):
    """A circular cylinder of radius ``R`` as a graph; its lowest (highest) line is ``z = 0``.

    With ``axis='x'`` the cylinder's axis is parallel to x and, writing
    ``v = y`` (``v = x`` for ``axis='y'``)::

        concave:  z =  R - sqrt(R^2 - v^2)   (a trough: k1 = +1/R across the axis, k2 = 0)
        convex:   z = -R + sqrt(R^2 - v^2)   (a ridge:  k1 = 0 along the axis, k2 = -1/R)

    Parameters
    ----------
    radius : float
        ``R``, m, > 0.
    axis : {'x', 'y'}, optional
        Direction of the cylinder's axis. Default ``'x'``.
    concave : bool, optional
        True (default) for the trough (material outside the cylinder, tool
        inside it), False for the ridge.
    x_range, y_range : tuple of float, optional
        Domain, m. Default ``(-R/2, R/2)`` each. Across the axis the domain must
        stay strictly inside ``|v| < R`` (the graph is vertical at ``|v| = R``).
    """

    def __init__(self, radius: float, axis: str = "x", concave: bool = True,
                 x_range=None, y_range=None):
        r = check_positive("radius", radius, "m")
        self.radius = r
        self.axis = check_choice("axis", axis, ("x", "y"))
        self.concave = bool(concave)
        half = (-r / 2.0, r / 2.0)
        super().__init__(half if x_range is None else x_range,
                         half if y_range is None else y_range)
        name, rng = ("y_range", self.y_range) if self.axis == "x" else ("x_range", self.x_range)
        far = max(abs(rng[0]), abs(rng[1]))
        if not far < r:
            raise ValueError(f"{name} must lie inside (-radius, radius) = ({-r!r}, {r!r}) m across "
                             f"the cylinder's axis, got {rng} m")
        self._s = 1.0 if self.concave else -1.0

    def kernel_params(self):
        return 1, np.array([self.radius, 0.0 if self.axis == "x" else 1.0, self._s])

    def _v(self, x, y):
        x, y = _xy(x, y)
        return (y if self.axis == "x" else x), x

    def height(self, x, y):
        v, _ = self._v(x, y)
        r = self.radius
        return self._s * (v * v) / (r + np.sqrt(r * r - v * v))   # = s (R - sqrt(R^2 - v^2))

    def gradient(self, x, y):
        v, _ = self._v(x, y)
        q = np.sqrt(self.radius**2 - v * v)
        dv = self._s * v / q
        zero = np.zeros(v.shape)
        return (zero, dv) if self.axis == "x" else (dv, zero)

    def hessian(self, x, y):
        v, _ = self._v(x, y)
        r = self.radius
        q = np.sqrt(r * r - v * v)
        dvv = self._s * r * r / q**3
        zero = np.zeros(v.shape)
        return (zero, zero.copy(), dvv) if self.axis == "x" else (dvv, zero.copy(), zero)


class Sphere(GraphSurface):
    """A sphere of radius ``R`` as a graph, touching ``z = 0`` at the origin; ``k1 = k2 = +-1/R``.

    ::

        concave:  z =  R - sqrt(R^2 - x^2 - y^2)   (a bowl, k = +1/R)
        convex:   z = -R + sqrt(R^2 - x^2 - y^2)   (a dome, k = -1/R)

    Parameters
    ----------
    radius : float
        ``R``, m, > 0.
    concave : bool, optional
        True (default) for the bowl, False for the dome.
    x_range, y_range : tuple of float, optional
        Domain, m. Default ``(-R/2, R/2)`` each; every corner must lie strictly
        inside the circle ``x^2 + y^2 < R^2``.
    """

    def __init__(self, radius: float, concave: bool = True, x_range=None, y_range=None):
        r = check_positive("radius", radius, "m")
        self.radius = r
        self.concave = bool(concave)
        half = (-r / 2.0, r / 2.0)
        super().__init__(half if x_range is None else x_range,
                         half if y_range is None else y_range)
        fx = max(abs(v) for v in self.x_range)
        fy = max(abs(v) for v in self.y_range)
        if not math.hypot(fx, fy) < r:
            raise ValueError(f"x_range {self.x_range} m and y_range {self.y_range} m reach "
                             f"{math.hypot(fx, fy)!r} m from the axis; every corner must lie "
                             f"inside radius = {r!r} m")
        self._s = 1.0 if self.concave else -1.0

    def kernel_params(self):
        return 2, np.array([self.radius, self._s])

    def height(self, x, y):
        x, y = _xy(x, y)
        r = self.radius
        rho2 = x * x + y * y
        return self._s * rho2 / (r + np.sqrt(r * r - rho2))

    def gradient(self, x, y):
        x, y = _xy(x, y)
        q = np.sqrt(self.radius**2 - x * x - y * y)
        return self._s * x / q, self._s * y / q

    def hessian(self, x, y):
        x, y = _xy(x, y)
        r2 = self.radius**2
        q3 = np.sqrt(r2 - x * x - y * y) ** 3
        return (self._s * (r2 - y * y) / q3, self._s * x * y / q3, self._s * (r2 - x * x) / q3)


# ---------------------------------------------------------------------------
# The parametric blade
# ---------------------------------------------------------------------------

class BladeSurface(GraphSurface):
    """A turbine-blade-like surface filling the paper's 1000 x 680 x 470 mm envelope.

    Coordinates in ``P``: ``x`` in ``[0, length]`` runs along the blade from the
    HUB (``x = 0``, thick and strongly curved) to the TIP EDGE (``x = length``,
    the free end, gently curved: Zones 2 and 3, where the paper's 200 x 300 mm
    patch lies, :meth:`paper_patch`); ``y`` in ``[0, chord]`` runs across the
    chord from the leading edge (``y = 0``) to the trailing edge. The surface is
    the concave (pressure) side, the sum of four smooth terms::

        f = y tan(theta(x))                              twist of the chord line
          + c(x) (y - y_c)^2 / 2                         camber along the chord
          + a(x) l^2 exp(-y / l)                         tighter bend at the leading edge
          + t exp(-x / lambda_h)                         thicker hub

        theta(x) = theta_hub + (theta_tip - theta_hub) x / length
        c(x)     = c_tip + (c_hub - c_tip) exp(-x / lambda_c)
        a(x)     = a_le exp(-x / lambda_c)

    All derivatives are analytic. The defaults were tuned (by evaluating
    :func:`zone_map`) so that heights span about 0.48 m (0.02 m to 0.50 m) and
    the absolute curvature ``max(|k1|, |k2|)`` spans about 0.00041 to 0.0031
    1/mm, splitting the surface area roughly 30 % Zone 1 (hub and leading
    edge), 36 % Zone 2, 34 % Zone 3 (beyond about x = 0.6 m, including the tip edge),
    with nothing outside the three zones.

    Parameters
    ----------
    length : float, optional
        Extent in x (hub to tip edge), m. Default 1.0 m (paper).
    chord : float, optional
        Extent in y (leading to trailing edge), m. Default 0.68 m (paper).
    twist_hub, twist_tip : float, optional
        Chord-line angle ``theta`` at the hub and at the tip edge, rad, in
        ``(-pi/2, pi/2)``. Defaults 26 deg and 14 deg (a 12 deg twist).
    camber_hub, camber_tip : float, optional
        Camber curvature ``c = d^2 f / dy^2`` of the camber term at the hub and
        far from it, 1/m, >= 0. Defaults 2.2 1/m and 0.25 1/m.
    camber_decay : float, optional
        ``lambda_c``, the length over which camber and leading-edge bend decay
        from the hub, m, > 0. Default 0.35 m.
    camber_center : float, optional
        ``y_c``, where the camber term is lowest, m, in ``[0, chord]``. Default
        ``chord / 2``.
    leading_edge_curvature : float, optional
        ``a_le``, the extra ``f_yy`` at the leading edge of the hub, 1/m, >= 0.
        Default 1.5 1/m.
    leading_edge_width : float, optional
        ``l``, the width over which that extra bend decays across the chord, m,
        > 0. Default 0.06 m.
    hub_thickness : float, optional
        ``t``, the extra height at the hub, m, >= 0. Default 0.04 m.
    hub_decay : float, optional
        ``lambda_h``, the length over which the hub thickening fades, m, > 0.
        Default 0.12 m.
    """

    #: Size of the paper's ground patch, (along x, along y), m: 200 x 300 mm (Section 5).
    PAPER_PATCH_SIZE = (0.200, 0.300)
    #: Gap between the paper patch and the tip edge, m (an assumption: "near the tip edge").
    PAPER_PATCH_TIP_MARGIN = 0.020

    def __init__(self, length: float = 1.0, chord: float = 0.68,
                 twist_hub: float = math.radians(26.0), twist_tip: float = math.radians(14.0),
                 camber_hub: float = 2.2, camber_tip: float = 0.25, camber_decay: float = 0.35,
                 camber_center: float | None = None, leading_edge_curvature: float = 1.5,
                 leading_edge_width: float = 0.06, hub_thickness: float = 0.04,
                 hub_decay: float = 0.12):
        self.length = check_positive("length", length, "m")
        self.chord = check_positive("chord", chord, "m")
        super().__init__((0.0, self.length), (0.0, self.chord))
        half_pi = math.pi / 2.0
        self.twist_hub = check_range("twist_hub", twist_hub, -half_pi, half_pi, "rad",
                                     low_inclusive=False, high_inclusive=False)
        self.twist_tip = check_range("twist_tip", twist_tip, -half_pi, half_pi, "rad",
                                     low_inclusive=False, high_inclusive=False)
        self.camber_hub = check_range("camber_hub", camber_hub, 0.0, math.inf, "1/m")
        self.camber_tip = check_range("camber_tip", camber_tip, 0.0, math.inf, "1/m")
        self.camber_decay = check_positive("camber_decay", camber_decay, "m")
        self.camber_center = (self.chord / 2.0 if camber_center is None else
                              check_range("camber_center", camber_center, 0.0, self.chord, "m"))
        self.leading_edge_curvature = check_range("leading_edge_curvature",
                                                  leading_edge_curvature, 0.0, math.inf, "1/m")
        self.leading_edge_width = check_positive("leading_edge_width", leading_edge_width, "m")
        self.hub_thickness = check_range("hub_thickness", hub_thickness, 0.0, math.inf, "m")
        self.hub_decay = check_positive("hub_decay", hub_decay, "m")

    def paper_patch(self) -> tuple[float, float, float, float]:
        """The paper's 200 x 300 mm ground patch near the tip edge, ``(x0, y0, width, height)``, m.

        ``width`` (0.2 m) runs along x, ``height`` (0.3 m) along y, parallel to
        the tip edge; the patch ends :attr:`PAPER_PATCH_TIP_MARGIN` (20 mm)
        short of the tip edge and is centred on the chord. With the default
        blade it is ``(0.78, 0.19, 0.2, 0.3)`` and lies in Zone 3 (about
        0.00042 to 0.00051 1/mm).
        """
        w, h = self.PAPER_PATCH_SIZE
        if w + self.PAPER_PATCH_TIP_MARGIN > self.length or h > self.chord:
            raise ValueError(f"the paper patch ({w} x {h} m, {self.PAPER_PATCH_TIP_MARGIN} m from "
                             f"the tip) does not fit a blade of length {self.length} m and chord "
                             f"{self.chord} m")
        x0 = self.length - self.PAPER_PATCH_TIP_MARGIN - w
        y0 = (self.chord - h) / 2.0
        return (x0, y0, w, h)

    def kernel_params(self):
        w = (self.twist_tip - self.twist_hub) / self.length
        return 3, np.array([self.twist_hub, w, self.camber_tip,
                            self.camber_hub - self.camber_tip, self.camber_decay,
                            self.camber_center, self.leading_edge_curvature,
                            self.leading_edge_width, self.hub_thickness, self.hub_decay])

    # The terms and their derivatives, shared by height/gradient/hessian.
    def _terms(self, x, y):
        x, y = _xy(x, y)
        w = (self.twist_tip - self.twist_hub) / self.length
        t = np.tan(self.twist_hub + w * x)
        s = 1.0 + t * t
        e = np.exp(-x / self.camber_decay)
        lc = self.camber_decay
        dc = self.camber_hub - self.camber_tip
        c = self.camber_tip + dc * e
        el = np.exp(-y / self.leading_edge_width)
        eh = np.exp(-x / self.hub_decay)
        return x, y, w, t, s, e, lc, dc, c, el, eh

    def height(self, x, y):
        x, y, w, t, s, e, lc, dc, c, el, eh = self._terms(x, y)
        d = y - self.camber_center
        ll = self.leading_edge_width
        a = self.leading_edge_curvature * e
        return y * t + 0.5 * c * d * d + a * ll * ll * el + self.hub_thickness * eh

    def gradient(self, x, y):
        x, y, w, t, s, e, lc, dc, c, el, eh = self._terms(x, y)
        d = y - self.camber_center
        ll = self.leading_edge_width
        a = self.leading_edge_curvature * e
        a_x = -a / lc
        c_x = -dc * e / lc
        fx = (y * w * s + 0.5 * c_x * d * d + a_x * ll * ll * el
              - self.hub_thickness / self.hub_decay * eh)
        fy = t + c * d - a * ll * el
        return fx, fy

    def hessian(self, x, y):
        x, y, w, t, s, e, lc, dc, c, el, eh = self._terms(x, y)
        d = y - self.camber_center
        ll = self.leading_edge_width
        a = self.leading_edge_curvature * e
        a_x, a_xx = -a / lc, a / (lc * lc)
        c_x, c_xx = -dc * e / lc, dc * e / (lc * lc)
        fxx = (y * 2.0 * w * w * t * s + 0.5 * c_xx * d * d + a_xx * ll * ll * el
               + self.hub_thickness / self.hub_decay**2 * eh)
        fxy = w * s + c_x * d - a_x * ll * el
        fyy = c + a * el
        return fxx, fxy, fyy


# ---------------------------------------------------------------------------
# Zones
# ---------------------------------------------------------------------------

def zone_of(abs_curvature_per_m):
    """Curvature zone of each absolute curvature (EQUATIONS.md Section 5).

    In 1/mm (``k_mm = k / 1000``)::

        0   k_mm <  0.00016              (nearly flat, below Zone 3)
        3   0.00016 <= k_mm < 0.00058
        2   0.00058 <= k_mm < 0.001
        1   0.001   <= k_mm <= 0.0033
        4   k_mm >  0.0033               (above Zone 1)

    A shared boundary belongs to the more curved zone.

    Parameters
    ----------
    abs_curvature_per_m : float or array_like
        Absolute curvature (e.g. :meth:`GraphSurface.max_abs_curvature`), 1/m,
        finite and >= 0.

    Returns
    -------
    numpy.ndarray of int
        Zone ids, same shape as the input.
    """
    k = check_finite_array("abs_curvature_per_m", abs_curvature_per_m)
    if np.any(k < 0.0):
        i = int(np.flatnonzero(k.ravel() < 0.0)[0])
        raise ValueError(f"abs_curvature_per_m must be >= 0 1/m; entry {i} is "
                         f"{float(k.ravel()[i])!r} 1/m")
    k_mm = k * 1e-3
    z1, z2, z3 = (CURVATURE_ZONES_PER_MM[i] for i in (1, 2, 3))
    return np.select([k_mm < z3[0], k_mm < z2[0], k_mm < z1[0], k_mm <= z1[1]],
                     [0, 3, 2, 1], default=4).astype(int)


def zone_map(surface: GraphSurface, nx: int = 200, ny: int = 136) -> dict:
    """Absolute curvature and zones of ``surface`` on a cell-centred grid over its domain.

    The domain is cut into ``nx`` x ``ny`` equal cells and every quantity is
    sampled at the cell centres (midpoint rule). Area fractions are of the
    SURFACE area, each cell weighted by ``sqrt(1 + f_x^2 + f_y^2) dx dy``.

    Parameters
    ----------
    surface : GraphSurface
        The surface.
    nx, ny : int, optional
        Cells in x and y, >= 2. Defaults 200 and 136 (5 mm cells on the
        default blade).

    Returns
    -------
    dict
        ``"x"``, ``"y"``: cell centres, m, shape ``(ny, nx)`` (``meshgrid``
        order: rows are y); ``"abs_curvature_per_mm"``: ``max(|k1|, |k2|)`` in
        1/mm, ``(ny, nx)``; ``"zone"``: zone ids of :func:`zone_of`, ``(ny, nx)``;
        ``"area_fraction"``: ``{zone id: fraction}`` for ids 0 to 4 (summing to
        1); ``"area"``: total surface area, m^2.
    """
    if not isinstance(surface, GraphSurface):
        raise ValueError(f"surface must be a GraphSurface, got {type(surface).__name__}")
    nx = check_int_range("nx", nx, 2)
    ny = check_int_range("ny", ny, 2)
    (x0, x1), (y0, y1) = surface.x_range, surface.y_range
    dx, dy = (x1 - x0) / nx, (y1 - y0) / ny
    xg, yg = np.meshgrid(x0 + (np.arange(nx) + 0.5) * dx, y0 + (np.arange(ny) + 0.5) * dy)
    kabs = surface.max_abs_curvature(xg, yg)
    zone = zone_of(kabs)
    fx, fy = surface.gradient(xg, yg)
    da = np.sqrt(1.0 + fx * fx + fy * fy) * dx * dy
    area = float(da.sum())
    frac = {i: float(da[zone == i].sum() / area) for i in range(5)}
    return {"x": xg, "y": yg, "abs_curvature_per_mm": kabs * 1e-3, "zone": zone,
            "area_fraction": frac, "area": area}


def plot_zones(surface: GraphSurface, nx: int = 200, ny: int = 136, patch=None, path_xy=None,
               fig=None):
    """Map of the absolute curvature and its zones, like the paper's Fig. 19b (axes in mm).

    A filled contour map of ``max(|k1|, |k2|)`` in 1/mm, the zone boundaries
    (0.00016, 0.00058, 0.001, 0.0033 1/mm) as labelled black contour lines, a
    "Zone k" label deep inside each zone present, the patch rectangle and an
    optional path. Built on :class:`matplotlib.figure.Figure` directly (no pyplot
    state) unless ``fig`` is given; nothing is shown.

    Parameters
    ----------
    surface : GraphSurface
        The surface.
    nx, ny : int, optional
        Sampling cells, as in :func:`zone_map`.
    patch : tuple of float, optional
        ``(x0, y0, width, height)`` in m, e.g. :meth:`BladeSurface.paper_patch`;
        drawn as a red rectangle.
    path_xy : array_like, optional
        Tool path ``(N, 2)`` of ``x, y`` in m, drawn as a polyline.
    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into. Default: a new 8 x 5 in figure.

    Returns
    -------
    matplotlib.figure.Figure
        One axes (x, y in mm) with a colour bar (1/mm).
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle
    from scipy.ndimage import distance_transform_edt

    zm = zone_map(surface, nx, ny)
    if fig is None:
        fig = Figure(figsize=(8.0, 5.0), layout="constrained")
    elif not isinstance(fig, Figure):
        raise ValueError(f"fig must be a matplotlib Figure or None, got {type(fig).__name__}")
    elif fig.axes:
        raise ValueError(f"fig must be empty, it already has {len(fig.axes)} axes")
    ax = fig.subplots()
    xm, ym, k = zm["x"] * 1e3, zm["y"] * 1e3, zm["abs_curvature_per_mm"]
    cf = ax.contourf(xm, ym, k, levels=24, cmap="viridis")
    fig.colorbar(cf, ax=ax, label="absolute curvature max(|k1|, |k2|) (1/mm)")
    bounds = sorted({lo for lo, _ in CURVATURE_ZONES_PER_MM.values()}
                    | {hi for _, hi in CURVATURE_ZONES_PER_MM.values()})
    inside = [b for b in bounds if k.min() < b < k.max()]
    if inside:
        cs = ax.contour(xm, ym, k, levels=inside, colors="k", linewidths=1.2)
        ax.clabel(cs, fmt=lambda v: f"{v:g}", fontsize=8)
    for zid in (1, 2, 3):
        mask = zm["zone"] == zid
        if not mask.any():
            continue
        depth = distance_transform_edt(np.pad(mask, 1))[1:-1, 1:-1]
        i, j = np.unravel_index(int(np.argmax(depth)), mask.shape)
        ax.text(xm[i, j], ym[i, j], f"Zone {zid}", ha="center", va="center", fontsize=10,
                color="w", weight="bold")
    if patch is not None:
        try:
            px, py, pw, ph = (float(v) for v in patch)
        except (TypeError, ValueError):
            raise ValueError(f"patch must be (x0, y0, width, height) in m, got {patch!r}") from None
        ax.add_patch(Rectangle((px * 1e3, py * 1e3), pw * 1e3, ph * 1e3, fill=False,
                               edgecolor="r", linewidth=1.8, label="patch"))
    if path_xy is not None:
        p = check_finite_array("path_xy", path_xy)
        if p.ndim != 2 or p.shape[1] != 2:
            raise ValueError(f"path_xy must have shape (N, 2) (x, y in m), got {p.shape}")
        ax.plot(p[:, 0] * 1e3, p[:, 1] * 1e3, color="w", lw=0.9, label="path")
    if patch is not None or path_xy is not None:
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_aspect("equal")
    fr = zm["area_fraction"]
    ax.set_title("Curvature zones: " + ", ".join(f"Zone {i} {100 * fr[i]:.0f} %"
                                                for i in (1, 2, 3)))
    return fig
