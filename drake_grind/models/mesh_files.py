"""Mesh files for the mesh workpieces: reading and writing STL, OBJ and PLY (trimesh), a graph
surface triangulated as a test mesh or a synthetic scan, and the scan this project ships.

:func:`load_mesh` is where a file's problems are named (missing, unreadable, not a triangle
mesh, empty, a size that contradicts its unit); the patch's own checks are
:class:`drake_grind.models.mesh_surface.MeshPatchSurface`'s. SI inside (m); ``units="mm"``
only at the file.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from drake_grind.config import MESH_SUFFIXES
from drake_grind.validation import check_positive

__all__ = ["MESH_SUFFIXES", "BLADE_MESH_URL", "blade_patch_mesh", "grid_mesh", "load_mesh",
           "save_mesh"]

#: A mesh "in m" larger than this across is taken to be in mm (a hint), m.
_MM_AS_M_SIZE = 10.0
#: A mesh "in mm" smaller than this across is taken to be in m (a hint), m.
_M_AS_MM_SIZE = 0.01


def _trimesh():
    try:
        import trimesh
    except ImportError:
        raise ValueError("meshes are read with trimesh, which is not installed: pip install "
                         "'drake_grind[mesh]' (or pip install trimesh)") from None
    return trimesh


# ---------------------------------------------------------------------------
# Files
# ---------------------------------------------------------------------------

def load_mesh(path, units: str = "m") -> tuple[np.ndarray, np.ndarray]:
    """Read a triangle mesh (STL, OBJ or PLY) with trimesh; vertices in m.

    Parameters
    ----------
    path : str or os.PathLike
        The file; its suffix (case-insensitive) must be one of :data:`MESH_SUFFIXES`.
    units : {"m", "mm"}, optional
        Length unit of the file's coordinates. Default ``"m"``.

    Returns
    -------
    vertices : numpy.ndarray
        ``(n, 3)`` vertex positions in the mesh frame M, m.
    faces : numpy.ndarray
        ``(m, 3)`` vertex indices of each triangle (int).

    Raises
    ------
    ValueError
        Naming the file: missing, not readable, not a triangle mesh (a point cloud, lines),
        empty, or of a size that suggests the other unit (a hint which to set).
    """
    trimesh = _trimesh()
    path = Path(path)
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise ValueError(f"{path.name}: a mesh must be one of {', '.join(MESH_SUFFIXES)}, "
                         f"got {path.suffix!r}")
    if units not in ("m", "mm"):
        raise ValueError(f"mesh units must be 'm' or 'mm', got {units!r}")
    if not path.is_file():
        raise ValueError(f"{path}: no such mesh file")
    try:
        obj = trimesh.load(str(path), process=False, force=None)
    except Exception as e:  # trimesh raises many kinds on a broken file
        raise ValueError(f"{path.name}: cannot be read as a mesh ({type(e).__name__}: {e})") \
            from None
    if isinstance(obj, trimesh.Scene):
        geoms = list(obj.geometry.values())
        if not geoms:
            raise ValueError(f"{path.name}: the mesh is empty (no geometry)")
        if not all(isinstance(g, trimesh.Trimesh) for g in geoms):
            kinds = sorted({type(g).__name__ for g in geoms})
            raise ValueError(f"{path.name}: not a triangle mesh (it holds {', '.join(kinds)})")
        obj = trimesh.util.concatenate(geoms)
    if not isinstance(obj, trimesh.Trimesh):
        raise ValueError(f"{path.name}: not a triangle mesh (trimesh read a "
                         f"{type(obj).__name__}: points or lines, no triangles)")
    # An STL stores each triangle's corners apart: weld equal vertices so that triangles
    # share their edges (nothing else is repaired; the checks see the mesh as it is).
    obj.merge_vertices()
    v = np.asarray(obj.vertices, dtype=float)
    f = np.asarray(obj.faces, dtype=np.int64)
    if f.size == 0 or v.size == 0:
        raise ValueError(f"{path.name}: the mesh is empty ({len(v)} vertices, "
                         f"{len(f)} triangles)")
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"{path.name}: not a triangle mesh (faces of {f.shape[-1]} vertices)")
    if not np.all(np.isfinite(v)):
        i = int(np.flatnonzero(~np.all(np.isfinite(v), axis=1))[0])
        raise ValueError(f"{path.name}: vertex {i} is not finite: {v[i].tolist()}")
    scale = 1e-3 if units == "mm" else 1.0
    v = v * scale
    size = float(np.max(np.ptp(v, axis=0)))
    if units == "m" and size > _MM_AS_M_SIZE:
        raise ValueError(f"{path.name}: the mesh is {size:.4g} m across, read in m: it looks "
                         f"like a mesh in mm; set workpiece.mesh_units: mm")
    if units == "mm" and size < _M_AS_MM_SIZE:
        raise ValueError(f"{path.name}: the mesh is {1e3 * size:.4g} mm across, read in mm: "
                         f"it looks like a mesh in m; set workpiece.mesh_units: m")
    return v, f


def save_mesh(path, vertices, faces, units: str = "m") -> None:
    """Write a triangle mesh (vertices in m) to STL, OBJ or PLY with trimesh.

    ``units`` is the unit written to the file (``"mm"`` multiplies by 1000). An STL is
    written binary. The file is written to a temporary name first and renamed.
    """
    trimesh = _trimesh()
    path = Path(path)
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise ValueError(f"{path.name}: a mesh must be one of {', '.join(MESH_SUFFIXES)}")
    scale = 1e3 if units == "mm" else 1.0
    mesh = trimesh.Trimesh(np.asarray(vertices, dtype=float) * scale,
                           np.asarray(faces, dtype=np.int64), process=False)
    tmp = path.with_name(path.name + ".tmp")
    mesh.export(str(tmp), file_type=path.suffix.lower().lstrip("."))
    tmp.replace(path)


def grid_mesh(surface, region, spacing: float, *, noise_std: float = 0.0, seed: int = 0,
              X_MP=None) -> tuple[np.ndarray, np.ndarray]:
    """Triangulate a graph surface on a regular grid: a test mesh or a synthetic scan.

    Parameters
    ----------
    surface : GraphSurface
        The surface (its ``point`` and ``normal`` are used).
    region : tuple of float
        ``(x0, y0, width, height)`` in the surface's frame, m.
    spacing : float
        Largest grid step, m, > 0 (each cell is split into two triangles).
    noise_std : float, optional
        Standard deviation of a scanner-like noise added to every vertex along the
        surface normal, m, >= 0. Default 0.
    seed : int, optional
        Seed of the noise.
    X_MP : numpy.ndarray, optional
        ``(4, 4)`` pose of the surface frame P in the mesh frame M; default identity.

    Returns
    -------
    vertices, faces : numpy.ndarray
        ``(n, 3)`` in M, m; ``(m, 3)`` int, wound so that the normals point along the
        surface's outward normal.
    """
    x0, y0, w, h = (float(v) for v in region)
    step = check_positive("spacing", spacing, "m")
    nx, ny = max(1, math.ceil(w / step - 1e-9)), max(1, math.ceil(h / step - 1e-9))
    xs, ys = np.linspace(x0, x0 + w, nx + 1), np.linspace(y0, y0 + h, ny + 1)
    X, Y = np.meshgrid(xs, ys)                       # (ny+1, nx+1)
    p = np.asarray(surface.point(X, Y), dtype=float).reshape(-1, 3)
    if noise_std > 0.0:
        n = np.asarray(surface.normal(X, Y), dtype=float).reshape(-1, 3)
        p = p + np.random.default_rng(seed).normal(0.0, noise_std, (len(p), 1)) * n
    idx = np.arange((ny + 1) * (nx + 1)).reshape(ny + 1, nx + 1)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    if X_MP is not None:
        T = np.asarray(X_MP, dtype=float)
        p = p @ T[:3, :3].T + T[:3, 3]
    return p, faces


# ---------------------------------------------------------------------------
# The shipped example: the blade patch as a scan
# ---------------------------------------------------------------------------

#: The shipped example mesh (``package://drake_grind/workpieces/blade_patch.stl``, in mm).
BLADE_MESH_URL = "package://drake_grind/workpieces/blade_patch.stl"


def blade_patch_mesh(spacing: float = 0.004, noise_std: float = 2.0e-5, seed: int = 20,
                     border: float = 0.06):
    """The paper's blade patch as a synthetic scan: the example mesh this project ships.

    The default :class:`~drake_grind.models.workpiece.BladeSurface`'s paper patch
    (200 x 300 mm near the tip edge) grown by ``border`` on every side, triangulated on a
    ``spacing`` grid (:func:`grid_mesh`) with Gaussian noise of ``noise_std`` along the
    normal (a scanner's; 20 um by default), in the blade's frame P (the mesh frame M = P).

    Returns
    -------
    vertices, faces : numpy.ndarray
        The mesh, m.
    patch : dict
        The patch in the mesh frame: ``patch_point`` (m), ``patch_normal``,
        ``patch_x_axis``, ``patch_size`` (m), as :class:`MeshPatchSurface` takes them.
    """
    from drake_grind.models.workpiece import BladeSurface

    blade = BladeSurface()
    x0, y0, w, h = blade.paper_patch()
    V, F = grid_mesh(blade, (x0 - border, y0 - border, w + 2 * border, h + 2 * border),
                     spacing, noise_std=noise_std, seed=seed)
    cx, cy = x0 + w / 2.0, y0 + h / 2.0
    patch = {"patch_point": np.asarray(blade.point(cx, cy), dtype=float),
             "patch_normal": np.asarray(blade.normal(cx, cy), dtype=float),
             "patch_x_axis": np.array([1.0, 0.0, 0.0]), "patch_size": (w, h)}
    return V, F, patch


if __name__ == "__main__":  # python -m drake_grind.models.mesh_files: rewrite the example
    from drake_grind.validation import models_dir

    out = models_dir() / "workpieces" / "blade_patch.stl"
    out.parent.mkdir(exist_ok=True)
    V, F, patch = blade_patch_mesh()
    save_mesh(out, V, F, units="mm")
    print(f"wrote {out} ({out.stat().st_size / 1e3:.0f} kB, {len(F)} triangles); patch "
          f"point {np.round(1e3 * patch['patch_point'], 3).tolist()} mm, normal "
          f"{np.round(patch['patch_normal'], 6).tolist()}")
