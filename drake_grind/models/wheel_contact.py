"""The bowl wheel's contact with a surface as one compiled kernel (numba).

The 3-D contact (:mod:`drake_grind.systems.environment_spring_3d`) evaluates, every
plant step, the penetration of the wheel's test points (its face centre and rim) into
the surface, the deepest one, the penetration-weighted contact point and normal, and the
normal and friction force. Written with numpy on 25 points that is ~30 small array
operations (~150 us a step); this kernel does the same arithmetic in one compiled loop.
It is the numpy path's twin, not a new model: tests hold the two to 1e-9 N.

Surfaces: the graph surfaces of :mod:`drake_grind.models.workpiece` that give their
parameters (:meth:`GraphSurface.kernel_params`: plane, cylinder, sphere, blade; a height
grid keeps the numpy path), placed by ``X_WP``, with the removal map's current heights
added (bilinear, 0 outside the patch); and the cell's fixtures (plate, concave cylinder)
placed along the nominal tool axis.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["SURFACE_KINDS", "workpiece_contact", "fixture_contact", "NO_MAP"]

#: Kernel codes of the graph surfaces (``kernel_params`` returns one with its parameters).
SURFACE_KINDS = {"plane": 0, "cylinder": 1, "sphere": 2, "blade": 3}

#: An empty removal map (no material standing on the nominal surface).
NO_MAP = np.zeros((2, 2))


@njit(cache=True, fastmath=False)
def _surface(kind, p, x, y):
    """Height and gradient ``(f, f_x, f_y)`` of a graph surface at ``(x, y)``."""
    if kind == 0:  # plane: [slope_x, slope_y, offset]
        return p[2] + p[0] * x + p[1] * y, p[0], p[1]
    if kind == 1:  # cylinder: [radius, axis (0: x, 1: y), sign]
        v = y if p[1] == 0.0 else x
        r, s = p[0], p[2]
        q = math.sqrt(r * r - v * v)
        h = s * (v * v) / (r + q)
        dv = s * v / q
        if p[1] == 0.0:
            return h, 0.0, dv
        return h, dv, 0.0
    if kind == 2:  # sphere: [radius, sign]
        r, s = p[0], p[1]
        rho2 = x * x + y * y
        q = math.sqrt(r * r - rho2)
        return s * rho2 / (r + q), s * x / q, s * y / q
    # blade: [twist_hub, w, camber_tip, dc, lc, camber_center, le_curvature, le_width,
    #         hub_thickness, hub_decay]
    t = math.tan(p[0] + p[1] * x)
    ss = 1.0 + t * t
    e = math.exp(-x / p[4])
    c = p[2] + p[3] * e
    el = math.exp(-y / p[7])
    eh = math.exp(-x / p[9])
    d = y - p[5]
    ll = p[7]
    a = p[6] * e
    h = y * t + 0.5 * c * d * d + a * ll * ll * el + p[8] * eh
    a_x = -a / p[4]
    c_x = -p[3] * e / p[4]
    fx = y * p[1] * ss + 0.5 * c_x * d * d + a_x * ll * ll * el - p[8] / p[9] * eh
    fy = t + c * d - a * ll * el
    return h, fx, fy


@njit(cache=True, fastmath=False)
def _map_height(h, gx0, gy0, res, px0, py0, pw, ph, x, y):
    """Bilinear height of the removal map at ``(x, y)``, 0 outside the patch (as
    :meth:`RemovalMap.height_at`)."""
    if not (x >= px0 and x <= px0 + pw and y >= py0 and y <= py0 + ph):
        return 0.0
    ny, nx = h.shape
    fx = (x - gx0) / res
    fy = (y - gy0) / res
    fx = min(max(fx, 0.0), nx - 1.0)
    fy = min(max(fy, 0.0), ny - 1.0)
    i = min(int(fx), nx - 2)
    j = min(int(fy), ny - 2)
    tx, ty = fx - i, fy - j
    return ((1.0 - ty) * ((1.0 - tx) * h[j, i] + tx * h[j, i + 1])
            + ty * ((1.0 - tx) * h[j + 1, i] + tx * h[j + 1, i + 1]))


@njit(cache=True, fastmath=False)
def _rotate(R, v, out):
    """``out = R v`` (3x3 times 3, written out: no BLAS call for a 3-vector)."""
    for a in range(3):
        out[a] = R[a, 0] * v[0] + R[a, 1] * v[1] + R[a, 2] * v[2]


@njit(cache=True, fastmath=False)
def _rotate_t(R, v, out):
    """``out = R^T v``."""
    for a in range(3):
        out[a] = R[0, a] * v[0] + R[1, a] * v[1] + R[2, a] * v[2]


@njit(cache=True, fastmath=False)
def _force(depth, pts_W, normals_W, p_WS, v_WS, w_WS, R_WS, k_e, b_e, mu, eps, out):
    """From the points' depths and normals (W) to ``out = [f_n, F_W (3), F_S (3),
    p_BoBq_B (3), depth]`` (``f_n = 0`` and zeros without contact)."""
    n_pts = depth.shape[0]
    d = depth[0]
    for k in range(1, n_pts):
        if depth[k] > d:
            d = depth[k]
    out[:] = 0.0
    if not d > 0.0:
        return
    w_sum = 0.0
    pc = np.zeros(3)
    nn = np.zeros(3)
    for k in range(n_pts):
        w = depth[k] if depth[k] > 0.0 else 0.0
        w_sum += w
        for a in range(3):
            pc[a] += w * pts_W[k, a]
            nn[a] += w * normals_W[k, a]
    pc /= w_sum
    nn /= w_sum
    nn /= math.sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2])
    r = pc - p_WS
    vc = np.empty(3)
    vc[0] = v_WS[0] + (w_WS[1] * r[2] - w_WS[2] * r[1])
    vc[1] = v_WS[1] + (w_WS[2] * r[0] - w_WS[0] * r[2])
    vc[2] = v_WS[2] + (w_WS[0] * r[1] - w_WS[1] * r[0])
    v_n = vc[0] * nn[0] + vc[1] * nn[1] + vc[2] * nn[2]
    f_n = k_e * d - b_e * v_n
    if f_n < 0.0:
        f_n = 0.0
    F = f_n * nn
    if mu > 0.0 and f_n > 0.0:
        vt = vc - v_n * nn
        speed = math.sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2])
        F = F - mu * f_n * vt / max(speed, eps)
    out[0] = f_n
    out[1:4] = F
    tmp = np.empty(3)
    _rotate_t(R_WS, F, tmp)
    out[4:7] = tmp
    _rotate_t(R_WS, r, tmp)
    out[7:10] = tmp
    out[10] = d


@njit(cache=True, fastmath=False)
def workpiece_contact(pts_S, R_WS, p_WS, v_WS, w_WS, R_WP, p_WP, kind, sp, h, gx0, gy0, res,
                      px0, py0, pw, ph, has_map, offset, k_e, b_e, mu, eps, out):
    """The wheel against a placed graph surface plus the removal map (see the module).

    ``pts_S`` (n, 3): the test points in the tool frame S; ``R_WS``, ``p_WS``, ``v_WS``,
    ``w_WS``: the tool body's pose and spatial velocity in W; ``R_WP``, ``p_WP``: the
    part's pose; ``kind``, ``sp``: the surface (:data:`SURFACE_KINDS`); ``h`` and the
    grid numbers: the removal map's heights (``has_map`` False: none); ``offset``: the
    part moved away along its ``-z`` (m); ``k_e``, ``b_e``, ``mu``, ``eps``: the contact
    law. Writes ``out`` (11,).
    """
    n_pts = pts_S.shape[0]
    pts_W = np.empty((n_pts, 3))
    normals_W = np.empty((n_pts, 3))
    depth = np.empty(n_pts)
    pw_ = np.empty(3)
    rel = np.empty(3)
    q = np.empty(3)
    n_P = np.empty(3)
    n_W = np.empty(3)
    for k in range(n_pts):
        _rotate(R_WS, pts_S[k], pw_)
        for a in range(3):
            pw_[a] += p_WS[a]
            pts_W[k, a] = pw_[a]
            rel[a] = pw_[a] - p_WP[a]
        _rotate_t(R_WP, rel, q)
        f, fx, fy = _surface(kind, sp, q[0], q[1])
        if has_map:
            f += _map_height(h, gx0, gy0, res, px0, py0, pw, ph, q[0], q[1])
        if offset != 0.0:
            f -= offset
        scale = 1.0 / math.sqrt(1.0 + fx * fx + fy * fy)
        depth[k] = (f - q[2]) * scale
        n_P[0], n_P[1], n_P[2] = -fx * scale, -fy * scale, scale
        _rotate(R_WP, n_P, n_W)
        normals_W[k] = n_W
    _force(depth, pts_W, normals_W, p_WS, v_WS, w_WS, R_WS, k_e, b_e, mu, eps, out)


@njit(cache=True, fastmath=False)
def fixture_contact(pts_S, R_WS, p_WS, v_WS, w_WS, cylinder, radius, p0, x0, z0, x_e,
                    k_e, b_e, mu, eps, out):
    """The wheel against the cell's fixture (as :class:`SurfaceGeometry`): a plate through
    ``p0 + x_e z0`` (outward normal ``-z0``) or a concave cylinder of ``radius`` about
    ``x0`` through ``p0 - (R - x_e) z0``. Writes ``out`` (11,)."""
    n_pts = pts_S.shape[0]
    pts_W = np.empty((n_pts, 3))
    normals_W = np.empty((n_pts, 3))
    depth = np.empty(n_pts)
    plane = p0[0] * z0[0] + p0[1] * z0[1] + p0[2] * z0[2] + x_e
    c = p0 - (radius - x_e) * z0
    pw_ = np.empty(3)
    for k in range(n_pts):
        _rotate(R_WS, pts_S[k], pw_)
        for a in range(3):
            pw_[a] += p_WS[a]
        pts_W[k] = pw_
        if not cylinder:
            depth[k] = pw_[0] * z0[0] + pw_[1] * z0[1] + pw_[2] * z0[2] - plane
            normals_W[k] = -z0
            continue
        rel = pw_ - c
        along = rel[0] * x0[0] + rel[1] * x0[1] + rel[2] * x0[2]
        perp = rel - along * x0
        r = math.sqrt(perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2])
        depth[k] = r - radius
        normals_W[k] = -perp / max(r, 1e-12)
    _force(depth, pts_W, normals_W, p_WS, v_WS, w_WS, R_WS, k_e, b_e, mu, eps, out)
