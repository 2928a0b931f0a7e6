"""Material removal on a patch as a height map (paper Section 2, Figs. 1 and 8, Eq. 4; Section 5).

The patch is a rectangle ``(x0, y0, width, height)`` in its own local frame:
``x``, ``y`` lie on the nominal (design) surface and ``h(x, y)`` is the height
of the material still standing above it, m. Positive ``h`` is material still to
remove; negative ``h`` is over-grinding (material removed below the design
surface); it is kept and reported (:meth:`RemovalMap.min_height`), never
clamped.

Milling marks (paper Fig. 1)
----------------------------
A ball- or bull-nose mill of radius ``r`` stepping over by ``W`` leaves
concave circular grooves separated by sharp cusps. Across the grooves, with
``u`` the distance from the nearest groove bottom (``|u| <= W/2``)::

    h(u) = r - sqrt(r^2 - u^2),     r = W^2 / (8 H) + H / 2

so that ``h = 0`` at the groove bottoms (the nominal surface) and ``h = H`` at
the cusps: the cusp ("scallop") height of a step-over ``W`` is
``r - sqrt(r^2 - W^2/4) = H``. A groove is narrower the nearer its bottom, as
the paper says. Grinding flattens the cusps; the remaining grooves have a
smaller ``H`` and a narrower ``W`` (Fig. 1c). The mean material height over a
pitch is ``r - (a sqrt(r^2 - a^2) + r^2 asin(a / r)) / W`` with ``a = W/2``
(about ``H/3``), the volume per unit area that removing the marks takes.

Removal (paper Eq. 4, EQUATIONS.md Section 2.3)
-----------------------------------------------
Each :meth:`RemovalMap.apply` step removes, from every cell ``i`` in contact::

    dh_i = K_p * P * v_i * dt * w_i,     P = F_n / A_c,     v_i = 2 pi n r_i + v_f

``w_i`` is the fraction of the cell under the wheel's contact sector,
``A_c = sum(w_i) * cell_area`` over the cells in contact, ``r_i`` the distance
of the cell centre from the wheel axis, ``n`` the spin (rev/s) and ``v_f`` the
feed (the scalar sum of EQUATIONS.md; the feed is below 0.5 % of the spin
speed here). The pressure is uniform over the contact, as the paper's pressure
simulation (Fig. 7b) suggests. The removed volume per step is therefore
exactly ``K_p F_n <v> dt`` whatever the contact (for a sector inside the
patch), with ``<v>`` the weighted mean speed over it. With a contact band
(below) a step is split into sub-steps at which the contact set is
re-evaluated. :func:`drake_grind.models.removal.contact_pressure`,
:func:`~drake_grind.models.removal.sliding_speed` and
:func:`~drake_grind.models.removal.preston_removal_rate` do the arithmetic.

Contact sector (paper Fig. 8)
-----------------------------
The tilted end face touches the surface on its lowest side. The contact is the
annular sector ``R1 <= r <= R2``, ``|phi| <= theta_c / 2``, centred on the
lowest point; ``phi`` is measured from the direction of the lowest point, which
is the travel direction turned by ``tilt_azimuth`` (default 0: the leading edge
is lowest). Its angle ``theta_c`` is either:

- a constant, ``contact_angle`` (default ``pi/2``, an ASSUMPTION: the paper's
  Fig. 8 sketches a sector and gives no value), used when ``depth`` is None; or
- from the penetration ``depth`` of the face's lowest point and the ``tilt``
  (:func:`contact_angle_from_depth`): a face point at radius ``r`` and angle
  ``phi`` sits ``(R2 - r cos(phi)) sin(tilt)`` above the lowest point, so the
  outer rim is below the surface for ``1 - cos(phi) < depth / (R2 sin(tilt))``::

      theta_c = 2 arccos(1 - depth / (R2 sin(tilt)))   (2 pi once depth >= 2 R2 sin(tilt))

  The exact region is the annulus cut by a chord; using the outer rim's angle
  for the whole sector over-estimates it near the inner rim (documented
  simplification). The footprint's ``cos(tilt)`` shortening (< 0.1 % below
  2.5 deg) is neglected.

Or, with a ``footprint`` (:class:`LoadFootprint`, off by default), the load is not spread
uniformly over a sector but shared as a pressure field says, e.g. Drake's hydroelastic field
under the tilted wheel (:meth:`drake_grind.models.pressure_field.PressureField.footprint`):
each footprint point's share of the force goes to the cell under it, and ``w_i`` becomes the
cell's load relative to the most loaded cell, so ``P_i = F_n share_i / cell_area``. The
footprint's shape is that of the field it came from (one tilt and force); the force scales
it, ``depth`` and ``contact_angle`` are then unused.

Which cells of the sector bear the load: the face is rigid and flat, so it
rests on the highest material under it. With ``contact_band = b`` (default
2 um) the cells in contact are those within ``b`` of the highest cell under the
sector (``b`` stands for the grit protrusion / elastic approach). On a flat
surface that is the whole sector (``P = F/A`` of the paper); on milling marks
the load goes to the cusps first, which is what makes the marks shrink
(Fig. 1). ``b`` is also the finest peak-to-valley the model can leave (once all
cells are in contact the removal is uniform); 2 um is of the order of the
``Rz ~ 4 Ra`` of the paper's ``Ra = 0.51 um``. ``contact_band=None`` puts the
whole sector in contact always: the paper's literal model, under which marks
only translate down and never shrink.

The patch lies in a larger surface: where the sector overhangs the patch's
edge, the surface outside (not tracked; :meth:`RemovalMap.height_at` reads 0
there) carries the share of the force of the sector's area outside, so the
part inside gets ``F_n * A_inside / A_sector``. Without this a sliver of
sector at the edge would take the whole force. A free workpiece edge (edge
rounding) is not modelled.

Defaults and how they were derived
----------------------------------
- :data:`DEFAULT_SPIN_RPS` = 140 rev/s (8400 rpm). ASSUMPTION: the paper gives
  only the 0.5 kW pneumatic tool (Table 2). 0.5 kW air grinders for 75 mm wheels
  typically run at 10,000 to 12,000 rpm free speed and about 70 % of it under load;
  the rim speed ``pi D n`` = 33 m/s stays under the 35 m/s usual maximum
  operating speed of vitrified wheels.
- :data:`PAPER_FEED_SPEED` = 0.0893 m/s, DERIVED: the 200 x 300 mm zigzag at
  20 mm track spacing is 0.06 / 0.02 = 3 m of path per pass; 20 passes in
  672 s give ``20 * 3 / 672`` m/s (turn-arounds neglected).
- :data:`DEFAULT_PRESTON_COEFFICIENT` ~ 3.4e-12 m^2/N, DERIVED
  (:func:`calibrate_preston_coefficient`): the volume removed in a time ``T``
  is ``K_p F <v> T``; spread over the patch area ``A`` it is a mean depth
  ``K_p F <v> T / A``. Setting that equal to the mean material height of the
  default marks (16.7 um for ``H = 50 um``, ``W = 2 mm``) with ``F = 16 N``,
  ``T = 672 s`` (20 passes), ``A = 0.06 m^2``, ``<v>`` the annulus-mean spin
  speed at 140 rev/s (26.9 m/s, :func:`drake_grind.models.removal.mean_sliding_speed`)
  plus the feed gives ``K_p = 16.7e-6 * 0.06 / (16 * 27.0 * 672)``. Check: a
  160 x 100 mm map ground by 20 zigzag passes at 20 mm spacing, 16 N, 2 deg
  tilt and these defaults (0.5 mm cells) takes the marks in its middle from
  50 um to about 5 um. Under the paper's literal uniform removal
  (``contact_band=None``) the cusps would have to come down by the full ``H``,
  which would need 3 times this value.
- :data:`DEFAULT_MARK_HEIGHT` = 50 um and :data:`DEFAULT_MARK_PITCH` = 2 mm.
  ASSUMPTION: the paper's Fig. 1 gives no numbers; this is the scallop of a
  20 mm ball-nose mill at a 2 mm step-over (``10 - sqrt(10^2 - 1^2)`` mm =
  50.1 um), a usual semi-finishing pass on turbine blades.
- Wheel wear: ``k_eff = K_p exp(-wear_rate * V_removed)``; ``wear_rate``
  (1/m^3) defaults to 0 (off). ``ln 2 / V`` halves the wheel's removal
  coefficient after a volume ``V`` (wheel dulling / glazing).

Grid and units
--------------
Cells are squares of side ``resolution``; ``heights[j, i]`` belongs to the
cell centred at ``(x[i], y[j])`` (rows are ``y``, columns ``x``). Everything is
SI inside (m, s, N, rev/s); um and mm appear only in the plots and in names
ending ``_um`` / ``_mm``. This is a plain Python object, not a Drake system: a
system that wraps it must keep it (or its :meth:`RemovalMap.snapshot`) in
abstract state.

Milling marks are sampled at the cell centres, and a cusp is a sharp crest: a grid that
misses it by a quarter of a 2 mm pitch reads half the height (25 um for 50 um marks at
0.5 mm cells). So the map places the marks on its grid (:meth:`MillingMarks.on_grid`):
their phase is moved by at most half a cell so that the cusps lie on cell centres, and
the pitch must be an even number of cells so that the groove bottoms do too. The map
then holds the marks' full height ``H`` and :meth:`RemovalMap.residual_mark_height`
measures ``H`` before any grinding. (The phase of the marks is arbitrary: the mill's
first pass is not known.)
"""

from __future__ import annotations

import copy as _copy
import functools
import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from drake_grind.models.contact import BowlWheel, contact_sector_area
from drake_grind.models.removal import (
    PAPER_GRINDING_TIME,
    PAPER_PATCH_AREA,
    contact_pressure,
    mean_sliding_speed,
    preston_removal_rate,
    sliding_speed,
)
from drake_grind.validation import (
    check_choice,
    check_finite,
    check_finite_array,
    check_nonnegative,
    check_positive,
    check_range,
)

__all__ = [
    "DEFAULT_MARK_HEIGHT",
    "DEFAULT_MARK_PITCH",
    "DEFAULT_SPIN_RPS",
    "PAPER_FORCE",
    "PAPER_PASSES",
    "PAPER_TRACK_SPACING",
    "PAPER_FEED_SPEED",
    "DEFAULT_CONTACT_ANGLE",
    "DEFAULT_CONTACT_BAND",
    "DEFAULT_GROUND_THRESHOLD",
    "DEFAULT_PRESTON_COEFFICIENT",
    "MillingMarks",
    "calibrate_preston_coefficient",
    "contact_angle_from_depth",
    "ContactPatch",
    "LoadFootprint",
    "Uniformity",
    "RemovalSnapshot",
    "RemovalMap",
]

#: Cusp height of the milling marks, m. ASSUMPTION (paper Fig. 1 has no numbers): the scallop
#: of a 20 mm ball-nose mill at 2 mm step-over.
DEFAULT_MARK_HEIGHT = 50e-6

#: Pitch (step-over) of the milling marks, m. ASSUMPTION, see :data:`DEFAULT_MARK_HEIGHT`.
DEFAULT_MARK_PITCH = 2e-3

#: Wheel spin, rev/s (8400 rpm). ASSUMPTION for the paper's 0.5 kW pneumatic tool (Table 2):
#: about 70 % of a 12,000 rpm free speed; rim speed 33 m/s for the 75 mm face.
DEFAULT_SPIN_RPS = 140.0

#: Target force at which 20 passes removed the marks, N. Source: paper Section 5.
PAPER_FORCE = 16.0

#: Number of passes that removed the marks. Source: paper Section 5.
PAPER_PASSES = 20

#: Zigzag track spacing, m. Source: paper Section 5.
PAPER_TRACK_SPACING = 0.02

#: Feed speed, m/s. DERIVED: 20 passes of 0.06 m^2 / 0.02 m = 3 m of path in 672 s.
PAPER_FEED_SPEED = PAPER_PASSES * (PAPER_PATCH_AREA / PAPER_TRACK_SPACING) / PAPER_GRINDING_TIME

#: Contact angle of the sector when no penetration depth is given, rad. ASSUMPTION: a quarter
#: annulus (the paper's Fig. 8 sketches a sector on one side and gives no value).
DEFAULT_CONTACT_ANGLE = math.pi / 2

#: Height band below the highest material under the sector that is in contact, m. ASSUMPTION:
#: grit protrusion / elastic approach, of the order of Rz ~ 4 Ra for the paper's Ra 0.51 um.
DEFAULT_CONTACT_BAND = 2e-6

#: Removal depth above which a cell counts as ground, m (0.1 um).
DEFAULT_GROUND_THRESHOLD = 1e-7

_DIRECTIONS = ("x", "y")
_MAX_SUBSTEPS = 10_000


# ---------------------------------------------------------------------------
# Milling marks (paper Fig. 1)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class MillingMarks:
    """Concave circular grooves left by a ball/bull-nose mill (paper Fig. 1).

    Across the grooves ``h(u) = r - sqrt(r^2 - u^2)`` with ``u`` the distance
    from the nearest groove bottom and ``r = W^2 / (8 H) + H / 2``: 0 at the
    bottoms, ``H`` at the cusps, period ``W``.

    Attributes
    ----------
    H : float
        Cusp (residual) height, m, in ``(0, W/2]``. Default 50 um, an
        ASSUMPTION (:data:`DEFAULT_MARK_HEIGHT`).
    W : float
        Width / pitch of one mark (the mill's step-over), m, > 0. Default 2 mm,
        an ASSUMPTION (:data:`DEFAULT_MARK_PITCH`).
    direction : {"x", "y"}
        Direction the grooves run along; the profile varies along the other
        axis. Default "x".
    phase : float
        Coordinate (along the profile axis) of one groove bottom, m. Default 0.

    Examples
    --------
    >>> m = MillingMarks()
    >>> round(m.tool_radius * 1e3, 3)    # mm
    10.025
    >>> round(float(m.height_at(0.0, m.W / 2)) * 1e6, 6)    # um, at a cusp
    50.0
    """

    H: float = DEFAULT_MARK_HEIGHT
    W: float = DEFAULT_MARK_PITCH
    direction: str = "x"
    phase: float = 0.0

    def __post_init__(self):
        w = check_positive("W", self.W, "m")
        check_range("H", self.H, 0.0, w / 2.0, "m", low_inclusive=False)
        check_choice("direction", self.direction, _DIRECTIONS)
        check_finite("phase", self.phase)

    @property
    def tool_radius(self) -> float:
        """Radius ``r = W^2 / (8 H) + H / 2`` of the arcs, m (the mill's effective radius)."""
        return self.W**2 / (8.0 * self.H) + self.H / 2.0

    @property
    def mean_height(self) -> float:
        """Mean material height over one pitch (volume per unit area), m; about ``H / 3``."""
        r, a = self.tool_radius, self.W / 2.0
        return r - (a * math.sqrt(r * r - a * a) + r * r * math.asin(a / r)) / self.W

    def profile(self, s) -> np.ndarray:
        """Height at coordinate ``s`` (m) along the profile axis, m.

        Parameters
        ----------
        s : array_like
            Coordinate across the grooves (``y`` for ``direction="x"``), m, finite.

        Returns
        -------
        numpy.ndarray
            ``h(s)`` in ``[0, H]``, m.
        """
        s = check_finite_array("s", s)
        u = np.mod(s - self.phase + self.W / 2.0, self.W) - self.W / 2.0
        r = self.tool_radius
        return u * u / (r + np.sqrt(r * r - u * u))   # = r - sqrt(r^2 - u^2), no cancellation

    def height_at(self, x, y) -> np.ndarray:
        """Height at points ``(x, y)`` (m, broadcast), m."""
        x = check_finite_array("x", x)
        y = check_finite_array("y", y)
        x, y = np.broadcast_arrays(x, y)
        return self.profile(y if self.direction == "x" else x)

    def heights(self, x, y) -> np.ndarray:
        """Heights on the grid ``x`` (columns) by ``y`` (rows), m.

        Parameters
        ----------
        x, y : array_like
            1-D cell-centre coordinates, m.

        Returns
        -------
        numpy.ndarray
            Shape ``(len(y), len(x))``; ``[j, i]`` is the height at ``(x[i], y[j])``.
        """
        x = check_finite_array("x", x)
        y = check_finite_array("y", y)
        if x.ndim != 1 or y.ndim != 1:
            raise ValueError(f"x and y must be 1-D, got shapes {x.shape} and {y.shape}")
        return self.height_at(x[None, :], y[:, None])

    def on_grid(self, first_centre: float, resolution: float) -> MillingMarks:
        """These marks moved onto a grid, so that a cell centre samples every cusp and bottom.

        The phase moves by at most ``resolution / 2`` to the nearest value that puts a
        cusp (``phase + W/2``) on a cell centre ``first_centre + k * resolution``; with
        ``W`` an even number of cells every cusp and every groove bottom is then a cell
        centre, and the sampled marks have their full height ``H``.

        Parameters
        ----------
        first_centre : float
            Coordinate of the first cell centre along the profile axis (``y`` for
            ``direction="x"``), m.
        resolution : float
            Cell side, m, > 0; ``W / resolution`` must be an even whole number.

        Returns
        -------
        MillingMarks
            The same ``H``, ``W`` and direction, with the grid's phase.

        Examples
        --------
        >>> m = MillingMarks().on_grid(0.25e-3, 0.5e-3)     # 2 mm pitch, 0.5 mm cells
        >>> round(m.phase * 1e3, 6)                          # cusps at 1.25 + 2 k mm
        0.25
        >>> round(float(m.profile(0.25e-3 + 1e-3)) * 1e6, 6) # a cell centre on a cusp, um
        50.0
        """
        c = check_finite("first_centre", first_centre)
        res = check_positive("resolution", resolution, "m")
        cells = self.W / res
        if abs(cells / 2.0 - round(cells / 2.0)) > 1e-6:
            raise ValueError(
                f"the milling marks' pitch W = {self.W * 1e3!r} mm must be an even number of "
                f"cells of {res * 1e3!r} mm (W / resolution = {cells:.4g}), so that every cusp "
                f"and groove bottom falls on a cell centre; e.g. a resolution of "
                f"{self.W / 4.0 * 1e3:g} or {self.W / 8.0 * 1e3:g} mm")
        cusp = self.phase + self.W / 2.0
        k = math.floor((cusp - c) / res + 0.5 + 1e-9)   # a tie moves the phase up
        return replace(self, phase=c + k * res - self.W / 2.0)


# ---------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------

def calibrate_preston_coefficient(depth, normal_force, duration, area, spin_rps, feed_speed,
                                  wheel: BowlWheel | None = None) -> float:
    """Preston coefficient for which a mean ``depth`` comes off ``area`` in ``duration``, m^2/N.

    The volume removed at force ``F`` in a time ``T`` is ``K_p F <v> T`` (uniform
    pressure over any contact), so the mean depth over ``A`` is
    ``K_p F <v> T / A`` and::

        K_p = depth * A / (F * (<v> + v_f) * T)

    with ``<v>`` the annulus-mean spin speed
    (:func:`drake_grind.models.removal.mean_sliding_speed`).

    Parameters
    ----------
    depth : float
        Mean depth to remove, m, > 0 (e.g. :attr:`MillingMarks.mean_height`).
    normal_force : float
        Normal force, N, > 0.
    duration : float
        Total grinding time, s, > 0.
    area : float
        Area ground, m^2, > 0.
    spin_rps : float
        Wheel spin, rev/s, > 0.
    feed_speed : float
        Feed speed, m/s, >= 0.
    wheel : BowlWheel, optional
        Wheel; default ``BowlWheel()`` (75 mm face).

    Returns
    -------
    float
        ``K_p`` in m^2/N.

    Examples
    --------
    >>> k = calibrate_preston_coefficient(MillingMarks().mean_height, 16.0, 672.0, 0.06,
    ...                                   140.0, PAPER_FEED_SPEED)
    >>> round(k * 1e12, 2)
    3.44
    """
    wheel = BowlWheel() if wheel is None else wheel
    d = check_positive("depth", depth, "m")
    f = check_positive("normal_force", normal_force, "N")
    t = check_positive("duration", duration, "s")
    a = check_positive("area", area, "m^2")
    n = check_positive("spin_rps", spin_rps, "rev/s")
    vf = check_nonnegative("feed_speed", feed_speed, "m/s")
    v = mean_sliding_speed(wheel.inner_radius, wheel.outer_radius, n) + vf
    return d * a / (f * v * t)


#: Preston coefficient, m^2/N. DERIVED by :func:`calibrate_preston_coefficient`: 20 passes
#: (672 s) at 16 N over 0.06 m^2 remove the default marks' mean height at 140 rev/s.
DEFAULT_PRESTON_COEFFICIENT = calibrate_preston_coefficient(
    MillingMarks().mean_height, PAPER_FORCE, PAPER_GRINDING_TIME, PAPER_PATCH_AREA,
    DEFAULT_SPIN_RPS, PAPER_FEED_SPEED)


def contact_angle_from_depth(depth, tilt, r_outer) -> float:
    """Contact angle of a tilted face whose lowest point is ``depth`` below the surface, rad.

    ``theta_c = 2 arccos(1 - depth / (R2 sin(tilt)))``: the arc of the outer rim
    that is below the surface. ``2 pi`` once ``depth >= 2 R2 sin(tilt)`` (and for
    ``tilt = 0``, ``depth > 0``); 0 for ``depth = 0`` (no contact).

    Parameters
    ----------
    depth : float
        Penetration of the face's lowest point, m, >= 0.
    tilt : float
        Tilt of the wheel axis from the surface normal, rad, in ``[0, pi/4)``.
    r_outer : float
        Outer radius ``R2`` of the face, m, > 0.

    Returns
    -------
    float
        ``theta_c`` in ``[0, 2 pi]``, rad.

    Examples
    --------
    >>> round(math.degrees(contact_angle_from_depth(0.3e-3, math.radians(2.0), 0.0375)), 1)
    79.2
    """
    d = check_nonnegative("depth", depth, "m")
    t = check_range("tilt", tilt, 0.0, math.pi / 4, "rad", high_inclusive=False)
    r2 = check_positive("r_outer", r_outer, "m")
    if d == 0.0:
        return 0.0
    drop = r2 * math.sin(t)          # height of the face's centre above its lowest point
    if d >= 2.0 * drop:
        return 2.0 * math.pi
    return 2.0 * math.acos(1.0 - d / drop)


def _xy(name: str, value) -> np.ndarray:
    a = check_finite_array(name, value)
    if a.shape != (2,):
        raise ValueError(f"{name} must be a 2-vector (x, y) in m, got shape {a.shape}")
    return a


@dataclass(frozen=True, eq=False)
class LoadFootprint:
    """How the normal force is shared over the wheel's face (an alternative to the sector).

    Attributes
    ----------
    x, y : numpy.ndarray
        Points on the face, m, in the face frame ``T`` of
        :mod:`drake_grind.models.pressure_field`: ``x_T`` toward the face's lowest point (the
        sector's centre line), ``y_T`` across (on the workpiece it is ``-y`` of the frame with
        ``x`` along the lowest-point direction and ``z`` out of the material).
    share : numpy.ndarray
        Each point's share of the force, >= 0, summing to 1.
    angle : float
        Its contact angle, rad, in ``(0, 2 pi]`` (reported in :class:`ContactPatch`).
    area : float
        Its contact area, m^2, > 0 (reported as ``nominal_area``).
    """

    x: np.ndarray
    y: np.ndarray
    share: np.ndarray
    angle: float
    area: float

    def __post_init__(self):
        x = check_finite_array("x", self.x).ravel()
        y = check_finite_array("y", self.y).ravel()
        w = check_finite_array("share", self.share).ravel()
        if not x.shape == y.shape == w.shape or x.size == 0:
            raise ValueError(f"x, y and share must be non-empty and of one length, got "
                             f"{x.size}, {y.size}, {w.size}")
        if np.any(w < 0.0) or abs(float(w.sum()) - 1.0) > 1e-9:
            raise ValueError(f"share must be >= 0 and sum to 1, got sum {float(w.sum())!r}")
        check_range("angle", self.angle, 0.0, 2.0 * math.pi, "rad", low_inclusive=False)
        check_positive("area", self.area, "m^2")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "share", w)


class ContactPatch(NamedTuple):
    """The cells under the wheel's contact sector (see :meth:`RemovalMap.contact_patch`).

    Attributes
    ----------
    rows, cols : slice
        Window of the map (rows are ``y``, columns ``x``) that holds the sector.
    weights : numpy.ndarray
        Fraction of each window cell under the sector, in ``[0, 1]``; with a
        :class:`LoadFootprint`, each cell's load relative to the most loaded cell.
    radius : numpy.ndarray
        Distance of each window cell centre from the wheel axis, m.
    angle : float
        Contact angle ``theta_c``, rad.
    area : float
        ``sum(weights) * cell_area``, m^2: the grid area of the part of the
        sector inside the patch.
    sector_area : float
        Grid area of the whole sector, inside the patch or not, m^2.
    nominal_area : float
        ``contact_sector_area(R1, R2, angle)``, m^2 (0 if ``angle`` is 0).
    lowest_dir : numpy.ndarray
        Unit vector from the wheel axis to the face's lowest point.
    """

    rows: slice
    cols: slice
    weights: np.ndarray
    radius: np.ndarray
    angle: float
    area: float
    sector_area: float
    nominal_area: float
    lowest_dir: np.ndarray

    @property
    def mask(self) -> np.ndarray:
        """Boolean window mask of the cells touched by the sector (``weights > 0``)."""
        return self.weights > 0.0

    def full_weights(self, shape) -> np.ndarray:
        """The weights embedded in a zero array of the map's ``shape``."""
        out = np.zeros(shape)
        out[self.rows, self.cols] = self.weights
        return out


class Uniformity(NamedTuple):
    """Spread of the removal depth over the ground cells (see :meth:`RemovalMap.uniformity`).

    Attributes
    ----------
    cv : float
        ``std / mean`` of the removal depth over the ground cells (NaN if none).
    ground_fraction : float
        Ground cells / all cells of the region, in ``[0, 1]``.
    """

    cv: float
    ground_fraction: float


@dataclass(frozen=True)
class RemovalSnapshot:
    """State of a :class:`RemovalMap` at one instant (arrays are private copies).

    Attributes
    ----------
    heights : numpy.ndarray
        Material height map, m.
    removal_depth : numpy.ndarray
        Accumulated removal depth map, m.
    removed_volume : float
        Total removed volume, m^3.
    elapsed_time : float
        Sum of the ``dt`` of every :meth:`RemovalMap.apply`, s.
    max_step_depth : float
        Largest removal at any cell in one (sub-)step so far, m.
    """

    heights: np.ndarray
    removal_depth: np.ndarray
    removed_volume: float
    elapsed_time: float
    max_step_depth: float


# ---------------------------------------------------------------------------
# The map
# ---------------------------------------------------------------------------

class RemovalMap:
    """Height map of a patch under Preston removal by a tilted bowl wheel.

    Parameters
    ----------
    patch : tuple of float
        ``(x0, y0, width, height)`` of the patch in its local frame, m; width
        and height > 0 and whole multiples of ``resolution``, at least 2 cells.
    resolution : float, optional
        Cell side, m, > 0. Default 1 mm. With :class:`MillingMarks` it must be
        at most ``W / 4`` so that the grooves are resolved.
    initial : None, MillingMarks or array_like, optional
        Initial heights: zeros (default), milling marks sampled at the cell
        centres, or an array of shape ``(ny, nx)`` in m. The marks are first
        placed on the grid (:meth:`MillingMarks.on_grid`: phase moved by at most
        half a cell so that cells sample their cusps and bottoms; the pitch must
        be an even number of cells); :attr:`marks` is the placed marks.
    k_p : float, optional
        Preston coefficient, m^2/N (= 1/Pa), > 0. Default
        :data:`DEFAULT_PRESTON_COEFFICIENT` (DERIVED, see the module docstring).
    wheel : BowlWheel, optional
        The wheel's end face (``R1``, ``R2``). Default ``BowlWheel()``:
        75 mm outer, 45 mm inner (assumed) diameter.
    spin_rps : float, optional
        Spin ``n``, rev/s, > 0. Default 140 (ASSUMPTION, :data:`DEFAULT_SPIN_RPS`).
    contact_angle : float, optional
        Sector angle used when no ``depth`` is given, rad, in ``(0, 2 pi]``.
        Default ``pi/2`` (ASSUMPTION).
    tilt_azimuth : float, optional
        Direction of the face's lowest point, rad, counter-clockwise from the
        travel direction. Default 0 (leading edge lowest).
    contact_band : float or None, optional
        Cells within this height of the highest material under the sector
        bear the load, m, > 0. Default 2 um. None: the whole sector, always
        (paper-literal uniform removal).
    wear_rate : float, optional
        Wheel dulling, 1/m^3, >= 0: ``k_eff = k_p exp(-wear_rate * V_removed)``.
        Default 0 (off).
    ground_threshold : float, optional
        Removal depth above which a cell counts as ground, m, >= 0. Default 0.1 um.
    footprint : LoadFootprint, optional
        Share the force as this footprint does instead of uniformly over the sector (see the
        module docstring). Default None (the sector).

    Examples
    --------
    >>> m = RemovalMap((0.0, 0.0, 0.1, 0.1), 1e-3, contact_band=None)
    >>> v = m.apply((0.05, 0.05), (1.0, 0.0), 16.0, 0.01, tilt=0.0, feed_speed=0.0)
    >>> bool(v > 0.0)
    True
    """

    def __init__(self, patch, resolution: float = 1e-3, *, initial=None,
                 k_p: float = DEFAULT_PRESTON_COEFFICIENT, wheel: BowlWheel | None = None,
                 spin_rps: float = DEFAULT_SPIN_RPS,
                 contact_angle: float = DEFAULT_CONTACT_ANGLE, tilt_azimuth: float = 0.0,
                 contact_band: float | None = DEFAULT_CONTACT_BAND, wear_rate: float = 0.0,
                 ground_threshold: float = DEFAULT_GROUND_THRESHOLD,
                 footprint: LoadFootprint | None = None):
        p = check_finite_array("patch", patch)
        if p.shape != (4,):
            raise ValueError(f"patch must be (x0, y0, width, height) in m, got shape {p.shape}")
        self._res = check_positive("resolution", resolution, "m")
        width = check_positive("patch width", p[2], "m")
        height = check_positive("patch height", p[3], "m")
        self._nx = self._cells("patch width", width)
        self._ny = self._cells("patch height", height)
        self._patch = (float(p[0]), float(p[1]), width, height)
        self._x = p[0] + (np.arange(self._nx) + 0.5) * self._res
        self._y = p[1] + (np.arange(self._ny) + 0.5) * self._res

        self._k_p = check_positive("k_p", k_p, "m^2/N")
        if wheel is None:
            wheel = BowlWheel()
        elif not isinstance(wheel, BowlWheel):
            raise ValueError(f"wheel must be a BowlWheel, got {type(wheel).__name__}")
        self._wheel = wheel
        self._spin = check_positive("spin_rps", spin_rps, "rev/s")
        self._contact_angle = check_range("contact_angle", contact_angle, 0.0, 2.0 * math.pi,
                                          "rad", low_inclusive=False)
        self._azimuth = check_finite("tilt_azimuth", tilt_azimuth)
        self._band = (None if contact_band is None
                      else check_positive("contact_band", contact_band, "m"))
        self._wear = check_nonnegative("wear_rate", wear_rate, "1/m^3")
        self._threshold = check_nonnegative("ground_threshold", ground_threshold, "m")
        if footprint is not None and not isinstance(footprint, LoadFootprint):
            raise ValueError(f"footprint must be a LoadFootprint or None, got "
                             f"{type(footprint).__name__}")
        self._footprint = footprint

        self._marks = None
        if initial is None:
            h = np.zeros((self._ny, self._nx))
        elif isinstance(initial, MillingMarks):
            if self._res > initial.W / 4.0 * (1.0 + 1e-9):
                raise ValueError(f"resolution must be <= W/4 = {initial.W / 4.0!r} m to resolve "
                                 f"the milling marks, got {self._res!r} m")
            first = self._y[0] if initial.direction == "x" else self._x[0]
            self._marks = initial.on_grid(first, self._res)
            h = self._marks.heights(self._x, self._y)
        else:
            h = check_finite_array("initial", initial).copy()
            if h.shape != (self._ny, self._nx):
                raise ValueError(f"initial must have shape (ny, nx) = {(self._ny, self._nx)}, "
                                 f"got {h.shape}")
        self._h = np.array(h, dtype=float)
        self._removal = np.zeros_like(self._h)
        self._volume = 0.0
        self._elapsed = 0.0
        self._max_step = 0.0

    def _cells(self, name: str, length: float) -> int:
        n = int(round(length / self._res))
        if n < 2 or abs(n * self._res - length) > 1e-6 * self._res:
            raise ValueError(f"{name} must be a whole number (>= 2) of cells of resolution "
                             f"{self._res!r} m, got {length!r} m")
        return n

    # --- properties ------------------------------------------------------------------------

    @property
    def patch(self) -> tuple:
        """``(x0, y0, width, height)``, m."""
        return self._patch

    @property
    def resolution(self) -> float:
        """Cell side, m."""
        return self._res

    @property
    def cell_area(self) -> float:
        """Area of one cell, m^2."""
        return self._res * self._res

    @property
    def shape(self) -> tuple:
        """``(ny, nx)``."""
        return self._h.shape

    @property
    def x(self) -> np.ndarray:
        """Cell-centre ``x`` coordinates (columns), m."""
        return self._x.copy()

    @property
    def y(self) -> np.ndarray:
        """Cell-centre ``y`` coordinates (rows), m."""
        return self._y.copy()

    @property
    def wheel(self) -> BowlWheel:
        """The wheel."""
        return self._wheel

    @property
    def spin_rps(self) -> float:
        """Spin, rev/s."""
        return self._spin

    @property
    def contact_angle(self) -> float:
        """Sector angle used when no ``depth`` is given, rad."""
        return self._contact_angle

    @property
    def footprint(self) -> LoadFootprint | None:
        """The load footprint, or None (the sector)."""
        return self._footprint

    @property
    def contact_band(self) -> float | None:
        """Contact band, m (None: the whole sector)."""
        return self._band

    @property
    def marks(self) -> MillingMarks | None:
        """The initial milling marks, if any, as placed on the grid."""
        return self._marks

    @property
    def k_p(self) -> float:
        """Preston coefficient of the new wheel, m^2/N."""
        return self._k_p

    @property
    def effective_k_p(self) -> float:
        """``k_p exp(-wear_rate * removed_volume)``, m^2/N."""
        return self._k_p * math.exp(-self._wear * self._volume)

    @property
    def heights(self) -> np.ndarray:
        """Copy of the material height map ``[j, i]`` at ``(x[i], y[j])``, m."""
        return self._h.copy()

    def height_grid(self):
        """``(heights, x[0], y[0], resolution, patch)`` for the compiled contact kernel:
        the heights as a read-only view (no copy; valid until the next removal)."""
        view = self._h.view()
        view.flags.writeable = False
        return view, float(self._x[0]), float(self._y[0]), self._res, self._patch

    @property
    def removal_depth(self) -> np.ndarray:
        """Copy of the accumulated removal depth map, m (>= 0)."""
        return self._removal.copy()

    @property
    def removed_volume(self) -> float:
        """Total removed volume, m^3."""
        return self._volume

    @property
    def elapsed_time(self) -> float:
        """Sum of the ``dt`` of every :meth:`apply`, s."""
        return self._elapsed

    @property
    def max_step_depth(self) -> float:
        """Largest removal at any cell in one (sub-)step, m; <= ``contact_band / 2`` with a band."""
        return self._max_step

    # --- contact and removal ---------------------------------------------------------------

    def contact_patch(self, tcp_xy, travel_dir_xy, tilt, depth=None) -> ContactPatch:
        """The cells under the wheel's contact sector (paper Fig. 8).

        Parameters
        ----------
        tcp_xy : array_like
            Wheel axis (tool centre point) on the surface, ``(x, y)`` in m,
            finite; far outside the patch is fine (empty patch).
        travel_dir_xy : array_like
            Travel direction ``(x, y)``, any nonzero length.
        tilt : float
            Tilt of the wheel axis from the surface normal, rad, in ``[0, pi/4)``.
        depth : float, optional
            Penetration of the face's lowest point, m, >= 0: the sector angle
            is :func:`contact_angle_from_depth`. None (default): the
            configured ``contact_angle``.

        Returns
        -------
        ContactPatch
            Window, per-cell coverage weights in ``[0, 1]`` (anti-aliased
            edges: ``clip(d / resolution + 1/2, 0, 1)`` of the signed distance
            ``d`` of the cell centre to each edge), radii, angle and area. The
            grid area of a sector inside the patch matches
            :func:`~drake_grind.models.contact.contact_sector_area` within 0.1 % at
            1 mm cells (0.03 % seen).
        """
        c = _xy("tcp_xy", tcp_xy)
        t = _xy("travel_dir_xy", travel_dir_xy)
        norm = math.hypot(t[0], t[1])
        if not norm > 0.0:
            raise ValueError("travel_dir_xy must be a nonzero 2-vector, got (0, 0)")
        tilt = check_range("tilt", tilt, 0.0, math.pi / 4, "rad", high_inclusive=False)
        r1, r2 = self._wheel.inner_radius, self._wheel.outer_radius
        fp = self._footprint
        if fp is not None:
            angle = fp.angle
        elif depth is None:
            angle = self._contact_angle
        else:
            angle = contact_angle_from_depth(depth, tilt, r2)
        ca, sa = math.cos(self._azimuth), math.sin(self._azimuth)
        u = np.array([ca * t[0] - sa * t[1], sa * t[0] + ca * t[1]]) / norm
        if fp is not None:
            nominal = fp.area
        else:
            nominal = _sector_area(r1, r2, angle) if angle > 0.0 else 0.0

        res = self._res
        reach = r2 + res
        x0c, y0c = self._x[0], self._y[0]
        # Window of the (virtual, unbounded) grid around the wheel, then its part in the map.
        # A sector (no footprint) needs only the box around it: every weight outside is 0.
        bx_lo, bx_hi, by_lo, by_hi = c[0] - reach, c[0] + reach, c[1] - reach, c[1] + reach
        if fp is None and 0.0 < angle < math.pi and r1 > 2.0 * res:
            bx_lo, bx_hi, by_lo, by_hi = _sector_box(c, u, r1 - res, reach, angle / 2.0,
                                                     res / (r1 - res))
        iv_lo = math.ceil((bx_lo - x0c) / res)
        iv_hi = math.floor((bx_hi - x0c) / res)
        jv_lo = math.ceil((by_lo - y0c) / res)
        jv_hi = math.floor((by_hi - y0c) / res)
        i_lo, i_hi = max(0, iv_lo), min(self._nx - 1, iv_hi)
        j_lo, j_hi = max(0, jv_lo), min(self._ny - 1, jv_hi)
        if angle == 0.0 or i_lo > i_hi or j_lo > j_hi:
            empty = np.zeros((0, 0))
            return ContactPatch(slice(0, 0), slice(0, 0), empty, empty, angle, 0.0,
                                nominal, nominal, u)
        dx = (x0c + np.arange(iv_lo, iv_hi + 1) * res - c[0])[None, :]
        dy = (y0c + np.arange(jv_lo, jv_hi + 1) * res - c[1])[:, None]
        r = np.hypot(dx, dy)
        if fp is not None:
            # Each point's share to the cell under it (x_T along u, y_T against u's left).
            ct = math.cos(tilt)
            px = c[0] + ct * fp.x * u[0] + fp.y * u[1]
            py = c[1] + ct * fp.x * u[1] - fp.y * u[0]
            iv = np.rint((px - x0c) / res).astype(int) - iv_lo
            jv = np.rint((py - y0c) / res).astype(int) - jv_lo
            w = np.zeros(r.shape)
            ok = (iv >= 0) & (iv < w.shape[1]) & (jv >= 0) & (jv < w.shape[0])
            np.add.at(w, (jv[ok], iv[ok]), fp.share[ok])
            w /= w.max()
        else:
            w = np.clip((r2 - r) / res + 0.5, 0.0, 1.0)
            if r1 > 0.0:
                w *= np.clip((r - r1) / res + 0.5, 0.0, 1.0)
        if fp is None and angle < 2.0 * math.pi:
            phi = np.arctan2(u[0] * dy - u[1] * dx, u[0] * dx + u[1] * dy)
            d_edge = r * np.sin(np.clip(angle / 2.0 - np.abs(phi), -math.pi / 2, math.pi / 2))
            w *= np.clip(d_edge / res + 0.5, 0.0, 1.0)
        sector_area = float(w.sum()) * self.cell_area
        inner = (slice(j_lo - jv_lo, j_hi - jv_lo + 1), slice(i_lo - iv_lo, i_hi - iv_lo + 1))
        w, r = w[inner], r[inner]
        return ContactPatch(slice(j_lo, j_hi + 1), slice(i_lo, i_hi + 1), w, r, angle,
                            float(w.sum()) * self.cell_area, sector_area, nominal, u)

    def apply(self, tcp_xy, travel_dir_xy, normal_force, dt, *, tilt, feed_speed,
              depth=None) -> float:
        """Preston removal over one step ``dt``: ``h <- h - K_p (F_n / A_c) v dt w``.

        With the sector partly outside the patch only the inside share
        ``F_n * area / sector_area`` of the force presses on the patch (see
        :class:`ContactPatch`); the removed volume is then
        ``K_p F_n (area / sector_area) <v> dt``.

        With a ``contact_band`` the step is split into sub-steps, each ending
        when the fastest cell has come down by half the band (the contact set
        is re-evaluated between them; the wheel stays at ``tcp_xy``). This
        keeps the result independent of ``dt`` when a small high region
        carries the load. After 10,000 sub-steps the rest of ``dt`` is taken in
        one.

        Parameters
        ----------
        tcp_xy, travel_dir_xy, tilt, depth
            As in :meth:`contact_patch` (m, rad).
        normal_force : float
            Normal force ``F_n``, N, >= 0.
        dt : float
            Step, s, > 0.
        feed_speed : float
            Feed speed ``v_f``, m/s, >= 0 (added to ``2 pi n r``).

        Returns
        -------
        float
            Volume removed in this step, m^3 (0 with no contact).
        """
        f = check_nonnegative("normal_force", normal_force, "N")
        step = check_positive("dt", dt, "s")
        vf = check_nonnegative("feed_speed", feed_speed, "m/s")
        cp = self.contact_patch(tcp_xy, travel_dir_xy, tilt, depth)
        self._elapsed += step
        if f == 0.0 or cp.area == 0.0:
            return 0.0
        h = self._h[cp.rows, cp.cols]                 # views: writing through them updates
        removal = self._removal[cp.rows, cp.cols]     # the map
        touched = cp.weights > 0.0
        hv = h[touched]
        wv = cp.weights[touched]
        # Removal rate per unit pressure (m/s/Pa), times the cell's coverage; k_eff is taken at
        # the start of the step.
        v = sliding_speed(cp.radius[touched], self._spin, vf)
        rate_per_pa = preston_removal_rate(self.effective_k_p, 1.0, v) * wv
        # The surface around the patch carries the off-patch share of the load.
        force_in = f * (cp.area / cp.sector_area)
        dh = np.zeros_like(hv)
        remaining = step
        for n_sub in range(1, _MAX_SUBSTEPS + 1):
            if self._band is None:
                on = slice(None)
            else:
                on = hv >= hv.max() - self._band
            area = float(wv[on].sum()) * self.cell_area
            # F / A (paper Eq. 5) as contact_pressure computes it, without its checks in this
            # inner loop (force_in >= 0 here); a zero area still gets its named error.
            pressure = force_in / area if area > 0.0 else contact_pressure(force_in, area)
            rate = rate_per_pa[on] * pressure
            tau = remaining
            fastest = float(rate.max())
            if self._band is not None and n_sub < _MAX_SUBSTEPS and fastest > 0.0:
                # The contact set changes once the highest cells have come down by the band:
                # sub-step so that no cell descends more than half of it in one go.
                tau = min(remaining, 0.5 * self._band / fastest)
            d = rate * tau
            hv[on] -= d
            dh[on] += d
            self._max_step = max(self._max_step, float(d.max()))
            remaining -= tau
            if remaining <= 1e-12 * step:
                break
        h[touched] = hv
        removal[touched] += dh
        vol = float(dh.sum()) * self.cell_area
        self._volume += vol
        return vol

    # --- read-outs -------------------------------------------------------------------------

    def _region(self, region):
        """Row and column slices of the cells whose centres lie in ``region``."""
        if region is None:
            return slice(0, self._ny), slice(0, self._nx)
        g = check_finite_array("region", region)
        if g.shape != (4,) or not (g[2] > 0.0 and g[3] > 0.0):
            raise ValueError(f"region must be (x0, y0, width > 0, height > 0) in m, got {g}")
        eps = 1e-9 * self._res
        ix = np.flatnonzero((self._x >= g[0] - eps) & (self._x <= g[0] + g[2] + eps))
        iy = np.flatnonzero((self._y >= g[1] - eps) & (self._y <= g[1] + g[3] + eps))
        if ix.size == 0 or iy.size == 0:
            raise ValueError(f"region {tuple(g)} holds no cell centre of the patch "
                             f"{self._patch}")
        return slice(iy[0], iy[-1] + 1), slice(ix[0], ix[-1] + 1)

    def _threshold_or(self, threshold) -> float:
        return self._threshold if threshold is None else check_nonnegative(
            "threshold", threshold, "m")

    def min_height(self) -> float:
        """Lowest material height, m; negative means over-grinding below the nominal surface."""
        return float(self._h.min())

    def overgrind_depth(self) -> float:
        """``max(0, -min_height())``: deepest cut below the nominal surface, m."""
        return max(0.0, -self.min_height())

    def residual_mark_height(self, *, pitch=None, direction=None, phase=None,
                             region=None) -> float:
        """Peak-to-valley of the remaining marks, m.

        The profile across the grooves (each grid line along the grooves is one
        track) is cut into windows of one pitch from cusp to cusp
        (``[phase + W/2 + k W, phase + 3W/2 + k W)``); the result is the mean over
        all tracks and all whole windows of ``max - min`` of the cell heights
        in the window. On the grid a cusp is seen only where a cell centre
        falls on it, which the map's own marks do (:meth:`MillingMarks.on_grid`).

        Parameters
        ----------
        pitch, direction, phase : optional
            ``W`` (m), groove direction ("x" or "y") and groove-bottom
            coordinate (m); default those of the initial :class:`MillingMarks`.
            Without marks ``pitch`` and ``direction`` are required (phase 0).
        region : tuple of float, optional
            ``(x0, y0, width, height)``, m: only cells with centres in it.

        Returns
        -------
        float
            Mean peak-to-valley, m.
        """
        m = self._marks
        if pitch is None or direction is None:
            if m is None:
                raise ValueError("pitch and direction are required: the map has no MillingMarks")
        w = m.W if pitch is None else check_positive("pitch", pitch, "m")
        d = m.direction if direction is None else check_choice("direction", direction,
                                                              _DIRECTIONS)
        ph = (m.phase if m is not None else 0.0) if phase is None else check_finite(
            "phase", phase)
        rows, cols = self._region(region)
        h = self._h[rows, cols]
        s = self._y[rows] if d == "x" else self._x[cols]
        if d == "y":
            h = h.T                                   # profile along axis 0
        lo, hi = s[0] - self._res / 2.0, s[-1] + self._res / 2.0
        k = np.floor((s - ph - w / 2.0) / w + 1e-9).astype(int)
        starts = np.flatnonzero(np.r_[True, np.diff(k) != 0])
        b = ph + w / 2.0 + k[starts] * w              # window lower bounds
        tol = 1e-9 * w
        full = (b >= lo - tol) & (b + w <= hi + tol)
        if not np.any(full):
            raise ValueError(f"region spans no whole pitch (pitch = {w!r} m) across the marks")
        pv = np.maximum.reduceat(h, starts, axis=0) - np.minimum.reduceat(h, starts, axis=0)
        return float(pv[full].mean())

    def ground_area(self, threshold=None, region=None) -> float:
        """Area of the cells whose removal depth exceeds ``threshold``, m^2.

        Parameters
        ----------
        threshold : float, optional
            m, >= 0; default the map's ``ground_threshold`` (0.1 um).
        region : tuple of float, optional
            ``(x0, y0, width, height)``, m.
        """
        rows, cols = self._region(region)
        th = self._threshold_or(threshold)
        return float(np.count_nonzero(self._removal[rows, cols] > th)) * self.cell_area

    def uniformity(self, threshold=None, region=None) -> Uniformity:
        """``std / mean`` of the removal depth over the ground cells, and the ground fraction.

        Parameters
        ----------
        threshold, region
            As in :meth:`ground_area`.

        Returns
        -------
        Uniformity
            ``(cv, ground_fraction)``; ``cv`` is NaN when nothing is ground.
        """
        rows, cols = self._region(region)
        th = self._threshold_or(threshold)
        r = self._removal[rows, cols]
        g = r[r > th]
        frac = g.size / r.size
        if g.size == 0:
            return Uniformity(math.nan, 0.0)
        return Uniformity(float(g.std() / g.mean()), float(frac))

    # --- interpolation (hot path) ----------------------------------------------------------

    def _bilinear(self, x, y):
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if not (np.isfinite(x).all() and np.isfinite(y).all()):
            raise ValueError("x and y must be finite (got NaN or inf)")
        x, y = np.broadcast_arrays(x, y)
        x0, y0, width, height = self._patch
        inside = (x >= x0) & (x <= x0 + width) & (y >= y0) & (y <= y0 + height)
        fx = (x - self._x[0]) / self._res
        fy = (y - self._y[0]) / self._res
        in_x = (fx >= 0.0) & (fx <= self._nx - 1)
        in_y = (fy >= 0.0) & (fy <= self._ny - 1)
        fx = np.clip(fx, 0.0, self._nx - 1)
        fy = np.clip(fy, 0.0, self._ny - 1)
        i = np.minimum(fx.astype(np.intp), self._nx - 2)
        j = np.minimum(fy.astype(np.intp), self._ny - 2)
        tx, ty = fx - i, fy - j
        h = self._h
        return inside, in_x, in_y, tx, ty, h[j, i], h[j, i + 1], h[j + 1, i], h[j + 1, i + 1]

    def height_at(self, x, y) -> np.ndarray:
        """Bilinear interpolation of the current heights at ``(x, y)``, m; 0 outside the patch.

        Between the outermost cell centres and the patch edge the edge values
        are held. Vectorised (numpy indexing only): meant to be called every
        control step for a few tens of points.

        Parameters
        ----------
        x, y : array_like
            Coordinates in the patch frame, m, broadcast; NaN raises.

        Returns
        -------
        numpy.ndarray
            Heights, m, of the broadcast shape.
        """
        inside, _, _, tx, ty, h00, h10, h01, h11 = self._bilinear(x, y)
        v = (1.0 - ty) * ((1.0 - tx) * h00 + tx * h10) + ty * ((1.0 - tx) * h01 + tx * h11)
        return np.where(inside, v, 0.0)

    def gradient_at(self, x, y) -> np.ndarray:
        """Gradient ``(dh/dx, dh/dy)`` of the bilinear interpolant at ``(x, y)``, dimensionless.

        Zero outside the patch, and along an axis where the point lies
        between the last cell centre and the patch edge (the held edge value).

        Parameters
        ----------
        x, y : array_like
            Coordinates in the patch frame, m, broadcast; NaN raises.

        Returns
        -------
        numpy.ndarray
            Shape ``broadcast_shape + (2,)``: ``[..., 0]`` is ``dh/dx``, ``[..., 1]`` ``dh/dy``.
        """
        inside, in_x, in_y, tx, ty, h00, h10, h01, h11 = self._bilinear(x, y)
        gx = ((1.0 - ty) * (h10 - h00) + ty * (h11 - h01)) / self._res
        gy = ((1.0 - tx) * (h01 - h00) + tx * (h11 - h10)) / self._res
        return np.stack([np.where(inside & in_x, gx, 0.0), np.where(inside & in_y, gy, 0.0)],
                        axis=-1)

    # --- history ---------------------------------------------------------------------------

    def snapshot(self) -> RemovalSnapshot:
        """A frozen copy of the state (heights, removal, volume, time), for a pass history."""
        return RemovalSnapshot(self._h.copy(), self._removal.copy(), self._volume,
                               self._elapsed, self._max_step)

    def restore(self, snapshot: RemovalSnapshot) -> None:
        """Set the state back to ``snapshot`` (taken from a map of the same shape)."""
        if not isinstance(snapshot, RemovalSnapshot):
            raise ValueError(f"snapshot must be a RemovalSnapshot, got {type(snapshot).__name__}")
        if snapshot.heights.shape != self._h.shape:
            raise ValueError(f"snapshot has shape {snapshot.heights.shape}, "
                             f"the map {self._h.shape}")
        self._h = snapshot.heights.copy()
        self._removal = snapshot.removal_depth.copy()
        self._volume = snapshot.removed_volume
        self._elapsed = snapshot.elapsed_time
        self._max_step = snapshot.max_step_depth

    def copy(self) -> RemovalMap:
        """An independent copy of the map (arrays copied)."""
        new = _copy.copy(self)
        new._h = self._h.copy()
        new._removal = self._removal.copy()
        return new


@functools.lru_cache(maxsize=256)
def _sector_area(r1: float, r2: float, angle: float) -> float:
    """:func:`contact_sector_area` of the (few) angles a run meets, computed once each."""
    return float(contact_sector_area(r1, r2, angle))


def _sector_box(c, u, r_lo: float, r_hi: float, half: float, margin: float):
    """``(x_lo, x_hi, y_lo, y_hi)`` of the annular sector around ``c``: radii
    ``[r_lo, r_hi]``, angles within ``half + margin`` of the direction ``u`` (``half + margin
    < pi``). The extremes are the arcs' ends and the arcs' points facing +-x, +-y."""
    a = math.atan2(u[1], u[0])
    lo, hi = a - half - margin, a + half + margin
    angles = [lo, hi] + [k * math.pi / 2.0 for k in range(-4, 5)
                         if lo < k * math.pi / 2.0 < hi]
    xs, ys = [], []
    for phi in angles:
        cp, sp = math.cos(phi), math.sin(phi)
        for r in (r_lo, r_hi):
            xs.append(c[0] + r * cp)
            ys.append(c[1] + r * sp)
    return min(xs), max(xs), min(ys), max(ys)
