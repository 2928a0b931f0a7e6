"""Meshes for Drake's hydroelastic contact of the bowl wheel (issue 14, paper Fig. 7).

Two pure-geometry pieces, no Drake systems:

- :func:`make_annulus_mesh`: a tetrahedral mesh of the wheel's end-face ring, written as VTK
  text (:meth:`AnnulusMesh.to_vtk`) that Drake loads as a compliant hydroelastic volume;
- :func:`graph_patch_obj`: a triangulated surface patch (Wavefront OBJ text) of a workpiece,
  which Drake loads as a rigid hydroelastic surface.

Both are generated in memory (pydrake's ``InMemoryMesh``); nothing is written unless a caller
asks for a file (:meth:`AnnulusMesh.save_vtk`, to a temporary or cache folder, never into the
repository).

The ring and its pressure field
-------------------------------
The ring is the end face of the wheel and the material behind it, in the face frame ``T``
(origin at the face centre, ``+z_T`` along the tool axis out of the face, into the
workpiece; :data:`drake_grind.cell.robot_models.X_ST` uses the same frame)::

    R1 <= sqrt(x^2 + y^2) <= R2,     -2 H <= z <= 0          (the face is z = 0)

Drake turns a compliant tetrahedral mesh into a pressure field by the elastic-foundation
rule: every vertex gets its distance ``phi`` to the mesh's boundary, the extent
``e = phi / max(phi)``, and the pressure ``p = E e`` with ``E`` the hydroelastic modulus,
linear inside each tetrahedron. For this ring ``phi = min(d, 2 H - d, r - R1, R2 - r)``
(``d = -z`` the depth behind the face) and ``max(phi) = H`` (the mid-plane, as long as
``H <= (R2 - R1) / 2``), so a rigid workpiece that reaches a depth ``d`` behind the face
meets the pressure::

    p = E d / H          (away from the rims; E / H is the foundation stiffness, Pa/m)

and within ``d`` of a rim wall, where Drake's distance field feels the wall, the smaller
``p = E (R2 - r) / H``: the pressure falls to zero at the rim's edge over a band as wide as
the penetration. That band is Drake's model of an edge (the extent is the distance to the
boundary), not a mesh artefact; it matters here because a tilted wheel carries its load right
at the outer rim. To make the mesh represent both exactly, the stations are graded,
radially from both rim walls and axially from the face, with cells of ``first_cell`` growing
by ``growth`` (the same sequence both ways), up to ``graded_depth`` behind the face, then the
mid-plane ``H`` and the back ``2 H``. Angles are uniform, ``n_phi`` cells, with a
vertex at ``phi = 0`` (the lowest point of the tilted face, ``+x_T``). Each cell of the
structured ``(r, phi, d)`` grid is cut into the six tetrahedra of Kuhn's triangulation (all
sharing the cell's main diagonal), which conform across neighbouring cells, the seam at
``phi = 2 pi`` included. In the outer half of the ring the radial index is counted from the
outer wall inward (the interface between the halves, a face of constant radius, is split the
same way from both sides, so the mesh still conforms): near either wall the shared diagonal
of a cell then runs along the kink ``d = R2 - r`` (or ``d = r - R1``) of ``phi``, and with the
same stations radially and axially the interpolant of ``phi`` is exact (up to the last full
graded station behind the face), rim band included. Every tetrahedron is oriented to
positive volume (Drake refuses others).

All quantities are SI (m); nothing here depends on Drake.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_grind.validation import check_finite_array, check_int_range, check_positive, check_range

__all__ = [
    "MeshResolution",
    "MESH_RESOLUTIONS",
    "graded_stations",
    "AnnulusMesh",
    "make_annulus_mesh",
    "graph_patch_obj",
]


@dataclass(frozen=True)
class MeshResolution:
    """How finely :func:`make_annulus_mesh` cuts the ring.

    Attributes
    ----------
    first_cell : float
        Size of the cells at the rim walls and at the face, m, > 0. Default 25 um: below the
        micrometre-to-tens-of-micrometres penetration of a stiff wheel, so the pressure's
        interpolant is exact to within a cell of the rims.
    growth : float
        Ratio of neighbouring cell sizes away from the walls and the face, >= 1. Default 3.
    n_phi : int
        Number of (uniform) angular cells, >= 12. Default 360 (1 deg, 0.65 mm at the outer rim
        of the 75 mm face; the rim polygon sits at most 1.4 um inside the circle).
    graded_depth : float
        Depth behind the face down to which the axial stations are graded, m, > 0; it must
        exceed the deepest penetration. Default 0.5 mm.
    """

    first_cell: float = 25e-6
    growth: float = 3.0
    n_phi: int = 360
    graded_depth: float = 0.5e-3

    def __post_init__(self):
        check_positive("first_cell", self.first_cell, "m")
        check_range("growth", self.growth, 1.0, 100.0)
        check_int_range("n_phi", self.n_phi, 12)
        check_positive("graded_depth", self.graded_depth, "m")


#: Named resolutions (CLI ``--mesh``, notebook sensitivity). For the 75 / 45 mm face:
#: 36 k tetrahedra (coarse, 3 deg), 156 k (default, 1 deg), 363 k (fine, 0.5 deg).
MESH_RESOLUTIONS = {
    "coarse": MeshResolution(first_cell=50e-6, growth=3.0, n_phi=120),
    "default": MeshResolution(),
    "fine": MeshResolution(first_cell=12.5e-6, growth=3.0, n_phi=720),
}


def graded_stations(length: float, first_cell: float, growth: float) -> np.ndarray:
    """Stations from 0 to ``length`` with cells ``first_cell * growth**k``, m.

    The cells grow geometrically from 0; the last one ends at ``length`` (a remainder shorter
    than half the next cell is merged into the previous cell).

    Parameters
    ----------
    length : float
        Interval length, m, > 0.
    first_cell : float
        Size of the first cell, m, > 0 (clipped to ``length``).
    growth : float
        Ratio of neighbouring cells, >= 1.

    Returns
    -------
    numpy.ndarray
        Increasing stations, ``[0, ..., length]``, at least two.

    Examples
    --------
    >>> [round(float(s) * 1e6) for s in graded_stations(0.5e-3, 25e-6, 3.0)]   # um
    [0, 25, 100, 325, 500]
    """
    length = check_positive("length", length, "m")
    d = min(check_positive("first_cell", first_cell, "m"), length)
    g = check_range("growth", growth, 1.0, 100.0)
    s = [0.0]
    while s[-1] + d < length:
        s.append(s[-1] + d)
        d *= g
    if len(s) > 1 and length - s[-1] < 0.5 * d / g:
        s[-1] = length
    else:
        s.append(length)
    return np.array(s)


@dataclass(frozen=True, eq=False)
class AnnulusMesh:
    """A tetrahedral mesh of the wheel's end-face ring (see the module docstring).

    Attributes
    ----------
    vertices : numpy.ndarray
        ``(N, 3)`` vertex positions in the face frame ``T``, m.
    tetrahedra : numpy.ndarray
        ``(M, 4)`` vertex indices, each tetrahedron of positive volume
        (``det[v1 - v0, v2 - v0, v3 - v0] > 0``).
    radii, angles, depths : numpy.ndarray
        The grid's stations: radii (m) from ``R1`` to ``R2``, angles (rad) from 0, depths (m)
        behind the face from 0 to ``2 H``.
    """

    vertices: np.ndarray
    tetrahedra: np.ndarray
    radii: np.ndarray
    angles: np.ndarray
    depths: np.ndarray

    @property
    def r_inner(self) -> float:
        """``R1``, m."""
        return float(self.radii[0])

    @property
    def r_outer(self) -> float:
        """``R2``, m."""
        return float(self.radii[-1])

    @property
    def thickness(self) -> float:
        """Axial thickness of the ring ``2 H``, m."""
        return float(self.depths[-1])

    def distance_to_boundary(self) -> np.ndarray:
        """Each vertex's distance to the ring's boundary, m (what Drake computes, ``phi``).

        ``min(d, 2 H - d, r - R1, R2 - r)`` with ``d`` the depth behind the face; the distance
        to the true circular walls (Drake measures to the mesh's chords, at most the rim
        polygon's sag closer).
        """
        v = self.vertices
        r = np.hypot(v[:, 0], v[:, 1])
        d = -v[:, 2]
        return np.maximum(np.minimum.reduce([d, self.thickness - d, r - self.r_inner,
                                             self.r_outer - r]), 0.0)

    @property
    def exact_depth(self) -> float:
        """Depth behind the face down to which the axial stations equal the radial ones from
        the walls, m: Drake's field is interpolated exactly, rim band included, for contact
        no deeper than this."""
        s = self.radii - self.r_inner
        n = 0
        while (n + 1 < self.depths.size and n + 1 < s.size
               and abs(self.depths[n + 1] - s[n + 1]) <= 1e-12):
            n += 1
        return float(self.depths[n])

    @property
    def foundation_depth(self) -> float:
        """``H = max(phi)`` over the vertices, m: the depth at which the extent reaches 1."""
        return float(self.distance_to_boundary().max())

    def tetrahedron_volumes(self) -> np.ndarray:
        """Signed volume of every tetrahedron, m^3 (all > 0)."""
        v = self.vertices[self.tetrahedra]
        a, b, c = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0], v[:, 3] - v[:, 0]
        return np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0

    def volume(self) -> float:
        """Volume of the mesh, m^3: the ring's ``pi (R2^2 - R1^2) 2 H`` on a polygonal rim."""
        return float(self.tetrahedron_volumes().sum())

    def to_vtk(self) -> str:
        """The mesh as legacy-ASCII VTK (unstructured grid of tetrahedra), the text Drake reads."""
        n, m = len(self.vertices), len(self.tetrahedra)
        pts = "\n".join(" ".join(f"{c:.17g}" for c in v) for v in self.vertices.tolist())
        cells = "\n".join("4 {} {} {} {}".format(*t) for t in self.tetrahedra.tolist())
        return (f"# vtk DataFile Version 3.0\ndrake_grind bowl-wheel end-face ring\nASCII\n"
                f"DATASET UNSTRUCTURED_GRID\nPOINTS {n} double\n{pts}\n"
                f"CELLS {m} {5 * m}\n{cells}\nCELL_TYPES {m}\n" + "10\n" * m)

    def save_vtk(self, path) -> Path:
        """Write :meth:`to_vtk` to ``path`` (use a temporary or cache folder); return the path."""
        p = Path(path)
        p.write_text(self.to_vtk())
        return p


# The six tetrahedra of Kuhn's triangulation of a cube: one per order in which the three
# index axes are stepped from the corner (0, 0, 0) to (1, 1, 1).
_KUHN_ORDERS = ((0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0))


def make_annulus_mesh(r_inner: float, r_outer: float, *, foundation_depth: float = 2.5e-3,
                      resolution: MeshResolution | None = None) -> AnnulusMesh:
    """Tetrahedral mesh of the wheel's end-face ring ``R1 <= r <= R2``, ``-2 H <= z <= 0``.

    Parameters
    ----------
    r_inner : float
        ``R1``, m, > 0.
    r_outer : float
        ``R2``, m, > ``r_inner``.
    foundation_depth : float, optional
        ``H``, m: half the ring's thickness, the depth at which Drake's extent field reaches 1;
        in ``(resolution.graded_depth, (R2 - R1) / 2]``. Default 2.5 mm.
    resolution : MeshResolution, optional
        Default ``MeshResolution()`` (:data:`MESH_RESOLUTIONS` ``"default"``).

    Returns
    -------
    AnnulusMesh

    Examples
    --------
    >>> m = make_annulus_mesh(0.0225, 0.0375, resolution=MESH_RESOLUTIONS["coarse"])
    >>> round(m.foundation_depth * 1e3, 6)
    2.5
    """
    res = MeshResolution() if resolution is None else resolution
    if not isinstance(res, MeshResolution):
        raise ValueError(f"resolution must be a MeshResolution, got {type(res).__name__}")
    r1 = check_positive("r_inner", r_inner, "m")
    r2 = check_positive("r_outer", r_outer, "m")
    if not r2 > r1:
        raise ValueError(f"r_outer must be > r_inner = {r1!r} m, got {r2!r} m")
    half = (r2 - r1) / 2.0
    h = check_range("foundation_depth", foundation_depth, res.graded_depth, half, "m",
                    low_inclusive=False)

    a = graded_stations(half, res.first_cell, res.growth)
    radii = np.concatenate([r1 + a, (r2 - a[::-1])[1:]])
    radii[-1] = r2
    graded = graded_stations(res.graded_depth, res.first_cell, res.growth)
    depths = np.concatenate([graded, [h, 2.0 * h]])
    n_phi = res.n_phi
    angles = np.arange(n_phi) * (2.0 * math.pi / n_phi)

    nr, nd = radii.size - 1, depths.size - 1
    rr, pp, dd = np.meshgrid(radii, angles, depths, indexing="ij")
    vertices = np.stack([rr * np.cos(pp), rr * np.sin(pp), -dd], axis=-1).reshape(-1, 3)

    def index(i, j, k):
        return (i * n_phi + j % n_phi) * (nd + 1) + k

    i0, j0, k0 = (g.ravel() for g in np.meshgrid(np.arange(nr), np.arange(n_phi),
                                                 np.arange(nd), indexing="ij"))
    # In the outer half the radial index runs inward (from the outer wall), so that there too
    # the cells' shared diagonal follows the kink d = R2 - r of the distance field.
    outer = i0 >= a.size - 1
    tets = []
    for order in _KUHN_ORDERS:
        step = [0, 0, 0]
        corners = [index(np.where(outer, i0 + 1, i0), j0, k0)]
        for axis in order:
            step[axis] += 1
            i = np.where(outer, i0 + 1 - step[0], i0 + step[0])
            corners.append(index(i, j0 + step[1], k0 + step[2]))
        tets.append(np.stack(corners, axis=-1))
    tets = np.concatenate(tets)
    mesh = AnnulusMesh(vertices, tets, radii, angles, depths)
    negative = mesh.tetrahedron_volumes() < 0.0
    tets[negative, 2], tets[negative, 3] = tets[negative, 3].copy(), tets[negative, 2].copy()
    return AnnulusMesh(vertices, tets, radii, angles, depths)


def graph_patch_obj(height, half_size: float, spacing, spacing_y=None) -> str:
    """A triangulated height-field patch ``z = height(x, y)`` as Wavefront OBJ text.

    The patch covers the square ``|x|, |y| <= half_size`` on a grid of ``spacing`` in x and
    ``spacing_y`` in y (each rounded so that a whole number of cells fits); every vertex lies
    on the surface, and the triangles wind counter-clockwise seen from ``+z``, so their
    normals point to ``+z`` (out of the material, toward the tool). A chord of length ``s``
    on curvature ``k`` sags ``k s^2 / 8`` below the surface: 0.16 um at ``s`` = 0.5 mm on a
    200 mm radius.

    Parameters
    ----------
    height : callable
        ``height(x, y) -> z`` (m), vectorised over arrays.
    half_size : float
        Half the side of the square, m, > 0.
    spacing : float
        Grid spacing in x, m, in ``(0, half_size]``.
    spacing_y : float, optional
        Grid spacing in y, m, in ``(0, half_size]``. Default ``spacing``.

    Returns
    -------
    str
        OBJ text (``v`` and ``f`` lines, 1-based indices).
    """
    half = check_positive("half_size", half_size, "m")
    sx = check_range("spacing", spacing, 0.0, half, "m", low_inclusive=False)
    sy = sx if spacing_y is None else check_range("spacing_y", spacing_y, 0.0, half, "m",
                                                  low_inclusive=False)
    nx = max(2, int(math.ceil(2.0 * half / sx)))
    ny = max(2, int(math.ceil(2.0 * half / sy)))
    x, y = np.meshgrid(np.linspace(-half, half, nx + 1), np.linspace(-half, half, ny + 1),
                       indexing="ij")
    z = check_finite_array("height(x, y)", height(x, y))
    if z.shape != x.shape:
        z = np.broadcast_to(z, x.shape)
    pts = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    i, j = (a.ravel() for a in np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij"))
    v00 = i * (ny + 1) + j + 1
    v10 = v00 + (ny + 1)
    v11 = v10 + 1
    v01 = v00 + 1
    faces = np.concatenate([np.stack([v00, v10, v11], -1), np.stack([v00, v11, v01], -1)])
    lines = [f"v {a:.17g} {b:.17g} {c:.17g}" for a, b, c in pts.tolist()]
    lines += [f"f {a} {b} {c}" for a, b, c in faces.tolist()]
    return "\n".join(lines) + "\n"
