"""Plane-slicer raster on a surface patch (ROS-Industrial noether's method).

noether's ``PlaneSlicerRasterPlanner`` cuts a mesh with parallel planes at the
line spacing and resamples each cut at the point spacing. Here the surface is a
graph over its frame P (a mesh patch's best-fit plane, :mod:`drake_grind.models.mesh_surface`,
or any :class:`~drake_grind.models.workpiece.GraphSurface`), and the cutting planes contain
P's z axis (the plane normal of a mesh patch), so each cut is the surface over a
straight line of the patch rectangle::

    plane k:   c . (x, y) = o_k,     c = (-sin a, cos a),   a = the raster angle
    cut k:     s -> p(x0_k + s t),   t = (cos a, sin a)     (the surface point over it)

The planes are ``spacing`` apart (measured across them, the same in P's xy as in
3-D since they contain z), the first and the last on the patch's extreme corners
along ``c`` shrunk inwards by half the left-over; each cut is resampled at equal
steps of its **3-D arc length** no longer than ``step`` (the grinding step
along the surface, where a zigzag spaces its points in the plane), both ends
kept. Consecutive cuts are joined alternately at their ends (a raster with
connections), by a straight feed move split at ``feed_step``. The tool axis and
the tilt at every point are then :func:`drake_grind.job.taught_path.tcp_poses`'s, as
for every path.
"""

from __future__ import annotations

import math

import numpy as np

from drake_grind.job.paths import ScanPath, _check_patch, _n_segments, _subdivide
from drake_grind.validation import check_positive, check_range

__all__ = ["plane_slicer_path"]


def _clip(p0: np.ndarray, t: np.ndarray, patch) -> tuple[float, float] | None:
    """Parameter interval of the line ``p0 + s t`` inside the rectangle, or None."""
    x0, y0, w, h = patch
    lo, hi = -math.inf, math.inf
    for k, (a, b) in enumerate(((x0, x0 + w), (y0, y0 + h))):
        if abs(t[k]) < 1e-15:
            if not a - 1e-12 <= p0[k] <= b + 1e-12:
                return None
            continue
        s1, s2 = sorted(((a - p0[k]) / t[k], (b - p0[k]) / t[k]))
        lo, hi = max(lo, s1), min(hi, s2)
    return (lo, hi) if hi - lo > 1e-9 else None


def _clip_polygon(p0: np.ndarray, t: np.ndarray, polygon: np.ndarray) -> list[tuple]:
    """Parameter intervals of the line ``p0 + s t`` inside a closed polygon (even-odd rule):
    the crossings with its edges, sorted and paired."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    e = b - a
    den = t[0] * e[:, 1] - t[1] * e[:, 0]
    ok = np.abs(den) > 1e-15
    d = a - p0
    s = np.where(ok, (d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0]) / np.where(ok, den, 1.0), np.nan)
    u = np.where(ok, (d[:, 0] * t[1] - d[:, 1] * t[0]) / np.where(ok, den, 1.0), np.nan)
    # Half-open edges [a, b) so that a line through a vertex crosses once.
    hit = ok & (u >= 0.0) & (u < 1.0)
    cuts = np.sort(s[hit])
    return [(float(cuts[i]), float(cuts[i + 1])) for i in range(0, len(cuts) - 1, 2)
            if cuts[i + 1] - cuts[i] > 1e-9]


def plane_slicer_path(surface, patch, *, spacing: float, step: float, angle_deg: float = 0.0,
                      feed_step: float | None = None, resolution: float = 5e-4,
                      polygon=None) -> ScanPath:
    """A raster of plane cuts over ``patch``, each resampled along the surface.

    Parameters
    ----------
    surface : GraphSurface
        The surface (its ``point(x, y)`` is used to measure the cuts' arc length).
    patch : tuple of float
        ``(x0, y0, width, height)`` in the surface's frame, m.
    spacing : float
        Distance between the cutting planes (the track spacing), m, > 0.
    step : float
        Largest distance between taught points along a cut, measured on the surface, m, > 0.
    angle_deg : float, optional
        Raster angle: the direction of the cuts from P's x axis, deg, in [-90, 90].
        Default 0 (cuts along x).
    feed_step : float or None, optional
        Largest distance between taught points on a feed move, m; None: one segment.
    resolution : float, optional
        Sampling of each cut for its arc length, m, > 0. Default 0.5 mm.
    polygon : array_like, optional
        ``(k, 2)`` boundary (m, in P's xy, inside ``patch``) to clip the cuts to instead of
        the rectangle; a cut that crosses it several times (a concave polygon) gives one
        track per piece. The planes then span the polygon.

    Returns
    -------
    ScanPath
        ``kind="slicer"``; ``meta`` holds ``n_tracks``, ``track_pitch``, ``angle_deg``,
        ``arc_lengths`` (3-D length of each cut, m) and ``grinding_steps`` (the step used
        on each cut, m).

    Examples
    --------
    >>> from drake_grind.models.workpiece import Plane
    >>> p = plane_slicer_path(Plane(), (0, 0, 0.2, 0.3), spacing=0.02, step=0.025)
    >>> p.meta["n_tracks"], p.n_points
    (15, 135)
    """
    x0, y0, w, h = _check_patch(patch)
    s = check_positive("spacing", spacing, "m")
    g = check_positive("step", step, "m")
    a = math.radians(check_range("angle_deg", angle_deg, -90.0, 90.0, "deg"))
    f = None if feed_step is None else check_positive("feed_step", feed_step, "m")
    res = check_positive("resolution", resolution, "m")
    t = np.array([math.cos(a), math.sin(a)])
    c = np.array([-math.sin(a), math.cos(a)])
    corners = np.array([[x0, y0], [x0 + w, y0], [x0, y0 + h], [x0 + w, y0 + h]])
    if polygon is not None:
        polygon = np.asarray(polygon, dtype=float)
        if polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3:
            raise ValueError(f"polygon must be (k, 2) points with k >= 3, got shape "
                             f"{polygon.shape}")
        corners = polygon
    o = corners @ c
    span = float(o.max() - o.min())
    n_gaps = max(1, _n_segments(span, s)) if span > 1e-12 else 0
    # Equal pitch <= spacing; the extreme planes through the extreme corners would cut a
    # single point, so the raster is inset by half a pitch at each end (noether's planes
    # start half a line spacing in from the extent).
    pitch = span / n_gaps if n_gaps else 0.0
    offsets = o.min() + pitch * (np.arange(n_gaps) + 0.5) if n_gaps else np.array([o.min()])
    centre = np.array([x0 + w / 2.0, y0 + h / 2.0])
    xy_all, kinds, lengths, steps = [], [], [], []
    pieces = []
    for ok in offsets:
        p0 = centre + (ok - centre @ c) * c
        if polygon is None:
            iv = _clip(p0, t, (x0, y0, w, h))
            pieces += [] if iv is None else [(p0, iv)]
        else:
            pieces += [(p0, iv) for iv in _clip_polygon(p0, t, polygon)]
    for p0, iv in pieces:
        n_s = max(2, math.ceil((iv[1] - iv[0]) / res) + 1)
        ss = np.linspace(iv[0], iv[1], n_s)
        xy = p0 + ss[:, None] * t
        p = np.asarray(surface.point(xy[:, 0], xy[:, 1]), dtype=float).reshape(-1, 3)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
        L = float(arc[-1])
        n = _n_segments(L, g)
        s_pts = np.interp(np.linspace(0.0, L, n + 1), arc, ss)
        track = p0 + s_pts[:, None] * t
        if len(lengths) % 2 == 1:
            track = track[::-1]
        if xy_all:
            link = np.vstack([xy_all[-1][-1], track[0]])
            if f is not None:
                link, _ = _subdivide(link, f)
            xy_all.append(link[1:-1])
            kinds += ["feed"] * (len(link) - 1)
        xy_all.append(track)
        kinds += ["track"] * n
        lengths.append(L)
        steps.append(L / n)
    xy = np.concatenate(xy_all)
    meta = dict(n_tracks=len(lengths), track_pitch=pitch, angle_deg=math.degrees(a),
                arc_lengths=lengths, grinding_steps=steps)
    return ScanPath(xy=xy, kind="slicer", segment_kinds=np.asarray(kinds),
                    patch=(x0, y0, w, h), meta=meta)
