"""The taught path: scan-path points lifted onto a surface as TCP poses (paper Sections 2.2,
4.3), and the check that the arm reaches them.

The second stage of :mod:`drake_grind.job.paths` (see its docstring for the scan paths
and the conventions): :func:`tcp_poses` lifts each point of a
:class:`~drake_grind.job.paths.ScanPath` onto a surface (any :class:`GrindSurface`), sets
the tool axis against the surface normal and tilts the wheel by the paper's minimum tilt
(Section 2.2, Eq. 3) about the axis that lifts its rim along the direction of largest
curvature; the result is a :class:`TaughtPath` of ``RigidTransform`` poses ``X_WT``.
:func:`check_reach` says which of them an arm cannot reach. SI inside (m, rad).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from drake_grind.job.paths import ScanPath, _mm
from drake_grind.models.contact import PAPER_WHEEL_DIAMETER, min_tilt_angle
from drake_grind.validation import check_positive, check_range

__all__ = ["GrindSurface", "TaughtPath", "tcp_poses", "check_reach"]

@runtime_checkable
class GrindSurface(Protocol):
    """What :func:`tcp_poses` needs of a workpiece surface (duck typed; no base class needed).

    The surface is parametrised by ``(x, y)`` in m (the coordinates of the scan
    paths) and expressed in its own frame P. Every method takes arrays ``x``,
    ``y`` of one shape ``S`` and is vectorised over them.

    Methods
    -------
    point(x, y) -> array (S + (3,))
        Surface point ``p_PS``, m.
    normal(x, y) -> array (S + (3,))
        Unit outward normal, pointing from the material toward the tool.
    principal_curvatures(x, y) -> (k1, k2, d1, d2)
        Principal curvatures ``k1``, ``k2`` (shape S, 1/m) and their unit
        tangent directions ``d1``, ``d2`` (S + (3,), in frame P). The sign of
        ``k`` is not used (only ``|k|``; by convention ``k > 0`` where the
        surface is concave as seen by the tool) and the order does not matter:
        :func:`tcp_poses` picks whichever has the larger ``|k|`` (``k1`` on a tie).
    contains(x, y) -> bool array (S)
        Whether ``(x, y)`` lies on the surface patch that these describe.
    """

    def point(self, x, y): ...

    def normal(self, x, y): ...

    def principal_curvatures(self, x, y): ...

    def contains(self, x, y): ...


@dataclass(frozen=True)
class TaughtPath:
    """TCP poses along a scan path on a surface.

    Attributes
    ----------
    X_WT : list of pydrake.math.RigidTransform
        Pose of the TCP frame T in world W at each taught point. T's origin is
        the surface point; +z is the tool axis, pointing INTO the workpiece;
        +x follows the direction of travel; ``y = z x x``.
    tilt_angle : numpy.ndarray
        ``(N,)`` tilt of the tool axis from ``-normal``, rad.
    curvature_radius : numpy.ndarray
        ``(N,)`` radius ``1 / |k|`` of the largest principal curvature, m (``inf`` if flat).
    tilt_axis_W : numpy.ndarray
        ``(N, 3)`` unit axis the tool was tilted about, expressed in W
        (``d_max x normal``; see :func:`tcp_poses`).
    path : ScanPath
        The planar path the poses were made from.
    """

    X_WT: list
    tilt_angle: np.ndarray
    curvature_radius: np.ndarray
    tilt_axis_W: np.ndarray
    path: ScanPath

    @property
    def n_points(self) -> int:
        """Number of poses."""
        return len(self.X_WT)

    @property
    def p_WT(self) -> np.ndarray:
        """``(N, 3)`` TCP positions in W, m."""
        return np.array([X.translation() for X in self.X_WT])


def _surface_array(surface_name: str, value, shape: tuple) -> np.ndarray:
    try:
        a = np.asarray(value, dtype=float)
        a = np.broadcast_to(a, shape)
    except (TypeError, ValueError):
        raise ValueError(f"surface.{surface_name} returned shape {np.shape(value)}, "
                         f"expected {shape}") from None
    if not np.all(np.isfinite(a)):
        raise ValueError(f"surface.{surface_name} returned non-finite values")
    return a


def _unit_rows(name: str, v: np.ndarray, xy: np.ndarray) -> np.ndarray:
    nrm = np.linalg.norm(v, axis=1)
    bad = nrm < 1e-12
    if np.any(bad):
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(f"{name} is zero at path point {i}, {_mm(xy[i])}")
    return v / nrm[:, None]


def tcp_poses(surface, path: ScanPath, *, wheel_diameter: float = PAPER_WHEEL_DIAMETER,
              tilt_margin_deg: float = 0.0, X_WP: RigidTransform | None = None,
              keep_heading: bool = True) -> TaughtPath:
    """TCP poses that put a tilted bowl wheel on the surface at each taught point.

    At each point, with ``n`` the unit normal (toward the tool) and ``d`` the
    unit tangent direction of the larger ``|k|``:

    * Tilt ``theta = max(min_tilt_angle(R, D), 0) + margin`` with ``R = 1/|k|``
      (paper Eq. 3, :func:`drake_grind.models.contact.min_tilt_angle`); ``R = inf``
      where ``k = 0``, so a flat point is tilted by the margin only.
    * Tool axis ``z = -cos(theta) n + sin(theta) d``: the untilted axis
      ``-n`` (into the workpiece) rotated by ``theta`` about ``a = d x n``,
      which is perpendicular to the plane of ``n`` and ``d``. This lifts the
      end face's rim on the ``+d`` side (toward the tool) and leaves the
      ``-d`` side in contact, as in the paper's Fig. 7a.
    * ``d``'s sign is the surface's at the first point and then kept
      continuous along the path (flipped wherever it would reverse from one
      point to the next), so the wheel does not swap sides between neighbours.
      Flip ``d1``/``d2`` in the surface to tilt the other way.
    * ``x`` is the direction of travel, ``p[i+1] - p[i]`` on the surface (the
      last point uses the segment arriving at it), projected onto the plane
      normal to ``z`` (the tangent plane when ``theta = 0``); ``y = z x x``.
      Where that is degenerate the previous point's ``x`` (for the first
      point: ``a``) is used. With ``keep_heading`` (default) only the first
      point's ``x`` follows the travel; every later ``x`` is the previous one
      projected onto the plane normal to the new ``z``, so the tool keeps its
      heading instead of turning about its axis at every feed move (the bowl
      wheel is axisymmetric; the tilt direction does not depend on ``x``).

    Parameters
    ----------
    surface : GrindSurface
        Any object with the four methods of :class:`GrindSurface`.
    path : ScanPath
        Taught points in the surface's ``(x, y)``, m.
    wheel_diameter : float, optional
        End-face diameter ``D``, m, > 0. Default 0.075 m (paper). Every point
        needs ``R > D / 2``.
    tilt_margin_deg : float, optional
        Extra tilt on top of the minimum, degrees, in ``[0, 45]``. Default 0.
    X_WP : pydrake.math.RigidTransform, optional
        Pose of the surface frame P in world W; default identity.
    keep_heading : bool, optional
        Keep ``x`` from reversing between neighbouring points (see above).

    Returns
    -------
    TaughtPath

    Raises
    ------
    ValueError
        If a path point lies outside the surface (naming the first one: its
        index and ``(x, y)`` in mm), or its curvature radius is ``<= D/2``.
    """
    missing = [m for m in ("point", "normal", "principal_curvatures", "contains")
               if not callable(getattr(surface, m, None))]
    if missing:
        raise TypeError(f"surface must provide point, normal, principal_curvatures and "
                        f"contains (see GrindSurface); missing {missing}")
    if not isinstance(path, ScanPath):
        raise TypeError(f"path must be a ScanPath, got {type(path).__name__}")
    D = check_positive("wheel_diameter", wheel_diameter, "m")
    margin = math.radians(check_range("tilt_margin_deg", tilt_margin_deg, 0.0, 45.0, "deg"))
    if X_WP is None:
        X_WP = RigidTransform()
    elif not isinstance(X_WP, RigidTransform):
        raise TypeError(f"X_WP must be a pydrake RigidTransform or None, got "
                        f"{type(X_WP).__name__}")

    xy = np.asarray(path.xy)
    N = xy.shape[0]
    x, y = xy[:, 0].copy(), xy[:, 1].copy()
    inside = np.broadcast_to(np.asarray(surface.contains(x, y), dtype=bool), (N,))
    if not np.all(inside):
        i = int(np.flatnonzero(~inside)[0])
        raise ValueError(f"path point {i} at (x, y) = {_mm(xy[i])} is outside the surface "
                         f"(surface.contains is False; {int((~inside).sum())} of {N} points are)")

    p = _surface_array("point", surface.point(x, y), (N, 3))
    n = _unit_rows("surface normal", _surface_array("normal", surface.normal(x, y), (N, 3)), xy)
    pc = surface.principal_curvatures(x, y)
    try:
        k1, k2, d1, d2 = pc
    except (TypeError, ValueError):
        raise ValueError("surface.principal_curvatures must return (k1, k2, d1, d2)") from None
    k1 = _surface_array("principal_curvatures k1", k1, (N,))
    k2 = _surface_array("principal_curvatures k2", k2, (N,))
    d1 = _surface_array("principal_curvatures d1", d1, (N, 3))
    d2 = _surface_array("principal_curvatures d2", d2, (N, 3))
    use1 = np.abs(k1) >= np.abs(k2)
    k = np.abs(np.where(use1, k1, k2))
    d = np.where(use1[:, None], d1, d2)
    d = d - np.sum(d * n, axis=1)[:, None] * n          # keep it tangent
    d = _unit_rows("the largest-curvature direction (tangent part)", d, xy)
    if N > 1:                                              # continuous orientation
        flips = np.where(np.sum(d[1:] * d[:-1], axis=1) < 0.0, -1.0, 1.0)
        d = d * np.concatenate([[1.0], np.cumprod(flips)])[:, None]

    with np.errstate(divide="ignore"):
        R = np.where(k > 0.0, 1.0 / np.where(k > 0.0, k, 1.0), np.inf)
    too_tight = ~(R > D / 2.0)
    if np.any(too_tight):
        i = int(np.flatnonzero(too_tight)[0])
        raise ValueError(f"path point {i} at (x, y) = {_mm(xy[i])} has curvature radius "
                         f"{R[i]!r} m; it must be > wheel_diameter/2 = {D / 2.0!r} m")
    theta = np.maximum(np.asarray(min_tilt_angle(R, D), dtype=float), 0.0) + margin

    a = np.cross(d, n)                                     # tilt axis, unit (d is tangent)
    z = -np.cos(theta)[:, None] * n + np.sin(theta)[:, None] * d
    travel = np.empty_like(p)
    if N > 1:
        travel[:-1] = p[1:] - p[:-1]
        travel[-1] = p[-1] - p[-2]
    else:
        travel[:] = a

    R_WP = X_WP.rotation().matrix()
    X_WT = []
    x_prev = a[0]
    for i in range(N):
        xi = None
        order = (x_prev, travel[i], a[i]) if (keep_heading and i > 0) else \
            (travel[i], x_prev, a[i])
        for cand in order:
            c = cand - np.dot(cand, z[i]) * z[i]
            nc = np.linalg.norm(c)
            if nc > 1e-12 * max(1.0, np.linalg.norm(cand)):
                xi = c / nc
                break
        yi = np.cross(z[i], xi)
        X_PT = RigidTransform(RotationMatrix(np.column_stack([xi, yi, z[i]])), p[i])
        X_WT.append(X_WP @ X_PT)
        x_prev = xi
    return TaughtPath(X_WT=X_WT, tilt_angle=theta, curvature_radius=R,
                      tilt_axis_W=a @ R_WP.T, path=path)


def check_reach(X_WT_list: Iterable[RigidTransform] | TaughtPath,
                reach_fn: Callable[[RigidTransform], bool]) -> None:
    """Raise unless ``reach_fn(X_WT)`` is true for every pose, in order.

    Parameters
    ----------
    X_WT_list : iterable of RigidTransform or TaughtPath
        TCP poses in W (a :class:`TaughtPath` is read through its ``X_WT``).
    reach_fn : callable
        ``reach_fn(X_WT) -> bool``, supplied by the caller (for instance an
        inverse-kinematics check against a plant); called once per pose until
        the first failure.

    Raises
    ------
    ValueError
        Naming the first unreachable pose: its index and its position in W, mm.
    """
    if not callable(reach_fn):
        raise TypeError(f"reach_fn must be callable, got {type(reach_fn).__name__}")
    poses = X_WT_list.X_WT if isinstance(X_WT_list, TaughtPath) else X_WT_list
    for i, X in enumerate(poses):
        if not bool(reach_fn(X)):
            t = np.asarray(X.translation()) * 1e3
            raise ValueError(f"TCP pose {i} at p_WT = ({t[0]:.1f}, {t[1]:.1f}, {t[2]:.1f}) mm "
                             f"is not reachable (reach_fn returned False)")
