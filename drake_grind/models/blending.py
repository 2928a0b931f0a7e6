"""Corner blending of a path of taught points (KUKA's ``C_DIS`` approximation, ABB's zones).

A robot controller does not turn a corner of its programmed path with a velocity step: within
a zone around the corner it leaves the first segment and joins the next one on a smooth
curve. :class:`BlendedPath` does that for any sequence of taught points (a zigzag, a spiral,
a Hilbert curve, a mesh path):

- **Zone.** Corner ``i`` gets the zone ``d_i = min(zone, L_{i-1} / 2, L_i / 2)``: the blend
  starts ``d_i`` before the taught point on the incoming segment (``A = P_i - d_i t_0``) and
  ends ``d_i`` after it on the outgoing one (``B = P_i + d_i t_1``), ``t_0``, ``t_1`` the unit
  directions, ``L`` the segment lengths. Clipping at half the segment keeps two adjacent zones
  from overlapping (ABB and KUKA reduce the zone the same way).
- **Blend.** A quintic Bezier curve with control points on the two legs,
  ``A, P_i - 0.6 d t_0, P_i - 0.2 d t_0, P_i + 0.2 d t_1, P_i + 0.6 d t_1, B``: it is tangent
  to both segments and has zero curvature at both ends (its second derivative vanishes
  there), so at constant speed the velocity and the acceleration are continuous where it
  meets the straight segments, and the jerk is bounded. It lies in the triangle ``A P_i B``.
- **Deviation.** The blend passes closest to the taught corner at its middle:
  ``p(1/2) = P_i - (3 / 16) d (t_0 - t_1)``, so the deviation is
  ``delta = (3 / 8) d sin(theta / 2)``, ``theta`` the turning angle (``0.265 d`` at 90
  degrees). :attr:`BlendedPath.deviation` holds each corner's.
- **Exact stops** (``fine``): a corner listed in ``exact`` (and any reversal, turning angle
  180 degrees, where no blend exists) keeps ``d_i = 0``: the path goes through the taught
  point and the motion must stop there (:mod:`drake_grind.models.path_timing` does).

Orientation: on a straight piece, the taught orientations are slerped along the segment, as
Drake's ``PiecewisePose.MakeLinear`` does between taught poses; within a blend, from the
orientation at ``A`` to that at ``B`` in proportion to the blend's arc length.

The path coordinate is the arc length ``s`` of the blended path (m). Taught point ``i`` is
*passed* at :attr:`BlendedPath.s_taught` ``[i]``: where the path is closest to it (the
middle of its blend, or the point itself).
"""

from __future__ import annotations

import bisect
import dataclasses as dc
import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

__all__ = ["BlendedPath", "blend_deviation", "BEZIER_LEG_FRACTIONS"]

#: Where the quintic's control points sit on each leg, as fractions of the zone ``d`` from
#: the corner (incoming leg: ``-1, -0.6, -0.2``; outgoing: ``0.2, 0.6, 1``). Equally spaced
#: from the zone's edge with the third at ``0.2 d``: zero second derivative at both ends.
BEZIER_LEG_FRACTIONS = (1.0, 0.6, 0.2)

# The arc length of a blend: Gauss-Legendre (8 nodes) on each of 16 equal cells of the
# Bezier parameter (the speed |p'(u)| of a quintic is smooth: the length is exact to
# rounding, so the pieces join without a step).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_CELLS = 16
# Intervals of a blend's table of u(s) (cubic Hermite between; error below 1e-12 m).
_TABLE = 512
# A corner whose directions differ by less than this (rad) is straight: no blend.
_STRAIGHT = 1e-9


def blend_deviation(zone: float, turning_angle: float) -> float:
    """Distance from the taught corner to the blend's closest point, m.

    Parameters
    ----------
    zone : float
        The corner's (clipped) zone ``d``, m.
    turning_angle : float
        Angle between the incoming and outgoing directions, rad (0: straight on).
    """
    return 0.375 * float(zone) * math.sin(0.5 * float(turning_angle))


def _bezier_controls(P, t0, t1, d):
    f = BEZIER_LEG_FRACTIONS
    return np.array([P - f[0] * d * t0, P - f[1] * d * t0, P - f[2] * d * t0,
                     P + f[2] * d * t1, P + f[1] * d * t1, P + f[0] * d * t1])


def _power_basis(ctrl):
    """Coefficients ``a_k`` (n+1, 3) of the Bezier curve of ``ctrl`` as ``sum a_k u^k``."""
    c = np.asarray(ctrl, dtype=float)
    n = len(c) - 1
    # a_k = C(n, k) sum_i (-1)^(k - i) C(k, i) P_i
    M = np.array([[math.comb(n, k) * math.comb(k, i) * (-1) ** (k - i) if i <= k else 0.0
                   for i in range(n + 1)] for k in range(n + 1)])
    return M @ c


def _bezier(ctrl, u, der=0):
    """The Bezier curve of ``ctrl`` (n+1, 3) or its ``der``-th derivative at ``u``
    (Horner's scheme on the power basis)."""
    a = _power_basis(ctrl)
    n = len(a) - 1
    for _ in range(der):
        a = a[1:] * np.arange(1, len(a))[:, None]
        n -= 1
    u = np.asarray(u, dtype=float)[..., None]
    if n < 0:
        return np.zeros(u.shape[:-1] + (3,))
    out = np.broadcast_to(a[n], u.shape[:-1] + (3,)).copy()
    for k in range(n - 1, -1, -1):
        out = out * u + a[k]
    return out


def _quaternion_matrices(q) -> np.ndarray:
    """Drake's ``RotationMatrix(quaternion)`` of quaternion rows ``[w, x, y, z]`` (N, 4):
    (N, 3, 3), the quaternion normalised by ``2 / |q|^2``."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    k = 2.0 / ((x * x + z * z) + (y * y + w * w))  # as Eigen's squaredNorm adds them
    sx, sy, sz = k * x, k * y, k * z
    swx, swy, swz = sx * w, sy * w, sz * w
    sxx, sxy, sxz = sx * x, sy * x, sz * x
    syy, syz, szz = sy * y, sz * y, sz * z
    return np.stack([1.0 - syy - szz, sxy - swz, sxz + swy,
                     sxy + swz, 1.0 - sxx - szz, syz - swx,
                     sxz - swy, syz + swx, 1.0 - sxx - syy], axis=-1).reshape(-1, 3, 3)


def _hermite_u(pc, s_local):
    """The Bezier parameter at arc lengths ``s_local`` into a blend: the cubic Hermite
    interpolation of its table of ``u(s)`` and ``du/ds``."""
    L = pc.s1 - pc.s0
    h = L / _TABLE
    x = np.clip(np.asarray(s_local, dtype=float) / h, 0.0, _TABLE)
    i = np.minimum(x.astype(int), _TABLE - 1)
    t = x - i
    u0, u1 = pc.u_tab[i], pc.u_tab[i + 1]
    m0, m1 = pc.du_tab[i] * h, pc.du_tab[i + 1] * h
    t2, t3 = t * t, t * t * t
    return ((2 * t3 - 3 * t2 + 1) * u0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * u1
            + (t3 - t2) * m1)


@dc.dataclass
class _Piece:
    kind: str  # "line" or "blend"
    s0: float
    s1: float
    corner: int  # the taught point of a blend; a line's first taught point
    p0: np.ndarray | None = None  # line: start point
    p1: np.ndarray | None = None  # line: end point
    ctrl: np.ndarray | None = None  # blend: Bezier control points (6, 3)
    R0: RotationMatrix | None = None
    R1: RotationMatrix | None = None
    q0: object = None  # R0, R1 as quaternions (for the slerp)
    q1: object = None
    u_tab: np.ndarray | None = None  # blend: u at equally spaced arc lengths ...
    du_tab: np.ndarray | None = None  # ... and du/ds there (1 / |p'(u)|), 1/m
    u_list: list | None = None  # the tables and the control points as lists (for pose())
    du_list: list | None = None
    ctrl_list: list | None = None
    cache: dict = dc.field(default_factory=dict)


class BlendedPath:
    """Taught poses joined by straight segments and quintic blends in the corners' zones.

    Parameters
    ----------
    poses : sequence of RigidTransform
        Taught TCP poses ``X_WT_i`` (at least 2; consecutive positions distinct).
    zone : float
        The programmed zone of every corner, m (>= 0; 0: no blending, every corner exact).
    exact : iterable of int, optional
        Interior taught points passed exactly, where the motion stops (``fine``).

    Attributes
    ----------
    zones : ndarray (N,)
        Each taught point's zone after clipping, m (0 at the ends, at exact points and at
        straight or reversing corners).
    deviation : ndarray (N,)
        Each taught point's distance to the path, m (:func:`blend_deviation`).
    turning_angle : ndarray (N,)
        Angle between the incoming and outgoing directions at each point, rad.
    stops : list of int
        Taught points where the motion must stop: the ends, the exact points and every
        corner that is not blended (a turn without a zone cannot be passed at speed).
    s_taught : ndarray (N,)
        Arc length at which each taught point is passed, m.
    length : float
        Length of the blended path, m.
    """

    def __init__(self, poses, zone: float, *, exact=()):
        poses = list(poses)
        if len(poses) < 2:
            raise ValueError(f"a path needs at least 2 taught points, got {len(poses)}")
        p = np.array([X.translation() for X in poses], dtype=float)
        seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
        same = np.flatnonzero(seg <= 0.0)
        if same.size:
            i = int(same[0])
            raise ValueError(f"taught points {i} and {i + 1} coincide "
                             f"(p = {np.round(p[i], 6).tolist()} m); remove the repeated point")
        if not zone >= 0.0:
            raise ValueError(f"the blend zone must be >= 0 m, got {zone!r}")
        n = len(poses)
        exact = sorted({int(i) for i in exact})
        if exact and (exact[0] <= 0 or exact[-1] >= n - 1):
            raise ValueError(f"exact stops must be interior taught points (1 to {n - 2}), "
                             f"got {exact}")
        self.poses = poses
        self.points = p
        self._R = [X.rotation() for X in poses]
        u = np.diff(p, axis=0) / seg[:, None]
        angle = np.zeros(n)
        zones = np.zeros(n)
        for i in range(1, n - 1):
            c = float(np.clip(u[i - 1] @ u[i], -1.0, 1.0))
            angle[i] = math.acos(c)
            if angle[i] > _STRAIGHT and math.pi - angle[i] > _STRAIGHT and i not in exact:
                zones[i] = min(float(zone), 0.5 * seg[i - 1], 0.5 * seg[i])
        self.turning_angle = angle
        self.zones = zones
        self.deviation = np.array([blend_deviation(d, a)
                                   for d, a in zip(zones, angle, strict=True)])
        self.stops = [0] + [i for i in range(1, n - 1)
                            if zones[i] == 0.0 and angle[i] > _STRAIGHT] + [n - 1]
        self.exact = exact
        self._seg = seg
        self._build(u)

    # -- construction ------------------------------------------------------------------
    def _R_on_segment(self, i: int, frac: float) -> RotationMatrix:
        """Taught orientation slerped along segment i (i to i+1) at ``frac``."""
        Ra, Rb = self._R[i], self._R[i + 1]
        q = Ra.ToQuaternion().slerp(frac, Rb.ToQuaternion())
        return RotationMatrix(q)

    def _build(self, u):
        p, d, n = self.points, self.zones, len(self.points)
        pieces, s = [], 0.0
        s_taught = np.zeros(n)
        for i in range(n - 1):
            a = p[i] + d[i] * u[i]          # the line starts after corner i's zone
            b = p[i + 1] - d[i + 1] * u[i]  # and ends before corner i+1's
            L = float(np.linalg.norm(b - a))
            Ra = self._R_on_segment(i, d[i] / self._seg[i])
            Rb = self._R_on_segment(i, 1.0 - d[i + 1] / self._seg[i])
            if d[i] == 0.0:
                s_taught[i] = s
            if L > 0.0:
                pieces.append(_Piece("line", s, s + L, i, p0=a, p1=b, R0=Ra, R1=Rb))
                s += L
            if i + 1 < n - 1 and d[i + 1] > 0.0:
                ctrl = _bezier_controls(p[i + 1], u[i], u[i + 1], d[i + 1])
                Lb = self._bezier_length(ctrl, 1.0)
                R1 = self._R_on_segment(i + 1, d[i + 1] / self._seg[i + 1])
                pieces.append(_Piece("blend", s, s + Lb, i + 1, ctrl=ctrl, R0=Rb, R1=R1))
                s_taught[i + 1] = s + 0.5 * Lb  # the middle, by symmetry
                s += Lb
        s_taught[-1] = s
        for pc in pieces:
            pc.q0, pc.q1 = pc.R0.ToQuaternion(), pc.R1.ToQuaternion()
            if pc.kind == "blend":
                s_loc = np.linspace(0.0, pc.s1 - pc.s0, _TABLE + 1)
                pc.u_tab = self._blend_u(pc, s_loc)
                pc.du_tab = 1.0 / np.linalg.norm(_bezier(pc.ctrl, pc.u_tab, 1), axis=-1)
                pc.u_list, pc.du_list = pc.u_tab.tolist(), pc.du_tab.tolist()
                pc.ctrl_list = pc.ctrl.tolist()
        self.pieces = pieces
        self._starts_list = [pc.s0 for pc in pieces]
        self.length = float(s)
        self.s_taught = s_taught
        self._starts = np.array([pc.s0 for pc in pieces])

    @staticmethod
    def _bezier_length(ctrl, u):
        """Arc length of a blend from 0 to ``u`` (scalar or array), m: Gauss-Legendre on
        each of ``_CELLS`` equal cells of u, and on the part of the last one."""
        u = np.clip(np.atleast_1d(np.asarray(u, dtype=float)), 0.0, 1.0)
        edges = np.linspace(0.0, 1.0, _CELLS + 1)
        x = edges[:-1, None] + 0.5 * (_GL_X[None, :] + 1.0) / _CELLS
        cells = 0.5 / _CELLS * (np.linalg.norm(_bezier(ctrl, x, 1), axis=-1) @ _GL_W)
        cum = np.concatenate([[0.0], np.cumsum(cells)])
        k = np.minimum((u * _CELLS).astype(int), _CELLS - 1)
        w = u - edges[k]
        xs = edges[k][:, None] + 0.5 * (_GL_X[None, :] + 1.0) * w[:, None]
        part = 0.5 * w * (np.linalg.norm(_bezier(ctrl, xs, 1), axis=-1) @ _GL_W)
        out = cum[k] + part
        return out if out.size > 1 else float(out[0])

    def _blend_u(self, pc: _Piece, s_local):
        """The Bezier parameter at arc length ``s_local`` into a blend (Newton on the
        Gauss-Legendre length; the blend's speed |p'(u)| never vanishes)."""
        L = pc.s1 - pc.s0
        u = np.clip(np.asarray(s_local, dtype=float) / L, 0.0, 1.0)
        for _ in range(5):
            f = np.atleast_1d(self._bezier_length(pc.ctrl, u)) - s_local
            sp = np.linalg.norm(_bezier(pc.ctrl, u, 1), axis=-1)
            u = np.clip(u - f / sp, 0.0, 1.0)
        return u

    # -- evaluation ------------------------------------------------------------------------
    def piece_index(self, s) -> np.ndarray:
        """Index into :attr:`pieces` of the piece holding arc length ``s``."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        return np.clip(np.searchsorted(self._starts, s, side="right") - 1, 0,
                       len(self.pieces) - 1)

    def position(self, s) -> np.ndarray:
        """Position at arc length ``s`` (scalar or array), m: shape ``s.shape + (3,)``."""
        s_arr = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        flat = np.atleast_1d(s_arr).ravel()
        out = np.empty((flat.size, 3))
        idx = self.piece_index(flat)
        for k in np.unique(idx):
            pc = self.pieces[int(k)]
            sel = idx == k
            loc = flat[sel] - pc.s0
            if pc.kind == "line":
                frac = loc / (pc.s1 - pc.s0)
                out[sel] = pc.p0 + frac[:, None] * (pc.p1 - pc.p0)
            else:
                out[sel] = _bezier(pc.ctrl, _hermite_u(pc, loc))
        return out.reshape(np.shape(s_arr) + (3,))

    def _piece(self, s: float):
        return self.pieces[max(bisect.bisect_right(self._starts_list, s) - 1, 0)]

    def rotation(self, s: float) -> RotationMatrix:
        """Orientation at arc length ``s`` (see the module docstring)."""
        s = min(max(float(s), 0.0), self.length)
        pc = self._piece(s)
        return RotationMatrix(pc.q0.slerp((s - pc.s0) / (pc.s1 - pc.s0), pc.q1))

    def pose(self, s: float) -> RigidTransform:
        """TCP pose ``X_WT`` at arc length ``s`` (a scalar; the 1 kHz path)."""
        s = min(max(float(s), 0.0), self.length)
        pc = self._piece(s)
        loc = s - pc.s0
        frac = loc / (pc.s1 - pc.s0)
        if pc.kind == "line":
            p = pc.p0 + frac * (pc.p1 - pc.p0)
        else:  # the same Hermite interpolation and Bezier as position(), in floats
            h = (pc.s1 - pc.s0) / _TABLE
            x = min(max(loc / h, 0.0), float(_TABLE))
            i = min(int(x), _TABLE - 1)
            t = x - i
            ut, dt = pc.u_list, pc.du_list
            t2, t3 = t * t, t * t * t
            u = ((2 * t3 - 3 * t2 + 1) * ut[i] + (t3 - 2 * t2 + t) * dt[i] * h
                 + (-2 * t3 + 3 * t2) * ut[i + 1] + (t3 - t2) * dt[i + 1] * h)
            w = 1.0 - u
            b = (w**5, 5 * u * w**4, 10 * u**2 * w**3, 10 * u**3 * w**2, 5 * u**4 * w, u**5)
            c = pc.ctrl_list
            p = np.array([b[0] * c[0][j] + b[1] * c[1][j] + b[2] * c[2][j] + b[3] * c[3][j]
                          + b[4] * c[4][j] + b[5] * c[5][j] for j in range(3)])
        return RigidTransform(RotationMatrix(pc.q0.slerp(frac, pc.q1)), p)

    def pose_rows(self, s) -> np.ndarray:
        """:meth:`pose` at an array of arc lengths, as 3 x 4 matrices ``[R_WT | p_WT]``
        (N, 3, 4), equal to it: the same pieces, Hermite table and Bezier in numpy, in the
        same order of operations; the slerp by Eigen's ``Quaternion::slerp`` (one call a
        sample: written out in numpy it differs by an ulp, which the arm's contact turns
        into 1e-9 N) and its matrix as Drake's ``RotationMatrix(quaternion)`` computes it."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        idx = np.maximum(np.searchsorted(self._starts, s, side="right") - 1, 0)
        out = np.empty((s.size, 3, 4))
        for k in np.unique(idx):
            pc = self.pieces[int(k)]
            sel = idx == k
            loc = s[sel] - pc.s0
            frac = loc / (pc.s1 - pc.s0)
            if pc.kind == "line":
                out[sel, :, 3] = pc.p0 + frac[:, None] * (pc.p1 - pc.p0)
            else:  # pose()'s floats, term by term
                h = (pc.s1 - pc.s0) / _TABLE
                x = np.minimum(np.maximum(loc / h, 0.0), float(_TABLE))
                i = np.minimum(x.astype(int), _TABLE - 1)
                t = x - i
                ut, dt = pc.u_tab, pc.du_tab
                t2, t3 = t * t, t * t * t
                u = ((2 * t3 - 3 * t2 + 1) * ut[i] + (t3 - 2 * t2 + t) * dt[i] * h
                     + (-2 * t3 + 3 * t2) * ut[i + 1] + (t3 - t2) * dt[i + 1] * h)
                w = 1.0 - u
                # numpy squares by a product, Python's ** by pow(): u**2 and w**2 as pose's
                u2 = np.array([v**2 for v in u.tolist()])
                w2 = np.array([v**2 for v in w.tolist()])
                b = (w**5, 5 * u * w**4, 10 * u2 * w**3, 10 * u**3 * w2, 5 * u**4 * w, u**5)
                c = pc.ctrl
                for j in range(3):
                    out[sel, j, 3] = (b[0] * c[0, j] + b[1] * c[1, j] + b[2] * c[2, j]
                                      + b[3] * c[3, j] + b[4] * c[4, j] + b[5] * c[5, j])
            q0, q1 = pc.q0, pc.q1
            q = np.array([q0.slerp(f, q1).wxyz() for f in frac.tolist()]).reshape(-1, 4)
            out[sel, :, :3] = _quaternion_matrices(q)
        return out

    def blend_derivative_bounds(self, pc: _Piece, samples: int = 400) -> tuple[float, float]:
        """``(max |d^2 p / ds^2|, max |d^3 p / ds^3|)`` over a blend, 1/m and 1/m^2: the
        curvature and its rate; at speed ``v`` the acceleration is ``v^2`` times the first
        and the jerk ``v^3`` times the second (computed once a blend)."""
        key = ("bounds", samples)
        if key not in pc.cache:
            pc.cache[key] = self._derivative_bounds(pc, samples)
        return pc.cache[key]

    @staticmethod
    def _derivative_bounds(pc: _Piece, samples: int) -> tuple[float, float]:
        u = np.linspace(0.0, 1.0, samples + 1)
        d1 = _bezier(pc.ctrl, u, 1)
        d2 = _bezier(pc.ctrl, u, 2)
        d3 = _bezier(pc.ctrl, u, 3)
        sp = np.linalg.norm(d1, axis=-1)[:, None]
        T = d1 / sp
        # Chain rule with sigma = |p'|: p_s = p'/sigma, p_ss = (p'' - (T.p'') T) / sigma^2,
        # p_sss = d(p_ss)/du / sigma.
        tdd = np.sum(T * d2, axis=-1, keepdims=True)
        pss = (d2 - tdd * T) / sp**2
        dsp = tdd  # d sigma / du
        dT = (d2 - tdd * T) / sp
        dtdd = np.sum(dT * d2 + T * d3, axis=-1, keepdims=True)
        dpss = ((d3 - dtdd * T - tdd * dT) * sp**2 - (d2 - tdd * T) * 2.0 * sp * dsp) / sp**4
        psss = dpss / sp
        return (float(np.linalg.norm(pss, axis=-1).max()),
                float(np.linalg.norm(psss, axis=-1).max()))

    def taught_index(self, s) -> np.ndarray:
        """The segment (from taught point i to i+1) at arc length ``s``: the last taught
        point passed (:attr:`s_taught`)."""
        s = np.asarray(s, dtype=float)
        i = np.searchsorted(self.s_taught, s, side="right") - 1
        return np.clip(i, 0, len(self.s_taught) - 2)
