"""A patch of a triangle mesh (a scan or a CAD export) as a graph surface.

The package's planning and contact work on graph surfaces ``z = f(x, y)``
(:class:`drake_grind.models.workpiece.GraphSurface`). A mesh patch becomes one in
five steps (:class:`MeshPatchSurface`):

1. **Select** the triangles under the patch: from the triangle nearest the
   patch point, grow through shared edges over triangles whose centroid projects
   into the patch rectangle grown by ``margin`` (the wheel's radius: the rim
   touches there) and whose normal lies within 75 deg of the patch normal (so a
   thin part's back face and its edges are never taken).
2. **Check** them (each a ``ValueError`` naming the file and the problem): an
   edge shared by more than two triangles (non-manifold), triangles whose winding
   faces the other way (inconsistent normals), an edge longer than
   ``max_edge_fraction`` of the wheel diameter (too coarse: the wheel's face must
   span several triangles), and a hole or an edge of the mesh inside the grown
   rectangle (the coverage of a fine grid by the projected triangles: an uncovered
   region inside is a hole, said where, in mm; one that reaches the border means
   the patch falls off the mesh).
3. **Best-fit plane**: the least-squares plane of the selected vertices (the
   singular vector of their smallest spread), oriented along the given normal.
   It is the frame P of the surface: origin the patch point's projection, ``z``
   the plane normal, ``x`` the given in-plane direction projected on the plane.
4. **Fit**: a least-squares bicubic spline ``w(u, v)``
   (:class:`scipy.interpolate.LSQBivariateSpline`, uniform interior knots every
   ``knot_spacing``, 50 mm by default) of the vertices' heights ``w`` above the plane at their
   plane coordinates ``(u, v)``. The spline smooths a scanner's noise (a
   least-squares fit, not an interpolation) and has continuous first and second
   derivatives, so the normal and the principal curvatures come from
   :class:`GraphSurface` as for the analytic surfaces.
5. **Residual**: the vertices' distance to the fit along the plane normal, RMS
   and largest (:attr:`MeshPatchSurface.fit_rms`, :attr:`~MeshPatchSurface.fit_max`).

Accuracy (tests/models/test_mesh_surface.py, measured): a sphere and a cylinder of
0.5 m radius meshed at 4 mm give their curvature within 0.05 % (the tests ask 1 %);
the blade patch meshed at 4 mm with 20 um of noise gives the analytic blade's height
within 9 um, its normal within 0.06 deg and its absolute curvature within 3.2 % over
the patch, and a residual of 19.9 um RMS (the noise).

The patch is a rectangle (a centre point and a size) or a polygon (its bounding
rectangle on the fitted plane, the polygon kept in :attr:`MeshPatchSurface.polygon`
for the plane slicer, :mod:`drake_grind.job.slicer`).

SI inside (m, 1/m); mm only in names ending ``_mm`` and in messages.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from drake_grind.models.height_grid import SplineGraphSurface
from drake_grind.models.mesh_files import load_mesh
from drake_grind.validation import check_finite_array, check_positive, check_range

__all__ = ["MAX_FACE_TILT_DEG", "MeshPatchSurface"]

#: Largest angle between a triangle's (unsigned) normal and the patch normal for the
#: triangle to belong to the patch, deg.
MAX_FACE_TILT_DEG = 75.0


def _fmt_mm(p) -> str:
    return "(" + ", ".join(f"{1e3 * float(v):.1f}" for v in p) + ") mm"


def _unit(name: str, v) -> np.ndarray:
    a = check_finite_array(name, v).reshape(-1)
    if a.shape != (3,):
        raise ValueError(f"{name} must have 3 entries, got {a.size}")
    n = float(np.linalg.norm(a))
    if not n > 1e-12:
        raise ValueError(f"{name} must be a non-zero vector, got {a.tolist()}")
    return a / n


# ---------------------------------------------------------------------------
# Topology helpers
# ---------------------------------------------------------------------------

def _edges(faces: np.ndarray):
    """Unique undirected edges, the edge id of each face side, and each edge's use count."""
    sides = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    key = np.sort(sides, axis=1)
    uniq, inv, count = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    inv = inv.reshape(-1)
    m = len(faces)
    face_edge = np.stack([inv[:m], inv[m:2 * m], inv[2 * m:]], axis=1)
    return uniq, face_edge, count


def _component(seed: int, candidate: np.ndarray, face_edge: np.ndarray, n_edges: int):
    """Faces reachable from ``seed`` through shared edges, staying on ``candidate`` faces."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    faces_c = np.flatnonzero(candidate)
    fe = face_edge[faces_c]                              # (k, 3)
    rows = np.repeat(np.arange(len(faces_c)), 3)
    inc = coo_matrix((np.ones(rows.size), (rows, fe.ravel())),
                     shape=(len(faces_c), n_edges)).tocsr()
    adj = inc @ inc.T
    _, labels = connected_components(adj, directed=False)
    local = int(np.flatnonzero(faces_c == seed)[0])
    return faces_c[labels == labels[local]]


def _coverage(tri_uv: np.ndarray, u_grid: np.ndarray, v_grid: np.ndarray) -> np.ndarray:
    """``(len(v_grid), len(u_grid))`` mask of grid points inside any projected triangle."""
    du, dv = u_grid[1] - u_grid[0], v_grid[1] - v_grid[0]
    lo, hi = tri_uv.min(axis=1), tri_uv.max(axis=1)
    i0 = np.maximum(np.ceil((lo[:, 0] - u_grid[0]) / du - 1e-9), 0).astype(int)
    i1 = np.minimum(np.floor((hi[:, 0] - u_grid[0]) / du + 1e-9), len(u_grid) - 1).astype(int)
    j0 = np.maximum(np.ceil((lo[:, 1] - v_grid[0]) / dv - 1e-9), 0).astype(int)
    j1 = np.minimum(np.floor((hi[:, 1] - v_grid[0]) / dv + 1e-9), len(v_grid) - 1).astype(int)
    ni, nj = np.maximum(i1 - i0 + 1, 0), np.maximum(j1 - j0 + 1, 0)
    cnt = ni * nj
    covered = np.zeros((len(v_grid), len(u_grid)), dtype=bool)
    total = int(cnt.sum())
    if total == 0:
        return covered
    t = np.repeat(np.arange(len(tri_uv)), cnt)
    k = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    ii = i0[t] + k // nj[t]
    jj = j0[t] + k % nj[t]
    pu, pv = u_grid[ii], v_grid[jj]
    a, b, c = tri_uv[t, 0], tri_uv[t, 1], tri_uv[t, 2]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    ok = np.abs(det) > 0.0
    det = np.where(ok, det, 1.0)
    l1 = ((pu - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (pv - a[:, 1])) / det
    l2 = ((b[:, 0] - a[:, 0]) * (pv - a[:, 1]) - (pu - a[:, 0]) * (b[:, 1] - a[:, 1])) / det
    eps = 1e-9
    inside = ok & (l1 >= -eps) & (l2 >= -eps) & (l1 + l2 <= 1.0 + eps)
    covered[jj[inside], ii[inside]] = True
    return covered


# ---------------------------------------------------------------------------
# The surface
# ---------------------------------------------------------------------------

class MeshPatchSurface(SplineGraphSurface):
    """A rectangular patch of a triangle mesh, fitted by a smoothing bicubic spline.

    The method and its checks are in the module docstring. The surface frame P is
    the patch's best-fit plane (:attr:`X_MP`, its pose in the mesh frame M); the
    patch is the rectangle :attr:`patch` ``(-width/2, -height/2, width, height)``
    of P, and the domain (``x_range``, ``y_range``) is that rectangle grown by
    ``margin`` on every side.

    Parameters
    ----------
    vertices : array_like
        ``(n, 3)`` vertex positions in the mesh frame M, m.
    faces : array_like
        ``(m, 3)`` vertex indices of each triangle.
    patch_normal : array_like
        The surface's outward normal at the patch (out of the material, toward the tool),
        in M; need not be exact (the fitted plane's normal is used), nor unit.
    patch_point : array_like
        A point on (or within a few mm of) the surface at the patch centre, in M, m.
    patch_size : tuple of float
        ``(width, height)`` of the patch, m, > 0; width along ``patch_x_axis``.
    patch_polygon : array_like, optional
        Instead of ``patch_point`` and ``patch_size``: the patch's boundary, ``(k, 3)``
        points in M (m, in order, near the surface). The patch is then the polygon's
        bounding rectangle in the patch's plane and :attr:`polygon` the polygon in P
        (the plane slicer clips its cuts to it).
    patch_x_axis : array_like, optional
        Direction of the patch's width in M (projected onto the fitted plane). Default
        M's x axis (its y axis if x is within 10 deg of the normal).
    margin : float, optional
        Extra surface fitted and checked around the patch, m, >= 0. Default 0.0375 m
        (the wheel's radius: its rim overhangs a track on the patch's edge by that).
    knot_spacing : float, optional
        Spacing of the spline's interior knots, m, > 0. Default 0.05 m (two thirds of
        the wheel's diameter): it sets how much noise is smoothed and how fine a shape is
        kept. On the blade patch with 20 um of noise, 25 mm knots give 28 % curvature
        error, 50 mm 3.2 %, 75 mm 1.4 %; a shape finer than the wheel is not ground anyway.
    wheel_diameter : float, optional
        Wheel end-face diameter, m. Default 0.075 m.
    max_edge_fraction : float, optional
        Longest triangle edge allowed under the patch, as a fraction of
        ``wheel_diameter``, in (0, 1]. Default 1/3 (25 mm for the paper's wheel; the
        same bound as a height grid's spacing).
    name : str, optional
        The file's name, for the messages.
    """

    def __init__(self, vertices, faces, *, patch_normal, patch_point=None, patch_size=None,
                 patch_polygon=None, patch_x_axis=None, margin: float = 0.0375,
                 knot_spacing: float = 0.05, wheel_diameter: float = 0.075,
                 max_edge_fraction: float = 1.0 / 3.0, name: str = "mesh"):
        from scipy.interpolate import LSQBivariateSpline

        self.name = str(name)
        V = check_finite_array("vertices", vertices)
        F = np.asarray(faces)
        if V.ndim != 2 or V.shape[1] != 3 or len(V) == 0:
            raise ValueError(f"{self.name}: vertices must have shape (n, 3), got {V.shape}")
        if F.ndim != 2 or F.shape[1] != 3 or len(F) == 0:
            raise ValueError(f"{self.name}: not a triangle mesh or empty: faces of shape "
                             f"{F.shape} (need (m, 3))")
        F = F.astype(np.int64)
        if F.min() < 0 or F.max() >= len(V):
            raise ValueError(f"{self.name}: face indices must lie in [0, {len(V) - 1}]")
        n0 = _unit("patch_normal", patch_normal)
        if (patch_polygon is None) == (patch_point is None or patch_size is None):
            raise ValueError("give the patch as patch_point and patch_size, or as "
                             "patch_polygon (not both)")
        margin = check_range("margin", margin, 0.0, math.inf, "m")
        knot = check_positive("knot_spacing", knot_spacing, "m")
        D = check_positive("wheel_diameter", wheel_diameter, "m")
        frac = check_range("max_edge_fraction", max_edge_fraction, 0.0, 1.0, "",
                           low_inclusive=False)
        if patch_x_axis is None:
            xa = np.array([1.0, 0.0, 0.0])
            if abs(xa @ n0) > math.cos(math.radians(10.0)):
                xa = np.array([0.0, 1.0, 0.0])
        else:
            xa = _unit("patch_x_axis", patch_x_axis)
        R0 = self._frame(n0, xa, "patch_x_axis")
        poly = None
        if patch_polygon is None:
            c0 = check_finite_array("patch_point", patch_point).reshape(-1)
            if c0.shape != (3,):
                raise ValueError(f"patch_point must have 3 entries, got {c0.size}")
            try:
                w_, h_ = (float(v) for v in patch_size)
            except (TypeError, ValueError):
                raise ValueError(f"patch_size must be (width, height) in m, got "
                                 f"{patch_size!r}") from None
            W = check_positive("patch_size width", w_, "m")
            H = check_positive("patch_size height", h_, "m")
        else:
            # The polygon's bounding rectangle in the patch's plane is the patch; its centre,
            # at the polygon's mean height, is moved onto the mesh below.
            poly = check_finite_array("patch_polygon", patch_polygon)
            if poly.ndim != 2 or poly.shape[1] != 3 or len(poly) < 3:
                raise ValueError(f"patch_polygon must be 3 or more points (x, y, z), got shape "
                                 f"{poly.shape}")
            m0 = poly.mean(axis=0)
            uv = (poly - m0) @ R0[:, :2]
            lo_, hi_ = uv.min(axis=0), uv.max(axis=0)
            W, H = (float(v) for v in hi_ - lo_)
            if not (W > 1e-6 and H > 1e-6):
                raise ValueError("patch_polygon has no area in the patch's plane (its points "
                                 "are on a line)")
            c0 = m0 + R0[:, :2] @ (0.5 * (lo_ + hi_))

        # 1. Select the triangles under the grown patch.
        tri = V[F]                                            # (m, 3, 3)
        cen = tri.mean(axis=1)
        nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        area2 = np.linalg.norm(nrm, axis=1)
        nrm = nrm / np.where(area2 > 0.0, area2, 1.0)[:, None]
        edges, face_edge, use = _edges(F)
        elen = np.linalg.norm(V[edges[:, 1]] - V[edges[:, 0]], axis=1)
        half = np.array([W / 2.0 + margin, H / 2.0 + margin])
        pad = max(float(np.median(elen)), 1e-4)
        uv_c = (cen - c0) @ R0[:, :2]
        inside = np.all(np.abs(uv_c) <= half + pad, axis=1)
        facing = np.abs(nrm @ n0) >= math.cos(math.radians(MAX_FACE_TILT_DEG))
        candidate = inside & facing & (area2 > 0.0)
        if not candidate.any():
            raise ValueError(f"{self.name}: the patch falls off the mesh: no triangle facing "
                             f"the patch normal lies within the patch around "
                             f"{_fmt_mm(c0)} (the mesh spans {_fmt_mm(V.min(0))} to "
                             f"{_fmt_mm(V.max(0))}); check workpiece.patch_point_mm and "
                             f"mesh_units")
        if poly is None:
            dist = np.linalg.norm(cen - c0, axis=1)
        else:   # the polygon need not touch the surface: the nearest triangle along the normal
            dist = np.linalg.norm(uv_c, axis=1)
        seed = int(np.flatnonzero(candidate)[np.argmin(dist[candidate])])
        if poly is not None:
            c0 = c0 + ((cen[seed] - c0) @ n0) * n0
        gap = float(abs((cen[seed] - c0) @ nrm[seed]))
        if gap > max(0.005, 2.0 * float(elen.max())):
            raise ValueError(f"{self.name}: the patch point {_fmt_mm(c0)} is {1e3 * gap:.1f} mm "
                             f"off the mesh surface (nearest triangle at "
                             f"{_fmt_mm(cen[seed])}); give a point on the surface")
        sel = _component(seed, candidate, face_edge, len(edges))

        # 2. Checks under the patch.
        fe = face_edge[sel]
        bad = use[fe] > 2
        if bad.any():
            e = fe[bad][0]
            nb = int(len(np.unique(fe[bad])))
            raise ValueError(f"{self.name}: non-manifold: {nb} edge{'s' if nb > 1 else ''} "
                             f"under the patch shared by more than two triangles, the first "
                             f"at {_fmt_mm(V[edges[e]].mean(0))} in the mesh frame; repair "
                             f"the mesh (e.g. MeshLab 'Repair non manifold edges')")
        s = nrm[sel] @ n0
        flipped = s < 0.0
        if flipped.all():
            raise ValueError(f"{self.name}: the triangles under the patch face against "
                             f"workpiece.patch_normal {np.round(n0, 3).tolist()}: either the "
                             f"normal points into the material or the mesh is inside out "
                             f"(its triangles wound clockwise)")
        if flipped.any():
            k = int(flipped.sum())
            i = sel[np.flatnonzero(flipped)[0]]
            raise ValueError(f"{self.name}: inconsistent normals: {k} of {len(sel)} triangles "
                             f"under the patch are wound the other way, the first at "
                             f"{_fmt_mm(cen[i])} in the mesh frame; fix the winding (e.g. "
                             f"trimesh.repair.fix_normals, MeshLab 'Re-Orient all faces "
                             f"coherently')")
        limit = frac * D
        le = elen[fe]
        if le.max() > limit * (1.0 + 1e-9):
            j = np.unravel_index(int(np.argmax(le)), le.shape)
            e = fe[j]
            raise ValueError(f"{self.name}: triangles too coarse for the wheel: an edge of "
                             f"{1e3 * le.max():.1f} mm at {_fmt_mm(V[edges[e]].mean(0))} in the "
                             f"mesh frame; under the patch every edge must be <= "
                             f"{frac:.3g} x wheel diameter = {1e3 * limit:.1f} mm (remesh "
                             f"finer)")

        # 3. Best-fit plane of the selected vertices; the surface frame P.
        vid = np.unique(F[sel])
        pts = V[vid]
        uv0 = (pts - c0) @ R0[:, :2]
        core = np.all(np.abs(uv0) <= half, axis=1)
        base = pts[core] if core.sum() >= 3 else pts
        mean = base.mean(axis=0)
        _, _, vt = np.linalg.svd(base - mean, full_matrices=False)
        nz = vt[2] if vt[2] @ n0 >= 0.0 else -vt[2]
        R = self._frame(nz, R0[:, 0], "patch_x_axis")
        origin = c0 - ((c0 - mean) @ nz) * nz
        X_MP = np.eye(4)
        X_MP[:3, :3], X_MP[:3, 3] = R, origin
        self._X_MP = X_MP
        self._X_MP.flags.writeable = False
        super().__init__((-half[0], half[0]), (-half[1], half[1]))
        self.patch = (-W / 2.0, -H / 2.0, W, H)
        #: The patch's polygon in P's (x, y), m, ``(k, 2)``, or None for a rectangle.
        self.polygon = None if poly is None else (poly - origin) @ R[:, :2]
        if poly is not None:  # the bounding rectangle in the fitted plane (a hair off R0's)
            lo_, hi_ = self.polygon.min(axis=0), self.polygon.max(axis=0)
            self.patch = (float(lo_[0]), float(lo_[1]), float(hi_[0] - lo_[0]),
                          float(hi_[1] - lo_[1]))
        self.margin = margin

        # Coverage of the grown patch by the selected triangles (holes, falling off).
        step = min(0.002, 0.5 * float(np.median(elen[fe])))
        nu = max(int(math.ceil(2 * half[0] / step)) + 1, 3)
        nv = max(int(math.ceil(2 * half[1] / step)) + 1, 3)
        if nu * nv > 4_000_000:
            nu, nv = min(nu, 2000), min(nv, 2000)
        ug, vg = np.linspace(-half[0], half[0], nu), np.linspace(-half[1], half[1], nv)
        tri_uv = (tri[sel] - origin) @ R[:, :2]
        covered = _coverage(tri_uv, ug, vg)
        if not covered.all():
            self._raise_uncovered(covered, ug, vg, R, origin, margin)

        # 4. Least-squares bicubic spline of the heights above the plane.
        local = (pts - origin) @ R
        u, v, w = local[:, 0], local[:, 1], local[:, 2]
        lo = np.array([min(u.min(), -half[0]), min(v.min(), -half[1])])
        hi = np.array([max(u.max(), half[0]), max(v.max(), half[1])])
        tx = self._knots(-half[0], half[0], knot)
        ty = self._knots(-half[1], half[1], knot)
        spline = LSQBivariateSpline(u, v, w, tx, ty, bbox=[lo[0], hi[0], lo[1], hi[1]],
                                    kx=3, ky=3)
        self._spline = spline
        self.knot_spacing = knot
        # 5. Residual over the domain.
        dom = (np.abs(u) <= half[0]) & (np.abs(v) <= half[1])
        r = w[dom] - spline.ev(u[dom], v[dom])
        self._residual = np.column_stack([u[dom], v[dom], r])
        self._residual.flags.writeable = False
        self.fit_rms = float(np.sqrt(np.mean(r * r)))
        self.fit_max = float(np.max(np.abs(r)))
        self.n_fit_points = int(len(u))
        self.n_triangles = int(len(sel))
        self.max_edge = float(le.max())

    # --- construction helpers ------------------------------------------------------------
    @staticmethod
    def _frame(n: np.ndarray, xa: np.ndarray, name: str) -> np.ndarray:
        x = xa - (xa @ n) * n
        nx = float(np.linalg.norm(x))
        if nx < math.sin(math.radians(10.0)):
            raise ValueError(f"{name} {np.round(xa, 3).tolist()} lies within 10 deg of the "
                             f"patch normal {np.round(n, 3).tolist()}; give a direction in "
                             f"the patch's plane")
        x /= nx
        return np.column_stack([x, np.cross(n, x), n])

    @staticmethod
    def _knots(a: float, b: float, h: float) -> np.ndarray:
        k = max(1, int(math.ceil((b - a) / h - 1e-9)))
        return np.linspace(a, b, k + 1)[1:-1] if k > 1 else np.array([0.5 * (a + b)])

    def _raise_uncovered(self, covered, ug, vg, R, origin, margin) -> None:
        from scipy.ndimage import label

        lab, n = label(~covered)
        border = set(np.unique(np.concatenate([lab[0], lab[-1], lab[:, 0], lab[:, -1]])))
        border.discard(0)
        sizes = [(int((lab == k).sum()), k) for k in range(1, n + 1)]
        holes = [k for _, k in sorted(sizes, reverse=True) if k not in border]
        du, dv = ug[1] - ug[0], vg[1] - vg[0]

        def where(k):
            jj, ii = np.nonzero(lab == k)
            u, v = ug[ii].mean(), vg[jj].mean()
            span = max(np.ptp(ug[ii]) + du, np.ptp(vg[jj]) + dv)
            p_M = origin + R[:, 0] * u + R[:, 1] * v
            return u, v, span, p_M

        if holes:
            u, v, span, p_M = where(holes[0])
            raise ValueError(f"{self.name}: a hole in the mesh under the path, about "
                             f"{1e3 * span:.0f} mm across, at {_fmt_mm(p_M)} in the mesh frame "
                             f"(patch coordinates {_fmt_mm((u, v))}); fill it (e.g. "
                             f"trimesh.repair.fill_holes, MeshLab 'Close Holes') or move the "
                             f"patch")
        k = max(border, key=lambda k: int((lab == k).sum()))
        u, v, span, p_M = where(k)
        frac = float((~covered).mean())
        raise ValueError(f"{self.name}: the patch falls off the mesh: {100 * frac:.0f} % of the "
                         f"patch grown by {1e3 * margin:.1f} mm (the wheel's radius) has no "
                         f"surface under it, around {_fmt_mm(p_M)} in the mesh frame (patch "
                         f"coordinates {_fmt_mm((u, v))}); move workpiece.patch_point_mm or "
                         f"shrink workpiece.patch_size_mm")

    @classmethod
    def load(cls, path, *, units: str = "m", **kwargs) -> MeshPatchSurface:
        """Read a mesh file (:func:`load_mesh`) and fit its patch; ``kwargs`` as for the
        class (``patch_point``, ``patch_normal``, ``patch_size`` ... in m)."""
        v, f = load_mesh(path, units)
        kwargs.setdefault("name", Path(path).name)
        return cls(v, f, **kwargs)

    # --- data ----------------------------------------------------------------------------
    @property
    def X_MP(self) -> np.ndarray:
        """``(4, 4)`` pose of the surface frame P (the best-fit plane) in the mesh frame M."""
        return self._X_MP

    def to_mesh_frame(self, p_P) -> np.ndarray:
        """Points ``(..., 3)`` of P expressed in the mesh frame M, m."""
        p = np.asarray(p_P, dtype=float)
        return p @ self._X_MP[:3, :3].T + self._X_MP[:3, 3]

    def residual_summary(self) -> dict:
        """Fit residual and size: ``fit_rms_um``, ``fit_max_um``, ``n_fit_points``,
        ``n_triangles``, ``max_edge_mm``."""
        return {"fit_rms_um": 1e6 * self.fit_rms, "fit_max_um": 1e6 * self.fit_max,
                "n_fit_points": self.n_fit_points, "n_triangles": self.n_triangles,
                "max_edge_mm": 1e3 * self.max_edge}

    @property
    def residuals(self) -> np.ndarray:
        """``(k, 3)``: plane coordinates ``u``, ``v`` (m) of the vertices over the domain and
        their residual ``w - fit`` along the plane normal (m), read-only."""
        return self._residual

    def plot_fit(self, fig=None):
        """The fitted surface and its residual, for an engineer checking a scan (axes in mm).

        Left: the fitted height above the best-fit plane (mm) over the domain, with the
        patch outlined. Right: the residual of every vertex (um), its RMS and largest in
        the title.

        Parameters
        ----------
        fig : matplotlib.figure.Figure, optional
            An empty figure; default a new 11 x 4.5 in one.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from matplotlib.patches import Rectangle

        from drake_grind.validation import check_empty_figure

        fig = check_empty_figure(fig, (11.0, 4.5))
        ax1, ax2 = fig.subplots(1, 2, sharey=True)
        (x0, x1), (y0, y1) = self.x_range, self.y_range
        X, Y = np.meshgrid(np.linspace(x0, x1, 121), np.linspace(y0, y1, 121))
        cf = ax1.contourf(1e3 * X, 1e3 * Y, 1e3 * self.height(X, Y), levels=20, cmap="viridis")
        fig.colorbar(cf, ax=ax1, label="height above the best-fit plane (mm)")
        u, v, r = self._residual.T
        lim = float(np.max(np.abs(r))) * 1e6 or 1.0
        sc = ax2.scatter(1e3 * u, 1e3 * v, c=1e6 * r, s=2, cmap="RdBu_r", vmin=-lim, vmax=lim)
        fig.colorbar(sc, ax=ax2, label="residual along the normal (µm)")
        px, py, pw, ph = (1e3 * c for c in self.patch)
        for ax in (ax1, ax2):
            ax.add_patch(Rectangle((px, py), pw, ph, fill=False, edgecolor="k", lw=1.5))
            ax.set_xlabel("x on the fitted plane (mm)")
            ax.set_aspect("equal")
        ax1.set_ylabel("y on the fitted plane (mm)")
        ax1.set_title(f"{self.name}: bicubic fit, knots every {1e3 * self.knot_spacing:g} mm "
                      f"(patch outlined)", fontsize=9)
        ax2.set_title(f"residual: RMS {1e6 * self.fit_rms:.1f} µm, max {1e6 * self.fit_max:.1f} "
                      f"µm, {len(u)} vertices", fontsize=9)
        return fig
