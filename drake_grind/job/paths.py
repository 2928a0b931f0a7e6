"""Scan paths on a surface patch and the TCP poses that follow them (paper Sections 4.3, 5.1).

Two stages:

1. **Planar scan paths** in a surface's ``(x, y)`` parameters, on a rectangular
   patch ``(x0, y0, width, height)`` (m): :func:`zigzag_path` (the paper's
   choice), :func:`spiral_path` and :func:`hilbert_path` (the other two the
   paper lists in Section 5.1). Each returns a :class:`ScanPath`: the taught
   points in order, plus which segments are grinding tracks and which are feed
   moves between tracks.
2. **TCP poses** on a surface (:func:`drake_grind.job.taught_path.tcp_poses`, in its own
   module): each taught point is lifted
   onto the surface, the tool axis is set against the surface normal and the
   wheel is tilted by the paper's minimum tilt (Section 2.2, Eq. 3) about the
   axis that lifts its rim along the direction of largest curvature. The
   result is a :class:`TaughtPath` of ``RigidTransform`` poses ``X_WT``.

The paper's three step sizes (Section 5.1)
------------------------------------------
"the trajectory spacing was set to 20 mm, the grinding step size to 25 mm,
and the feed step size to 20 mm", on a 200 x 300 mm patch, zigzag. The text
does not define the terms. The reading used here (and the defaults of
:func:`zigzag_path_mm`):

* ``track_spacing`` (trajectory spacing, 20 mm): distance between adjacent
  parallel grinding tracks (the pitch of the zigzag).
* ``grinding_step`` (grinding step size, 25 mm): distance between consecutive
  taught points ALONG a track (the robot is taught a point every 25 mm).
* ``feed_step`` (feed step size, 20 mm): distance between taught points on the
  cross-track FEED move that joins the end of one track to the start of the
  next. Because it equals the track spacing, the paper's feed move is one
  20 mm step with no intermediate point; this is then the same as the other
  common reading, "the feed step is the lateral offset between tracks", which
  makes the two 20 mm figures one quantity stated twice.

Each number is a separate argument, so another reading (e.g. a finer
discretised feed move) is one argument away; ``feed_step=None`` means "one
straight segment per feed move".

Conventions
-----------
SI inside (m, rad); mm and degrees only in names ending ``_mm`` / ``_deg`` and
in :func:`plot_path`. The path is the path of the wheel CENTRE (the TCP):
tracks run along the patch's edges, so the wheel overhangs the patch by its
radius there; pass a smaller patch to keep the wheel inside.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from drake_grind.validation import (
    check_choice,
    check_finite,
    check_finite_array,
    check_int_range,
    check_positive,
)

if TYPE_CHECKING:
    from drake_grind.job.taught_path import TaughtPath

__all__ = [
    "PAPER_PATCH",
    "PAPER_TRACK_SPACING",
    "PAPER_GRINDING_STEP",
    "PAPER_FEED_STEP",
    "ScanPath",
    "zigzag_path",
    "zigzag_path_mm",
    "spiral_path",
    "hilbert_path",
    "plot_path",
]

#: The experiment's patch ``(x0, y0, width, height)``, m. Source: paper Section 5.1 (200 x 300 mm).
#: ASSUMPTION: origin at (0, 0) and the 300 mm side along y (the paper gives neither).
PAPER_PATCH = (0.0, 0.0, 0.200, 0.300)

#: Distance between adjacent zigzag tracks, m. Source: paper Section 5.1 ("trajectory spacing").
PAPER_TRACK_SPACING = 0.020

#: Distance between taught points along a track, m. Source: paper Section 5.1 ("grinding step").
PAPER_GRINDING_STEP = 0.025

#: Distance between taught points on a feed move, m. Source: paper Section 5.1 ("feed step");
#: the reading is this module's (see the module docstring).
PAPER_FEED_STEP = 0.020

_KINDS = ("track", "feed")
# Relative slack for "is L an integer multiple of step" (0.3 / 0.025 is 11.999...).
_EPS = 1e-9


# ---------------------------------------------------------------------------
# Checks
# ---------------------------------------------------------------------------

def _check_patch(patch, name: str = "patch") -> tuple[float, float, float, float]:
    """Return ``patch`` as four floats ``(x0, y0, width, height)``; raise if it is not one."""
    try:
        vals = [float(v) for v in patch]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be (x0, y0, width, height) in m, got {patch!r}") from None
    if len(vals) != 4:
        raise ValueError(f"{name} must be (x0, y0, width, height) in m, "
                         f"got {len(vals)} values: {patch!r}")
    x0 = check_finite(f"{name} x0", vals[0])
    y0 = check_finite(f"{name} y0", vals[1])
    w = check_positive(f"{name} width", vals[2], "m")
    h = check_positive(f"{name} height", vals[3], "m")
    return x0, y0, w, h


def _check_step(name: str, value, limit: float, what: str) -> float:
    """Return ``value``; raise unless ``0 < value <= limit`` (``what`` names the limit)."""
    x = check_positive(name, value, "m")
    if x > limit * (1.0 + _EPS):
        raise ValueError(f"{name} must be in (0, {limit!r}] m (at most {what}), got {x!r} m")
    return x


def _n_segments(length: float, step: float) -> int:
    """Fewest equal segments of ``length`` none longer than ``step`` (at least 1)."""
    return max(1, math.ceil(length / step - _EPS))


def _mm(xy) -> str:
    return f"({xy[0] * 1e3:.1f}, {xy[1] * 1e3:.1f}) mm"


# ---------------------------------------------------------------------------
# The path container
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class ScanPath:
    """An ordered polyline of taught points in a surface's ``(x, y)`` parameters.

    Attributes
    ----------
    xy : numpy.ndarray
        ``(N, 2)`` taught points, m, in visiting order (read-only copy).
    kind : str
        Generator name: ``"zigzag"``, ``"spiral"``, ``"hilbert"`` or a user's own.
    segment_kinds : numpy.ndarray
        ``(N - 1,)`` strings, ``"track"`` (grinding along a track) or ``"feed"``
        (the move from one track to the next) for the segment from point ``i``
        to ``i + 1``. Spiral and Hilbert paths are all ``"track"``. Empty and
        ``None`` both mean all ``"track"``.
    patch : tuple of float or None
        The patch ``(x0, y0, width, height)`` (m) the path was planned on; the
        default patch of :meth:`coverage` and :func:`plot_path`.
    meta : dict
        Generator parameters and derived counts (e.g. ``n_tracks``,
        ``track_pitch``), SI; for information only.

    Examples
    --------
    >>> p = zigzag_path_mm((0, 0, 200, 300))
    >>> p.n_points, round(p.length, 6)
    (143, 3.5)
    """

    xy: np.ndarray
    kind: str = "custom"
    segment_kinds: np.ndarray | None = None
    patch: tuple[float, float, float, float] | None = None
    meta: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        xy = check_finite_array("xy", self.xy)
        if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] < 1:
            raise ValueError(f"xy must have shape (N, 2) with N >= 1, got shape {xy.shape}")
        xy = xy.copy()
        xy.setflags(write=False)
        object.__setattr__(self, "xy", xy)
        if not isinstance(self.kind, str) or not self.kind:
            raise ValueError(f"kind must be a non-empty string, got {self.kind!r}")
        n_seg = xy.shape[0] - 1
        sk = self.segment_kinds
        if sk is None or (np.size(sk) == 0 and n_seg > 0):
            sk = np.full(n_seg, "track")
        sk = np.asarray(sk, dtype=str).reshape(-1)
        if sk.shape != (n_seg,):
            raise ValueError(f"segment_kinds must have N - 1 = {n_seg} entries, got {sk.size}")
        bad = ~np.isin(sk, _KINDS)
        if np.any(bad):
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(f"segment_kinds entries must be one of {list(_KINDS)}; "
                             f"entry {i} is {sk[i]!r}")
        sk = sk.astype("<U5")
        sk.setflags(write=False)
        object.__setattr__(self, "segment_kinds", sk)
        if self.patch is not None:
            object.__setattr__(self, "patch", _check_patch(self.patch))

    @property
    def n_points(self) -> int:
        """Number of taught points ``N``."""
        return int(self.xy.shape[0])

    @property
    def length(self) -> float:
        """Polyline length (sum of segment lengths), m."""
        return float(np.sum(np.linalg.norm(np.diff(self.xy, axis=0), axis=1)))

    @property
    def point_kinds(self) -> np.ndarray:
        """``(N,)`` per-point label: ``"feed"`` for a point strictly inside a feed move
        (both neighbouring segments are feed), else ``"track"``."""
        sk = self.segment_kinds
        before = np.concatenate([["track"], sk])   # segment arriving at the point
        after = np.concatenate([sk, ["track"]])    # segment leaving it
        return np.where((before == "feed") & (after == "feed"), "feed", "track")

    def segment_lengths(self, kind: str | None = None) -> np.ndarray:
        """Lengths of the segments (m), all or only those of ``kind`` (``"track"``/``"feed"``)."""
        seg = np.linalg.norm(np.diff(self.xy, axis=0), axis=1)
        if kind is None:
            return seg
        check_choice("kind", kind, _KINDS)
        return seg[self.segment_kinds == kind]

    def runs(self, kind: str = "track") -> list[np.ndarray]:
        """Maximal runs of consecutive ``kind`` segments, each as an ``(M, 2)`` array of points (m).

        For a zigzag, ``runs("track")`` is the list of tracks.
        """
        check_choice("kind", kind, _KINDS)
        out, start = [], None
        for i, k in enumerate(self.segment_kinds):
            if k == kind and start is None:
                start = i
            elif k != kind and start is not None:
                out.append(self.xy[start:i + 1])
                start = None
        if start is not None:
            out.append(self.xy[start:])
        return out

    def as_mm(self) -> np.ndarray:
        """The taught points in mm, ``(N, 2)`` (a new array)."""
        return self.xy * 1e3

    def coverage(self, wheel_radius: float, patch=None, resolution: float = 1e-3) -> float:
        """Fraction of the patch area within ``wheel_radius`` of the polyline.

        The patch is rasterised into square-ish cells no larger than
        ``resolution`` on a side; a cell counts as covered when its CENTRE lies
        within ``wheel_radius`` of any segment of the polyline (distance to the
        segment, not to its end points). The result converges to the exact area
        fraction as ``resolution -> 0`` (error of order ``resolution`` times the
        perimeter of the covered set over the patch area).

        Parameters
        ----------
        wheel_radius : float
            Radius of the disc swept by the wheel, m, > 0 (0.0375 m for the
            paper's 75 mm end face).
        patch : tuple of float, optional
            ``(x0, y0, width, height)``, m; default the path's own ``patch``.
        resolution : float, optional
            Largest raster cell side, m, > 0. Default 1 mm. At most 4e6 cells.

        Returns
        -------
        float
            Covered fraction in ``[0, 1]``.
        """
        r = check_positive("wheel_radius", wheel_radius, "m")
        if patch is None:
            if self.patch is None:
                raise ValueError("patch must be given: this ScanPath has no patch of its own")
            patch = self.patch
        x0, y0, w, h = _check_patch(patch)
        res = check_positive("resolution", resolution, "m")
        nx, ny = max(1, math.ceil(w / res - _EPS)), max(1, math.ceil(h / res - _EPS))
        if nx * ny > 4_000_000:
            raise ValueError(f"resolution = {res!r} m gives {nx} x {ny} cells (> 4e6); "
                             f"use a coarser resolution")
        gx = x0 + (np.arange(nx) + 0.5) * (w / nx)
        gy = y0 + (np.arange(ny) + 0.5) * (h / ny)
        return float(np.mean(_covered_mask(gx, gy, self.xy, r)))


def _covered_mask(gx: np.ndarray, gy: np.ndarray, xy: np.ndarray, r: float) -> np.ndarray:
    """``(len(gx), len(gy))`` mask of grid points within ``r`` of the polyline ``xy`` (N, 2).

    Each segment is tested only against the grid points inside its bounding
    box grown by ``r`` (the grid axes ``gx``, ``gy`` are sorted).
    """
    mask = np.zeros((gx.size, gy.size), dtype=bool)
    r2 = r * r
    segs = [(xy[0], xy[0])] if xy.shape[0] == 1 else zip(xy[:-1], xy[1:], strict=True)
    for a, b in segs:
        i0, i1 = np.searchsorted(gx, [min(a[0], b[0]) - r, max(a[0], b[0]) + r], side="left")
        j0, j1 = np.searchsorted(gy, [min(a[1], b[1]) - r, max(a[1], b[1]) + r], side="left")
        if i0 >= i1 or j0 >= j1:
            continue
        qx = gx[i0:i1, None] - a[0]
        qy = gy[None, j0:j1] - a[1]
        ab = b - a
        L2 = float(ab @ ab)
        t = np.clip((qx * ab[0] + qy * ab[1]) / L2, 0.0, 1.0) if L2 > 0.0 else 0.0
        d2 = (qx - t * ab[0]) ** 2 + (qy - t * ab[1]) ** 2
        mask[i0:i1, j0:j1] |= d2 <= r2
    return mask


def _subdivide(points: np.ndarray, max_step: float) -> tuple[np.ndarray, np.ndarray]:
    """Split each segment of ``points`` into equal parts no longer than ``max_step``.

    Returns the new points and, for each new segment, the index of the original segment.
    """
    out, src = [points[:1]], []
    for i in range(points.shape[0] - 1):
        a, b = points[i], points[i + 1]
        n = _n_segments(float(np.linalg.norm(b - a)), max_step)
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + t * (b - a))
        src.extend([i] * n)
    return np.concatenate(out), np.asarray(src, dtype=int)


# ---------------------------------------------------------------------------
# Generators
# ---------------------------------------------------------------------------

def zigzag_path(patch, *, track_spacing: float, grinding_step: float,
                feed_step: float | None = None, direction: str = "auto",
                fit_tracks: bool = False) -> ScanPath:
    """Boustrophedon (zigzag) scan of a rectangular patch (the paper's Fig. 21b path).

    Parallel tracks run along the ``direction`` axis, ``track_spacing`` apart
    across it, alternately forward and back; consecutive tracks are joined at
    their ends by a straight cross-track feed move. The first track starts at
    the patch corner ``(x0, y0)``. See the module docstring for how the paper's
    three step sizes map onto the arguments.

    Track rule (``W`` = patch size across the tracks, ``s`` = ``track_spacing``):

    * ``fit_tracks=False`` (default): ``floor(W / s) + 1`` tracks at exactly
      ``s`` apart from the first edge; if ``W`` is not a multiple of ``s`` a
      strip narrower than ``s`` is left beyond the last track (within reach of
      the wheel whenever ``s`` is below its diameter).
    * ``fit_tracks=True``: ``ceil(W / s) + 1`` tracks at the pitch
      ``W / ceil(W / s) <= s``, so both edges carry a track.

    Along a track of length ``L`` the taught points split it into
    ``ceil(L / grinding_step)`` equal steps (both ends included), i.e. exactly
    ``grinding_step`` apart when ``L`` is a multiple of it, slightly closer
    otherwise. A feed move is split likewise by ``feed_step``.

    Parameters
    ----------
    patch : tuple of float
        ``(x0, y0, width, height)``, m; width along x, height along y, both > 0.
    track_spacing : float
        Distance between adjacent tracks, m, in ``(0, W]``.
    grinding_step : float
        Largest distance between taught points along a track, m, in ``(0, L]``.
    feed_step : float or None, optional
        Largest distance between taught points on a feed move, m, in
        ``(0, track_spacing]``; ``None`` (default) makes each feed move one segment,
        as does any ``feed_step`` >= the track pitch.
    direction : {"auto", "x", "y"}, optional
        Axis the tracks run along. ``"auto"`` (default): the patch's longer
        side (x for a square patch).
    fit_tracks : bool, optional
        Track rule, see above. Default False.

    Returns
    -------
    ScanPath
        ``kind="zigzag"``; ``meta`` holds ``n_tracks``, ``track_pitch``,
        ``track_length``, ``points_per_track``, ``direction``.

    Examples
    --------
    >>> p = zigzag_path((0, 0, 0.2, 0.3), track_spacing=0.02, grinding_step=0.025,
    ...                 feed_step=0.02)
    >>> p.meta["n_tracks"], p.meta["points_per_track"], p.n_points
    (11, 13, 143)
    """
    x0, y0, w, h = _check_patch(patch)
    direction = check_choice("direction", direction, ("auto", "x", "y"))
    if direction == "auto":
        direction = "y" if h > w else "x"
    if not isinstance(fit_tracks, bool | np.bool_):
        raise ValueError(f"fit_tracks must be True or False, got {fit_tracks!r}")
    # u: along the tracks, v: across them.
    if direction == "x":
        u0, v0, L, W, across = x0, y0, w, h, "height"
    else:
        u0, v0, L, W, across = y0, x0, h, w, "width"
    s = _check_step("track_spacing", track_spacing, W, f"the patch {across} across the tracks")
    g = _check_step("grinding_step", grinding_step, L, "the track length")
    if fit_tracks:
        n_gaps = _n_segments(W, s)
        pitch = W / n_gaps
    else:
        n_gaps = math.floor(W / s + _EPS)
        pitch = s
    f = None if feed_step is None else _check_step("feed_step", feed_step, s,
                                                   "track_spacing")
    n_tracks = n_gaps + 1
    n_along = _n_segments(L, g)
    u_track = u0 + L * np.arange(n_along + 1) / n_along
    n_feed = 1 if f is None else _n_segments(pitch, f)

    uv, kinds = [], []
    for i in range(n_tracks):
        v = v0 + i * pitch
        u = u_track if i % 2 == 0 else u_track[::-1]
        if i > 0:   # the feed move from the previous track's end: intermediate points only
            v_prev = v - pitch
            t = np.arange(1, n_feed)[:, None] / n_feed
            inter = np.column_stack([np.full(n_feed - 1, u[0]), v_prev + t[:, 0] * pitch])
            uv.append(inter)
            kinds.extend(["feed"] * n_feed)
        uv.append(np.column_stack([u, np.full_like(u, v)]))
        kinds.extend(["track"] * n_along)
    uv = np.concatenate(uv)
    xy = uv if direction == "x" else uv[:, ::-1]
    meta = dict(n_tracks=n_tracks, track_pitch=pitch, track_length=L,
                points_per_track=n_along + 1, grinding_step=L / n_along,
                feed_segments=n_feed, direction=direction)
    return ScanPath(xy=xy, kind="zigzag", segment_kinds=np.asarray(kinds),
                    patch=(x0, y0, w, h), meta=meta)


def zigzag_path_mm(patch_mm, track_spacing_mm: float = 20.0, grinding_step_mm: float = 25.0,
                   feed_step_mm: float | None = 20.0, *, direction: str = "auto",
                   fit_tracks: bool = False) -> ScanPath:
    """:func:`zigzag_path` with its lengths in mm; the defaults are the paper's Section 5.1.

    Parameters
    ----------
    patch_mm : tuple of float
        ``(x0, y0, width, height)``, mm; the paper's is 200 x 300 mm.
    track_spacing_mm, grinding_step_mm : float, optional
        Track spacing and grinding step, mm. Defaults 20 and 25 mm (paper).
    feed_step_mm : float or None, optional
        Feed step, mm; default 20 mm (paper). ``None``: one segment per feed move.
    direction, fit_tracks
        As in :func:`zigzag_path`.

    Returns
    -------
    ScanPath
        In m, like every path of this module.
    """
    x0, y0, w, h = _check_patch(patch_mm, "patch_mm")
    feed = None if feed_step_mm is None else check_finite("feed_step_mm", feed_step_mm) * 1e-3
    return zigzag_path((x0 * 1e-3, y0 * 1e-3, w * 1e-3, h * 1e-3),
                       track_spacing=check_finite("track_spacing_mm", track_spacing_mm) * 1e-3,
                       grinding_step=check_finite("grinding_step_mm", grinding_step_mm) * 1e-3,
                       feed_step=feed, direction=direction, fit_tracks=fit_tracks)


def spiral_path(patch, *, spacing: float, step: float) -> ScanPath:
    """Rectangular inward spiral over a patch.

    Starts at the corner ``(x0, y0)`` and runs along the boundary
    counter-clockwise (+x, +y, -x, -y), then each further leg is one
    ``spacing`` inside the parallel leg of the previous loop: the legs are
    ``W, H, W, H - s, W - s, H - 2s, W - 2s, ...`` long, stopping at the first
    leg of length <= 0. Adjacent parallel legs are therefore ``spacing`` apart
    and the whole spiral lies in the closed patch. Each leg is split into equal
    steps no longer than ``step`` (corners included). All segments are
    ``"track"``: a spiral has no separate feed move.

    Parameters
    ----------
    patch : tuple of float
        ``(x0, y0, width, height)``, m.
    spacing : float
        Distance between loops, m, in ``(0, min(width, height)]``.
    step : float
        Largest distance between taught points, m, in ``(0, max(width, height)]``.

    Returns
    -------
    ScanPath
        ``kind="spiral"``; ``meta`` holds ``n_legs``.
    """
    x0, y0, w, h = _check_patch(patch)
    s = _check_step("spacing", spacing, min(w, h), "the patch's shorter side")
    st = _check_step("step", step, max(w, h), "the patch's longer side")
    dirs = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    tol = _EPS * max(w, h)
    corners = [np.array([x0, y0])]
    k = 0
    while True:
        if k == 0:
            leg = w
        elif k % 2 == 0:
            leg = w - s * (k // 2 - 1)
        else:
            leg = h - s * ((k - 1) // 2)
        if leg <= tol:
            break
        corners.append(corners[-1] + leg * dirs[k % 4])
        k += 1
    xy, _ = _subdivide(np.asarray(corners), st)
    return ScanPath(xy=xy, kind="spiral", patch=(x0, y0, w, h),
                    meta=dict(n_legs=k, spacing=s, step=st))


def _hilbert_d2xy(order: int) -> np.ndarray:
    """Integer cell coordinates ``(4**order, 2)`` of the Hilbert curve, in visiting order."""
    n = 1 << order
    t = np.arange(n * n)
    x = np.zeros_like(t)
    y = np.zeros_like(t)
    s = 1
    while s < n:
        rx = 1 & (t // 2)
        ry = 1 & (t ^ rx)
        flip = (ry == 0) & (rx == 1)
        x = np.where(flip, s - 1 - x, x)
        y = np.where(flip, s - 1 - y, y)
        swap = ry == 0
        x, y = np.where(swap, y, x), np.where(swap, x, y)
        x = x + s * rx
        y = y + s * ry
        t = t // 4
        s *= 2
    return np.column_stack([x, y])


def hilbert_path(patch, *, order: int | None = None, spacing: float | None = None,
                 max_step: float | None = None) -> ScanPath:
    """Hilbert curve scaled to a (possibly non-square) patch.

    The order-``n`` curve visits the centres of a ``2^n x 2^n`` grid of cells;
    x and y are scaled independently, so a cell is ``width / 2^n`` by
    ``height / 2^n`` and the curve keeps half a cell from the patch edges.
    Adjacent parallel runs of the curve are one cell apart.

    Parameters
    ----------
    patch : tuple of float
        ``(x0, y0, width, height)``, m.
    order : int, optional
        Curve order ``n`` in ``[1, 10]``. Give exactly one of ``order`` and ``spacing``.
    spacing : float, optional
        Largest allowed cell size (distance between adjacent runs), m, in
        ``(0, max(width, height)]``; the order is the smallest with
        ``max(width, height) / 2^n <= spacing``.
    max_step : float, optional
        If given, m > 0: split every segment into equal steps no longer than
        this. Without it the path has exactly ``4^n`` points (the vertices).

    Returns
    -------
    ScanPath
        ``kind="hilbert"``; ``meta`` holds ``order`` and the cell size.
    """
    x0, y0, w, h = _check_patch(patch)
    if (order is None) == (spacing is None):
        raise ValueError("give exactly one of order and spacing, got "
                         f"order={order!r}, spacing={spacing!r}")
    if order is not None:
        n = check_int_range("order", order, 1, 10)
    else:
        sp = _check_step("spacing", spacing, max(w, h), "the patch's longer side")
        n = max(1, math.ceil(math.log2(max(w, h) / sp) - _EPS))
        if n > 10:
            raise ValueError(f"spacing = {sp!r} m needs a Hilbert order of {n} on this patch; "
                             f"at most 10 is supported (spacing >= {max(w, h) / 1024!r} m)")
    cells = 1 << n
    ij = _hilbert_d2xy(n).astype(float)
    xy = np.column_stack([x0 + (ij[:, 0] + 0.5) * (w / cells),
                          y0 + (ij[:, 1] + 0.5) * (h / cells)])
    if max_step is not None:
        xy, _ = _subdivide(xy, check_positive("max_step", max_step, "m"))
    return ScanPath(xy=xy, kind="hilbert", patch=(x0, y0, w, h),
                    meta=dict(order=n, cell_width=w / cells, cell_height=h / cells))


# ---------------------------------------------------------------------------
# Plot
# ---------------------------------------------------------------------------

def plot_path(path: ScanPath | TaughtPath, patch: Sequence[float] | None = None, ax=None):
    """Plot a scan path in mm: tracks solid, feed moves dashed, taught points dotted.

    Parameters
    ----------
    path : ScanPath or TaughtPath
        The path (a TaughtPath is drawn through its planar ``path``).
    patch : tuple of float, optional
        ``(x0, y0, width, height)``, m, drawn as a grey outline; default the
        path's own patch.
    ax : matplotlib.axes.Axes, optional
        Axes to draw in; default a new ``matplotlib.figure.Figure`` (no pyplot state).

    Returns
    -------
    matplotlib.figure.Figure
        The figure holding the axes (``ax.figure`` when ``ax`` is given).
    """
    from matplotlib.patches import Rectangle

    from drake_grind.job.taught_path import TaughtPath  # the second stage, built on this one

    if isinstance(path, TaughtPath):
        path = path.path
    if not isinstance(path, ScanPath):
        raise TypeError(f"path must be a ScanPath or TaughtPath, got {type(path).__name__}")
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=(5.0, 6.0), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    patch = path.patch if patch is None else _check_patch(patch)
    if patch is not None:
        x0, y0, w, h = (1e3 * v for v in patch)
        ax.add_patch(Rectangle((x0, y0), w, h, fill=False, ec="0.5", ls=":", lw=1.0,
                               label="patch"))
    mm = path.as_mm()
    styles = {"track": dict(color="C0", ls="-", lw=1.5), "feed": dict(color="C1", ls="--", lw=1.2)}
    labelled = set()
    sk = path.segment_kinds
    start = 0
    for i in range(1, sk.size + 1):
        if i == sk.size or sk[i] != sk[start]:
            kind = str(sk[start])
            ax.plot(mm[start:i + 1, 0], mm[start:i + 1, 1], **styles[kind],
                    label=None if kind in labelled else kind)
            labelled.add(kind)
            start = i
    ax.plot(mm[:, 0], mm[:, 1], ".", color="k", ms=3, label="taught points")
    ax.plot(mm[0, 0], mm[0, 1], "o", color="C2", ms=6, label="start")
    ax.plot(mm[-1, 0], mm[-1, 1], "s", color="C3", ms=6, label="end")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"{path.kind}: {path.n_points} points, {path.length * 1e3:.0f} mm")
    ax.legend(loc="best", fontsize="small", frameon=False)
    return fig
