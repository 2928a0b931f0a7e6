"""Heights on a grid (measured or CAD data) as a graph surface: the shared spline surface
and :class:`HeightGridSurface` (CSV, NPZ, NPY).

:class:`SplineGraphSurface` is a :class:`~drake_grind.models.workpiece.GraphSurface` whose
height is a bicubic spline (its curvature from the spline's derivatives);
:class:`HeightGridSurface` fits one to heights on a grid, and
:class:`~drake_grind.models.mesh_surface.MeshPatchSurface` to a scanned mesh. SI (m) inside;
the file formats are in mm where their names say so.
"""

from __future__ import annotations

import csv
import math
import zipfile
from pathlib import Path

import numpy as np

from drake_grind.models.workpiece import _WHEEL_DIAMETER, GraphSurface, _xy
from drake_grind.validation import check_positive

__all__ = ["SplineGraphSurface", "HeightGridSurface"]

def _fmt(v: float) -> str:
    return f"{v:.6g}"


def _check_axis(name: str, value, wheel_diameter: float) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array of coordinates in mm, got shape {a.shape}")
    if a.size < 4:
        raise ValueError(f"{name} has {a.size} samples; a cubic spline needs at least 4 per axis")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"{name} must be finite; {name}[{i}] = {float(a[i])!r} mm")
    step = np.diff(a)
    bad = np.flatnonzero(~(step > 0.0))
    if bad.size:
        i = int(bad[0]) + 1
        raise ValueError(f"{name} must be strictly increasing; {name}[{i}] = {_fmt(a[i])} mm is "
                         f"not greater than {name}[{i - 1}] = {_fmt(a[i - 1])} mm "
                         f"(first offending index {i})")
    span = float(a[-1] - a[0])
    if span < 5.0:
        raise ValueError(f"{name} spans only {_fmt(span)} mm ({_fmt(a[0])} to {_fmt(a[-1])}): "
                         "the grid is read in mm; a patch in metres (0.2 for 200 mm) must be "
                         "multiplied by 1000")
    limit_mm = wheel_diameter * 1e3 / 3.0
    j = int(np.argmax(step))
    if step[j] > limit_mm * (1.0 + 1e-12):
        raise ValueError(f"{name} spacing {_fmt(step[j])} mm (between {name}[{j}] = "
                         f"{_fmt(a[j])} mm and {name}[{j + 1}] = {_fmt(a[j + 1])} mm) is too "
                         f"coarse for the wheel: it must be <= wheel_diameter/3 = "
                         f"{_fmt(limit_mm)} mm")
    return a


class SplineGraphSurface(GraphSurface):
    """A graph surface whose height is a bivariate spline (``self._spline``, SI, with
    scipy's ``ev(x, y, dx, dy)``): the height grid's interpolation and a mesh patch's fit
    (:class:`drake_grind.models.mesh_surface.MeshPatchSurface`) share its evaluation."""

    _spline = None  # set by the subclass's constructor

    def _ev(self, x, y, dx, dy):
        x, y = _xy(x, y)
        return self._spline.ev(x.ravel(), y.ravel(), dx=dx, dy=dy).reshape(x.shape)

    def height(self, x, y):
        return self._ev(x, y, 0, 0)

    def gradient(self, x, y):
        return self._ev(x, y, 1, 0), self._ev(x, y, 0, 1)

    def hessian(self, x, y):
        return self._ev(x, y, 2, 0), self._ev(x, y, 1, 1), self._ev(x, y, 0, 2)


class HeightGridSurface(SplineGraphSurface):
    """A surface from heights sampled on a rectangular grid, interpolated by a cubic spline.

    Build it with :meth:`from_arrays` (arrays in mm) or :meth:`load` (a file).
    Heights are interpolated with :class:`scipy.interpolate.RectBivariateSpline`
    (cubic in x and y, interpolating: ``s = 0``), so gradient and Hessian exist
    and are continuous; the spline works in SI (m).

    The grid layout is the same everywhere: ``x_mm`` has ``nx`` strictly
    increasing values, ``y_mm`` has ``ny``, and ``z_mm`` has shape ``(ny, nx)``
    with ``z_mm[i, j]`` the height at ``(x_mm[j], y_mm[i])`` (rows are y,
    columns are x, as in the CSV layout of :meth:`load`).

    Checks (each a ``ValueError`` naming what is wrong): axes 1-D, finite,
    strictly increasing (the first offending index is named), at least 4
    samples per axis (cubic spline); ``z_mm`` of shape ``(ny, nx)`` and finite
    (the first bad row/column, its x and y in mm and the value are named);
    largest spacing of each axis ``<= wheel_diameter / 3``, so the wheel's end
    face spans at least three samples.

    Parameters
    ----------
    x_mm, y_mm : array_like
        Grid coordinates, mm.
    z_mm : array_like
        Heights, mm, shape ``(len(y_mm), len(x_mm))``.
    wheel_diameter : float, optional
        Wheel end-face diameter used for the spacing check, m, > 0. Default
        0.075 m (paper).
    """

    def __init__(self, x_mm, y_mm, z_mm, *, wheel_diameter: float = _WHEEL_DIAMETER):
        from scipy.interpolate import RectBivariateSpline

        d = check_positive("wheel_diameter", wheel_diameter, "m")
        xs = _check_axis("x_mm", x_mm, d)
        ys = _check_axis("y_mm", y_mm, d)
        z = np.asarray(z_mm, dtype=float)
        want = (ys.size, xs.size)
        if z.shape != want:
            hint = "; transpose it (rows are y, columns are x)" if z.shape == want[::-1] else ""
            raise ValueError(f"z_mm must have shape (len(y_mm), len(x_mm)) = {want}, got "
                             f"{z.shape}{hint}")
        bad = ~np.isfinite(z)
        if np.any(bad):
            i, j = (int(v) for v in np.argwhere(bad)[0])
            rows = np.flatnonzero(bad.any(axis=1))
            nb = int(bad.sum())
            raise ValueError(f"z_mm has {nb} non-finite value{'s' if nb > 1 else ''} in "
                             f"{rows.size} row{'s' if rows.size > 1 else ''}; "
                             f"the first is at row {i}, column {j} (y = {_fmt(ys[i])} mm, "
                             f"x = {_fmt(xs[j])} mm): {float(z[i, j])!r} mm")
        self.wheel_diameter = d
        self._x_mm, self._y_mm, self._z_mm = xs.copy(), ys.copy(), z.copy()
        for a in (self._x_mm, self._y_mm, self._z_mm):
            a.flags.writeable = False
        super().__init__((xs[0] * 1e-3, xs[-1] * 1e-3), (ys[0] * 1e-3, ys[-1] * 1e-3))
        self._spline = RectBivariateSpline(xs * 1e-3, ys * 1e-3, z.T * 1e-3, kx=3, ky=3, s=0)

    # --- construction ------------------------------------------------------------------
    @classmethod
    def from_arrays(cls, x_mm, y_mm, z_mm, *, wheel_diameter: float = _WHEEL_DIAMETER):
        """Build from grid arrays in mm (layout in the class docstring).

        Parameters
        ----------
        x_mm : array_like, shape (nx,)
            Strictly increasing x values, mm.
        y_mm : array_like, shape (ny,)
            Strictly increasing y values, mm.
        z_mm : array_like, shape (ny, nx)
            ``z_mm[i, j]`` is the height at ``(x_mm[j], y_mm[i])``, mm.
        wheel_diameter : float, optional
            Wheel end-face diameter for the spacing check, m. Default 0.075 m.

        Returns
        -------
        HeightGridSurface
        """
        return cls(x_mm, y_mm, z_mm, wheel_diameter=wheel_diameter)

    @classmethod
    def from_points(cls, points_mm, *, wheel_diameter: float = _WHEEL_DIAMETER):
        """Build from a point list ``(N, 3)`` of ``x, y, z`` in mm that fills a regular grid.

        Every pair of the ``nx`` distinct x and ``ny`` distinct y values must
        occur exactly once (``N = nx ny``; order free; values must repeat
        exactly, as when written from the same grid).
        """
        p = np.asarray(points_mm, dtype=float)
        if p.ndim != 2 or p.shape[1] != 3:
            raise ValueError(f"points_mm must have shape (N, 3) (columns x, y, z in mm), "
                             f"got {p.shape}")
        bad = np.flatnonzero(~np.all(np.isfinite(p[:, :2]), axis=1))
        if bad.size:
            raise ValueError(f"points_mm has non-finite x or y; first at point {int(bad[0])}: "
                             f"{p[bad[0], :2].tolist()} mm")
        xs, jx = np.unique(p[:, 0], return_inverse=True)
        ys, iy = np.unique(p[:, 1], return_inverse=True)
        if xs.size * ys.size != p.shape[0]:
            raise ValueError(f"points_mm is not a regular grid: {p.shape[0]} points, but "
                             f"{xs.size} distinct x and {ys.size} distinct y values "
                             f"({xs.size * ys.size} points expected)")
        z = np.full((ys.size, xs.size), np.nan)
        seen = np.zeros(z.shape, dtype=bool)
        for k, (i, j) in enumerate(zip(iy, jx, strict=True)):
            if seen[i, j]:
                raise ValueError(f"points_mm is not a regular grid: point {k} repeats "
                                 f"(x, y) = ({_fmt(xs[j])}, {_fmt(ys[i])}) mm")
            seen[i, j] = True
            z[i, j] = p[k, 2]
        return cls(xs, ys, z, wheel_diameter=wheel_diameter)

    @classmethod
    def load(cls, path, *, wheel_diameter: float = _WHEEL_DIAMETER):
        """Read heights from a ``.csv``, ``.npz`` or ``.npy`` file (all values in mm).

        CSV, grid layout (comma separated; blank lines and lines starting with
        ``#`` are skipped)::

            y\\x,   x_0,    x_1,    ...,  x_{nx-1}
            y_0,   z_00,   z_01,   ...,  z_0(nx-1)
            y_1,   z_10,   ...
            ...

        The first row holds a leading cell that is empty or a label (any text
        that is not a number; it is ignored) and then the ``nx`` x values; each
        following row holds a y value and then the ``nx`` heights at that y.
        An empty height cell is read as NaN (and so rejected, with its place).

        CSV, point list: every row has exactly three cells ``x, y, z``
        (optionally after one header row of labels such as ``x_mm,y_mm,z_mm``),
        filling a regular grid as in :meth:`from_points`. A file whose first
        cell is a number and whose rows have three cells is read as a point
        list.

        NPZ: an archive (``numpy.savez``) with arrays ``x_mm`` (nx,), ``y_mm``
        (ny,) and ``z_mm`` (ny, nx).

        NPY: a single 2-D float array, either the CSV grid table (shape
        ``(ny + 1, nx + 1)``: ``[0, 1:]`` the x values, ``[1:, 0]`` the y
        values, ``[1:, 1:]`` the heights, ``[0, 0]`` ignored) or, if it has
        exactly 3 columns, a point list. Pickled objects are not read.

        Parameters
        ----------
        path : str or os.PathLike
            File to read; the suffix (case-insensitive) picks the format.
        wheel_diameter : float, optional
            Wheel end-face diameter for the spacing check, m. Default 0.075 m.

        Returns
        -------
        HeightGridSurface
        """
        path = Path(path)
        try:
            return cls._load(path, wheel_diameter)
        except UnicodeDecodeError as e:
            raise ValueError(f"{path.name}: not a UTF-8 text file (byte {e.start}); save the "
                             "CSV as UTF-8 (numbers in mm, comma separated)") from None
        except (zipfile.BadZipFile, EOFError) as e:
            raise ValueError(f"{path.name}: not a readable .npz archive ({e}); write it with "
                             "numpy.savez(path, x_mm=..., y_mm=..., z_mm=...)") from None
        except OSError as e:
            raise ValueError(f"{path.name}: cannot be read ({e})") from None
        except ValueError as e:
            msg = str(e)
            if "allow_pickle" in msg or "pickled" in msg.lower():
                raise ValueError(f"{path.name}: holds Python objects (pickled), not a float "
                                 "array; pickles are not read (save a float array)") from None
            if not msg.startswith(path.name):
                raise ValueError(f"{path.name}: {msg}") from None
            raise

    @classmethod
    def _load(cls, path: Path, wheel_diameter: float):
        suffix = path.suffix.lower()
        if suffix == ".csv":
            return cls._load_csv(path, wheel_diameter)
        if suffix == ".npz":
            if not zipfile.is_zipfile(path):
                raise ValueError(f"{path.name}: not an .npz (zip) archive; write it with "
                                 "numpy.savez(path, x_mm=..., y_mm=..., z_mm=...)")
            with np.load(path, allow_pickle=False) as data:
                missing = [k for k in ("x_mm", "y_mm", "z_mm") if k not in data.files]
                if missing:
                    raise ValueError(f"{path.name}: missing arrays {missing}; an .npz must hold "
                                     f"x_mm, y_mm and z_mm, found {sorted(data.files)}")
                return cls(data["x_mm"], data["y_mm"], data["z_mm"],
                           wheel_diameter=wheel_diameter)
        if suffix == ".npy":
            a = np.load(path, allow_pickle=False)
            if a.ndim != 2:
                raise ValueError(f"{path.name}: an .npy must hold a 2-D array (grid table or "
                                 f"N x 3 point list), got shape {a.shape}")
            if a.shape[1] == 3:
                return cls.from_points(a, wheel_diameter=wheel_diameter)
            return cls(a[0, 1:], a[1:, 0], a[1:, 1:], wheel_diameter=wheel_diameter)
        raise ValueError(f"path must end in .csv, .npz or .npy, got {path.name!r}")

    @classmethod
    def _load_csv(cls, path: Path, wheel_diameter: float):
        rows = []   # (line number, cells)
        with open(path, newline="", encoding="utf-8") as fh:
            for lineno, cells in enumerate(csv.reader(fh), start=1):
                cells = [c.strip() for c in cells]
                if not any(cells) or cells[0].startswith("#"):
                    continue
                rows.append((lineno, cells))
        if not rows:
            raise ValueError(f"{path.name}: no data rows")

        def num(lineno, col, text, empty_is_nan=False):
            if text == "" and empty_is_nan:
                return math.nan
            try:
                return float(text)
            except ValueError:
                raise ValueError(f"{path.name}, line {lineno}, column {col + 1}: {text!r} is not "
                                 f"a number") from None

        def is_num(text):
            try:
                float(text)
            except ValueError:
                return False
            return True

        first_line, head = rows[0]
        grid = (not is_num(head[0])) and len(head) > 1 and all(is_num(c) for c in head[1:])
        if grid:
            x = [num(first_line, k, c) for k, c in enumerate(head) if k > 0]
            y, z = [], []
            for lineno, cells in rows[1:]:
                if len(cells) != len(head):
                    raise ValueError(f"{path.name}, line {lineno}: {len(cells)} cells, expected "
                                     f"{len(head)} (a y value and {len(x)} heights)")
                y.append(num(lineno, 0, cells[0]))
                z.append([num(lineno, k, c, empty_is_nan=True)
                          for k, c in enumerate(cells) if k > 0])
            return cls(x, y, np.array(z, dtype=float).reshape(len(y), len(x)),
                       wheel_diameter=wheel_diameter)
        if len(head) != 3:
            raise ValueError(f"{path.name}, line {first_line}: not a grid header (an empty or "
                             f"label cell followed by x values in mm) nor a 3-column x,y,z point "
                             f"row; got {len(head)} cells")
        if not all(is_num(c) for c in head):
            rows = rows[1:]   # a header of labels
        pts = []
        for lineno, cells in rows:
            if len(cells) != 3:
                raise ValueError(f"{path.name}, line {lineno}: {len(cells)} cells, expected 3 "
                                 f"(x, y, z in mm)")
            pts.append([num(lineno, k, c, empty_is_nan=(k == 2)) for k, c in enumerate(cells)])
        return cls.from_points(np.array(pts, dtype=float).reshape(-1, 3),
                               wheel_diameter=wheel_diameter)

    def save(self, path) -> None:
        """Write the grid to ``path``: ``.csv`` in the grid layout of :meth:`load`, or ``.npz``.

        Values are written with 17 significant digits, so a round trip is exact.
        """
        path = Path(path)
        suffix = path.suffix.lower()
        if suffix == ".npz":
            np.savez(path, x_mm=self._x_mm, y_mm=self._y_mm, z_mm=self._z_mm)
            return
        if suffix != ".csv":
            raise ValueError(f"path must end in .csv or .npz, got {path.name!r}")
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["y_mm\\x_mm"] + [f"{v:.17g}" for v in self._x_mm])
            for yv, row in zip(self._y_mm, self._z_mm, strict=True):
                w.writerow([f"{yv:.17g}"] + [f"{v:.17g}" for v in row])

    # --- data --------------------------------------------------------------------------
    @property
    def x_mm(self) -> np.ndarray:
        """Grid x values, mm (read-only)."""
        return self._x_mm

    @property
    def y_mm(self) -> np.ndarray:
        """Grid y values, mm (read-only)."""
        return self._y_mm

    @property
    def z_mm(self) -> np.ndarray:
        """Grid heights, mm, shape ``(ny, nx)`` (read-only)."""
        return self._z_mm
