"""Tests for drake_grind.models.workpiece (graph surfaces, curvature zones of Section 5, Fig. 19b).

Sign convention under test (module docstring): curvature is positive where the surface is
concave seen from the tool (bends toward the outward normal), and ``k1 >= k2`` by value.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from drake_grind.models.height_grid import HeightGridSurface
from drake_grind.models.workpiece import (
    CURVATURE_ZONES_PER_MM,
    BladeSurface,
    Cylinder,
    GraphSurface,
    Plane,
    Sphere,
    plot_zones,
    zone_map,
    zone_of,
)

RNG = np.random.default_rng(20250487)


def _samples(surface: GraphSurface, n: int = 40, margin: float = 0.0):
    """``n`` random points strictly inside the domain (fixed seed)."""
    (x0, x1), (y0, y1) = surface.x_range, surface.y_range
    mx, my = margin * (x1 - x0), margin * (y1 - y0)
    return (RNG.uniform(x0 + mx, x1 - mx, n), RNG.uniform(y0 + my, y1 - my, n))


def _normal_curvature(surface, x, y, d):
    """Normal curvature II(t, t) / I(t, t) along the tangent with parameter part ``d[..., :2]``."""
    fx, fy = surface.gradient(x, y)
    fxx, fxy, fyy = surface.hessian(x, y)
    w = np.sqrt(1 + fx**2 + fy**2)
    du, dv = d[..., 0], d[..., 1]
    second = (fxx * du**2 + 2 * fxy * du * dv + fyy * dv**2) / w
    first = (1 + fx**2) * du**2 + 2 * fx * fy * du * dv + (1 + fy**2) * dv**2
    return second / first


def _check_frame(surface, x, y, d1, d2):
    n = surface.normal(x, y)
    for a, b in ((d1, d1), (d2, d2), (n, n)):
        np.testing.assert_allclose(np.sum(a * b, axis=-1), 1.0, rtol=0, atol=1e-12)
    for a, b in ((d1, d2), (d1, n), (d2, n)):
        np.testing.assert_allclose(np.sum(a * b, axis=-1), 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.cross(d1, d2), n, rtol=0, atol=1e-12)   # right-handed


# --- analytic surfaces ---------------------------------------------------------------------

@pytest.mark.parametrize("slopes", [(0.0, 0.0), (0.3, -0.7)])
def test_plane_has_zero_curvature(slopes):
    p = Plane(*slopes, offset=0.1)
    x, y = _samples(p)
    k1, k2, d1, d2 = p.principal_curvatures(x, y)
    for k in (k1, k2, p.mean_curvature(x, y), p.gaussian_curvature(x, y),
              p.max_abs_curvature(x, y)):
        np.testing.assert_allclose(k, 0.0, rtol=0, atol=1e-15)
    _check_frame(p, x, y, d1, d2)
    np.testing.assert_allclose(p.normal(x, y),
                               np.broadcast_to(np.array([-slopes[0], -slopes[1], 1.0])
                                               / math.hypot(1, *slopes), (x.size, 3)),
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(p.point(x, y)[:, 2], 0.1 + slopes[0] * x + slopes[1] * y,
                               rtol=0, atol=1e-15)


@pytest.mark.parametrize("axis", ["x", "y"])
@pytest.mark.parametrize("concave", [True, False])
def test_cylinder_curvature_and_directions(axis, concave):
    """Concave: k1 = +1/R across the axis, k2 = 0 along it. Convex: k1 = 0 along, k2 = -1/R."""
    r = 0.5
    c = Cylinder(r, axis=axis, concave=concave)
    x, y = _samples(c)
    k1, k2, d1, d2 = c.principal_curvatures(x, y)
    _check_frame(c, x, y, d1, d2)
    e_axis = np.array([1.0, 0.0, 0.0]) if axis == "x" else np.array([0.0, 1.0, 0.0])
    fx, fy = c.gradient(x, y)
    across = (np.stack([np.zeros_like(x), np.ones_like(x), fy], -1) if axis == "x"
              else np.stack([np.ones_like(x), np.zeros_like(x), fx], -1))
    across /= np.linalg.norm(across, axis=-1, keepdims=True)
    d_curved, d_straight = (d1, d2) if concave else (d2, d1)
    k_curved, k_straight = (k1, k2) if concave else (k2, k1)
    np.testing.assert_allclose(k_curved, (1 if concave else -1) / r, rtol=1e-12, atol=0)
    np.testing.assert_allclose(k_straight, 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(d_curved * across, -1)), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.abs(d_straight @ e_axis), 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(c.max_abs_curvature(x, y), 1 / r, rtol=1e-12, atol=0)
    np.testing.assert_allclose(c.gaussian_curvature(x, y), 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(c.mean_curvature(x, y), (0.5 if concave else -0.5) / r,
                               rtol=1e-12, atol=0)
    # d1 orientation documented: x component >= 0.
    assert np.all(d1[:, 0] >= -1e-12)


def test_cylinder_height_is_on_the_circle():
    r = 0.4
    c = Cylinder(r, axis="x", concave=True)
    y = np.linspace(-0.19, 0.19, 9)
    z = c.height(0.05, y)
    np.testing.assert_allclose(y**2 + (r - z) ** 2, r**2, rtol=1e-14, atol=0)   # centre (0, R)
    assert np.all(z >= 0)   # trough above its bottom line: material below, tool inside


@pytest.mark.parametrize("concave", [True, False])
def test_sphere_is_umbilic(concave):
    r = 0.8
    s = Sphere(r, concave=concave)
    x, y = _samples(s)
    k1, k2, d1, d2 = s.principal_curvatures(x, y)
    k = (1 if concave else -1) / r
    np.testing.assert_allclose(k1, k, rtol=1e-12, atol=0)
    np.testing.assert_allclose(k2, k, rtol=1e-12, atol=0)
    np.testing.assert_allclose(s.gaussian_curvature(x, y), 1 / r**2, rtol=1e-12, atol=0)
    np.testing.assert_allclose(s.mean_curvature(x, y), k, rtol=1e-12, atol=0)
    _check_frame(s, x, y, d1, d2)
    # Outward normal of the bowl points to its centre (0, 0, R): material is below.
    if concave:
        p = s.point(x, y)
        to_centre = np.array([0, 0, r]) - p
        np.testing.assert_allclose(s.normal(x, y), to_centre / r, rtol=0, atol=1e-12)


def test_vectorised_shapes_broadcast():
    s = Sphere(1.0)
    x = np.linspace(-0.3, 0.3, 5)[:, None]
    y = np.linspace(-0.2, 0.2, 4)[None, :]
    assert s.height(x, y).shape == (5, 4)
    assert s.point(x, y).shape == (5, 4, 3)
    assert s.normal(x, y).shape == (5, 4, 3)
    k1, k2, d1, d2 = s.principal_curvatures(x, y)
    assert k1.shape == k2.shape == (5, 4) and d1.shape == d2.shape == (5, 4, 3)
    assert s.contains(x, y).all() and not s.contains(0.6, 0.0)
    assert s.principal_curvatures(0.1, 0.2)[2].shape == (3,)


def test_analytic_domain_checks():
    with pytest.raises(ValueError, match=r"y_range must lie inside \(-radius, radius\)"):
        Cylinder(0.1, axis="x", y_range=(-0.1, 0.05))
    with pytest.raises(ValueError, match="every corner must lie inside radius"):
        Sphere(0.1, x_range=(-0.08, 0.08), y_range=(-0.08, 0.08))
    with pytest.raises(ValueError, match="radius must be > 0 m"):
        Sphere(-1.0)
    with pytest.raises(ValueError, match="axis must be one of"):
        Cylinder(1.0, axis="z")
    with pytest.raises(ValueError, match="x_range must have low < high"):
        Plane(x_range=(1.0, 0.0))


# --- the blade -----------------------------------------------------------------------------

def test_blade_derivatives_match_finite_differences():
    b = BladeSurface()
    x, y = _samples(b, n=60, margin=0.01)
    h = 1e-5
    fx, fy = b.gradient(x, y)
    np.testing.assert_allclose(fx, (b.height(x + h, y) - b.height(x - h, y)) / (2 * h),
                               rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(fy, (b.height(x, y + h) - b.height(x, y - h)) / (2 * h),
                               rtol=1e-7, atol=1e-9)
    fxx, fxy, fyy = b.hessian(x, y)
    gxp, gyp = b.gradient(x + h, y)
    gxm, gym = b.gradient(x - h, y)
    hxp, hyp = b.gradient(x, y + h)
    hxm, hym = b.gradient(x, y - h)
    np.testing.assert_allclose(fxx, (gxp - gxm) / (2 * h), rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(fxy, (gyp - gym) / (2 * h), rtol=1e-6, atol=1e-8)   # d(f_y)/dx
    np.testing.assert_allclose(fxy, (hxp - hxm) / (2 * h), rtol=1e-6, atol=1e-8)   # d(f_x)/dy
    np.testing.assert_allclose(fyy, (hyp - hym) / (2 * h), rtol=1e-6, atol=1e-8)


def test_blade_principal_frame_and_normal_curvatures():
    b = BladeSurface()
    x, y = _samples(b, n=60)
    k1, k2, d1, d2 = b.principal_curvatures(x, y)
    _check_frame(b, x, y, d1, d2)
    np.testing.assert_allclose(_normal_curvature(b, x, y, d1), k1, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(_normal_curvature(b, x, y, d2), k2, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(k1 * k2, b.gaussian_curvature(x, y), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(np.maximum(abs(k1), abs(k2)), b.max_abs_curvature(x, y),
                               rtol=1e-12, atol=0)
    assert np.all(k1 >= k2)


def test_blade_fills_the_paper_envelope():
    """1000 x 680 x 470 mm (EQUATIONS.md Section 5): heights span 0.47 m within 3 %."""
    b = BladeSurface()
    assert b.x_range == (0.0, 1.0) and b.y_range == (0.0, 0.68)
    xg, yg = np.meshgrid(np.linspace(0, 1.0, 201), np.linspace(0, 0.68, 137))
    z = b.height(xg, yg)
    np.testing.assert_allclose(z.max() - z.min(), 0.47, rtol=0.03, atol=0)


def test_blade_zone_map_covers_the_three_zones():
    """Each zone holds > 2 % of the area; the extremes stay inside [0.00016, 0.0033] 1/mm.

    Measured with the defaults: 0.00041 to 0.00315 1/mm, fractions about 30 / 36 / 34 %.
    The extremes are checked on a grid that includes the domain's edges and corners.
    """
    b = BladeSurface()
    zm = zone_map(b)
    frac = zm["area_fraction"]
    assert set(frac) == {0, 1, 2, 3, 4}
    np.testing.assert_allclose(sum(frac.values()), 1.0, rtol=1e-12, atol=0)
    for zid in (1, 2, 3):
        assert frac[zid] > 0.02, (zid, frac)
    np.testing.assert_allclose([frac[0], frac[4]], 0.0, rtol=0, atol=0)
    np.testing.assert_allclose([frac[1], frac[2], frac[3]], [0.30, 0.36, 0.34], rtol=0,
                               atol=0.02)
    xg, yg = np.meshgrid(np.linspace(0, 1.0, 201), np.linspace(0, 0.68, 137))
    k_mm = b.max_abs_curvature(xg, yg) * 1e-3
    assert 0.00016 <= k_mm.min() and k_mm.max() <= 0.0033, (k_mm.min(), k_mm.max())
    assert zm["abs_curvature_per_mm"].shape == zm["zone"].shape == zm["x"].shape == (136, 200)
    # Zone 1 is the hub (low x), Zone 3 the tip edge (high x).
    assert np.mean(zm["zone"][:, 0] == 1) > 0.5
    assert np.all(np.isin(zm["zone"][:, -1], (2, 3)))
    # Surface area exceeds the projected 1.0 x 0.68 m^2 (the blade is tilted and curved).
    assert 0.68 < zm["area"] < 0.68 * 1.3


def test_paper_patch_near_tip_edge_in_zones_2_and_3():
    b = BladeSurface()
    x0, y0, w, h = b.paper_patch()
    np.testing.assert_allclose([w, h], [0.2, 0.3], rtol=0, atol=1e-15)
    corners_x = np.array([x0, x0 + w, x0, x0 + w])
    corners_y = np.array([y0, y0, y0 + h, y0 + h])
    assert b.contains(corners_x, corners_y).all()
    assert b.x_range[1] - (x0 + w) <= 0.05   # near the tip edge (x = length)
    xg, yg = np.meshgrid(np.linspace(x0, x0 + w, 41), np.linspace(y0, y0 + h, 61))
    zones = zone_of(b.max_abs_curvature(xg, yg))
    assert np.all(np.isin(zones, (2, 3))), np.unique(zones)


def test_blade_parameter_errors():
    with pytest.raises(ValueError, match=r"twist_hub must be in \(-1.57"):
        BladeSurface(twist_hub=2.0)
    with pytest.raises(ValueError, match="camber_decay must be > 0 m"):
        BladeSurface(camber_decay=0.0)
    with pytest.raises(ValueError, match="paper patch .* does not fit"):
        BladeSurface(length=0.2).paper_patch()


# --- zones ---------------------------------------------------------------------------------

def test_zone_of_boundaries():
    k_mm = np.array([0.0, 0.0001, 0.00016, 0.0003, 0.00058, 0.0008, 0.001, 0.002, 0.0033, 0.004])
    np.testing.assert_array_equal(zone_of(k_mm * 1e3), [0, 0, 3, 3, 2, 2, 1, 1, 1, 4])
    assert CURVATURE_ZONES_PER_MM[1] == (0.001, 0.0033)
    assert zone_of(2.0).shape == ()
    with pytest.raises(ValueError, match="abs_curvature_per_m must be >= 0"):
        zone_of([0.5, -0.1])
    with pytest.raises(ValueError, match="abs_curvature_per_m has 1 non-finite"):
        zone_of([np.nan])


def test_zone_map_of_sphere_is_one_zone():
    zm = zone_map(Sphere(0.5), nx=10, ny=10)   # k = 2 1/m = 0.002 1/mm: Zone 1
    np.testing.assert_allclose(zm["area_fraction"][1], 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(zm["abs_curvature_per_mm"], 0.002, rtol=1e-12, atol=0)
    with pytest.raises(ValueError, match="nx must be an integer"):
        zone_map(Sphere(0.5), nx=1)


def test_plot_zones_builds_figure():
    b = BladeSurface()
    x0, y0, w, h = b.paper_patch()
    path = np.array([[x0, y0], [x0 + w, y0], [x0 + w, y0 + 0.02], [x0, y0 + 0.02]])
    fig = plot_zones(b, nx=60, ny=40, patch=(x0, y0, w, h), path_xy=path)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x (mm)"
    texts = {t.get_text() for t in ax.texts}
    assert {"Zone 1", "Zone 2", "Zone 3"} <= texts
    np.testing.assert_allclose(ax.lines[-1].get_xdata(), path[:, 0] * 1e3, rtol=1e-12, atol=0)
    with pytest.raises(ValueError, match="fig must be empty"):
        plot_zones(b, nx=10, ny=10, fig=fig)
    with pytest.raises(ValueError, match=r"path_xy must have shape \(N, 2\)"):
        plot_zones(b, nx=10, ny=10, path_xy=[1.0, 2.0, 3.0])


# --- height grids --------------------------------------------------------------------------

def _cylinder_grid(step_mm=10.0, r=0.5):
    c = Cylinder(r, axis="x", concave=True, x_range=(-0.15, 0.15), y_range=(-0.2, 0.2))
    x_mm = np.arange(-150.0, 150.0 + 1e-9, step_mm)
    y_mm = np.arange(-200.0, 200.0 + 1e-9, step_mm)
    xg, yg = np.meshgrid(x_mm, y_mm)
    return c, x_mm, y_mm, c.height(xg * 1e-3, yg * 1e-3) * 1e3


def test_height_grid_reproduces_cylinder_curvature():
    """10 mm samples of R = 500 mm: k1 within 0.05 % inside (0.5 % at the edges), k2 ~ 0."""
    c, x_mm, y_mm, z_mm = _cylinder_grid()
    g = HeightGridSurface.from_arrays(x_mm, y_mm, z_mm)
    assert g.x_range == (-0.15, 0.15) and g.y_range == (-0.2, 0.2)
    xg, yg = np.meshgrid(x_mm * 1e-3, y_mm * 1e-3)
    np.testing.assert_allclose(g.height(xg, yg), z_mm * 1e-3, rtol=0, atol=1e-15)
    xi, yi = np.meshgrid(np.linspace(-0.1, 0.1, 11), np.linspace(-0.15, 0.15, 13))
    k1, k2, d1, d2 = g.principal_curvatures(xi, yi)
    np.testing.assert_allclose(k1, 2.0, rtol=5e-4, atol=0)
    np.testing.assert_allclose(k2, 0.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.abs(d2[..., 0]), 1.0, rtol=0, atol=1e-9)   # along the axis
    np.testing.assert_allclose(g.normal(xi, yi), c.normal(xi, yi), rtol=0, atol=1e-6)
    xe, ye = np.meshgrid(np.linspace(-0.15, 0.15, 7), np.linspace(-0.2, 0.2, 9))
    np.testing.assert_allclose(g.max_abs_curvature(xe, ye), 2.0, rtol=5e-3, atol=0)
    np.testing.assert_array_equal(zone_of(g.max_abs_curvature(xi, yi)), 1)


def _grid(nx=6, ny=5, step=10.0):
    x = np.arange(nx) * step
    y = np.arange(ny) * step
    return x, y, np.zeros((ny, nx)) + 0.01 * x[None, :] ** 2


def test_height_grid_rejects_nan_and_names_where():
    x, y, z = _grid()
    z[2, 3] = np.nan
    z[4, 1] = np.inf
    with pytest.raises(ValueError, match=r"z_mm has 2 non-finite values in 2 rows; the first is at "
                                         r"row 2, column 3 \(y = 20 mm, x = 30 mm\): nan"):
        HeightGridSurface.from_arrays(x, y, z)


def test_height_grid_rejects_non_monotonic_axis():
    x, y, z = _grid()
    x[3] = x[2]
    with pytest.raises(ValueError, match=r"x_mm must be strictly increasing; x_mm\[3\] = 20 mm "
                                         r"is not greater than x_mm\[2\] = 20 mm"):
        HeightGridSurface.from_arrays(x, y, z)
    x, y, z = _grid()
    with pytest.raises(ValueError, match=r"y_mm must be strictly increasing.*index 1"):
        HeightGridSurface.from_arrays(x, y[::-1], z)


def test_height_grid_rejects_coarse_spacing():
    x, y, z = _grid(step=30.0)
    with pytest.raises(ValueError, match=r"x_mm spacing 30 mm .* too coarse for the wheel: it "
                                         r"must be <= wheel_diameter/3 = 25 mm"):
        HeightGridSurface.from_arrays(x, y, z)
    # A 0.1 m wheel allows 33.3 mm.
    g = HeightGridSurface.from_arrays(x, y, z, wheel_diameter=0.1)
    assert g.wheel_diameter == 0.1
    with pytest.raises(ValueError, match="wheel_diameter must be > 0 m"):
        HeightGridSurface.from_arrays(x, y, z, wheel_diameter=0.0)


def test_height_grid_rejects_too_few_points_and_wrong_shapes():
    x, y, z = _grid(nx=3)
    with pytest.raises(ValueError, match="x_mm has 3 samples; a cubic spline needs at least 4"):
        HeightGridSurface.from_arrays(x, y, z)
    x, y, z = _grid()
    with pytest.raises(ValueError, match=r"z_mm must have shape \(len\(y_mm\), len\(x_mm\)\) = "
                                         r"\(5, 6\), got \(6, 5\); transpose it"):
        HeightGridSurface.from_arrays(x, y, z.T)
    with pytest.raises(ValueError, match=r"z_mm must have shape .* got \(5, 5\)$"):
        HeightGridSurface.from_arrays(x, y, z[:, :5])
    with pytest.raises(ValueError, match=r"y_mm must be a 1-D array"):
        HeightGridSurface.from_arrays(x, np.atleast_2d(y), z)


def test_csv_round_trip(tmp_path):
    _, x_mm, y_mm, z_mm = _cylinder_grid(step_mm=25.0)
    g = HeightGridSurface.from_arrays(x_mm, y_mm, z_mm)
    path = tmp_path / "blade.csv"
    g.save(path)
    first = path.read_text().splitlines()[0].split(",")
    assert first[0] == "y_mm\\x_mm" and float(first[1]) == x_mm[0]
    g2 = HeightGridSurface.load(path)
    np.testing.assert_array_equal(g2.x_mm, x_mm)
    np.testing.assert_array_equal(g2.y_mm, y_mm)
    np.testing.assert_array_equal(g2.z_mm, z_mm)
    np.testing.assert_allclose(g2.max_abs_curvature(0.01, 0.02), g.max_abs_curvature(0.01, 0.02),
                               rtol=1e-14, atol=0)


def test_csv_hand_written_grid_and_point_list(tmp_path):
    x, y, z = _grid()
    lines = ["# heights of a test part, mm", "," + ",".join(f"{v:g}" for v in x)]
    lines += [f"{yv:g}," + ",".join(f"{v:g}" for v in row) for yv, row in zip(y, z, strict=True)]
    (tmp_path / "grid.csv").write_text("\n".join(lines) + "\n")
    g = HeightGridSurface.load(tmp_path / "grid.csv")
    np.testing.assert_allclose(g.z_mm, z, rtol=0, atol=1e-12)

    xg, yg = np.meshgrid(x, y)
    pts = np.column_stack([xg.ravel(), yg.ravel(), z.ravel()])[RNG.permutation(x.size * y.size)]
    text = "x_mm,y_mm,z_mm\n" + "\n".join(",".join(repr(float(v)) for v in p) for p in pts)
    (tmp_path / "points.csv").write_text(text + "\n")
    gp = HeightGridSurface.load(tmp_path / "points.csv")
    np.testing.assert_array_equal(gp.z_mm, z)

    bad = lines.copy()
    bad[3] = bad[3].split(",", 2)[0] + "," + bad[3].split(",", 2)[1] + ",,1,2,3,4"
    (tmp_path / "gap.csv").write_text("\n".join(bad) + "\n")
    with pytest.raises(ValueError, match=r"row 1, column 1 \(y = 10 mm, x = 10 mm\): nan"):
        HeightGridSurface.load(tmp_path / "gap.csv")
    (tmp_path / "holey.csv").write_text(text.rsplit("\n", 1)[0] + "\n")
    with pytest.raises(ValueError, match="points_mm is not a regular grid: 29 points"):
        HeightGridSurface.load(tmp_path / "holey.csv")
    (tmp_path / "word.csv").write_text(lines[1] + "\n0,1,2,x,4,5,6\n")
    with pytest.raises(ValueError, match=r"word.csv, line 2, column 4: 'x' is not a number"):
        HeightGridSurface.load(tmp_path / "word.csv")


def test_npz_and_npy(tmp_path):
    x, y, z = _grid()
    g = HeightGridSurface.from_arrays(x, y, z)
    g.save(tmp_path / "g.npz")
    np.testing.assert_array_equal(HeightGridSurface.load(tmp_path / "g.npz").z_mm, z)
    table = np.full((y.size + 1, x.size + 1), np.nan)
    table[0, 1:], table[1:, 0], table[1:, 1:] = x, y, z
    np.save(tmp_path / "t.npy", table)
    np.testing.assert_array_equal(HeightGridSurface.load(tmp_path / "t.npy").z_mm, z)
    xg, yg = np.meshgrid(x, y)
    np.save(tmp_path / "p.npy", np.column_stack([xg.ravel(), yg.ravel(), z.ravel()]))
    np.testing.assert_array_equal(HeightGridSurface.load(tmp_path / "p.npy").z_mm, z)
    np.savez(tmp_path / "bad.npz", x_mm=x, z_mm=z)
    with pytest.raises(ValueError, match=r"missing arrays \['y_mm'\]"):
        HeightGridSurface.load(tmp_path / "bad.npz")
    with pytest.raises(ValueError, match=r"path must end in .csv, .npz or .npy"):
        HeightGridSurface.load(tmp_path / "g.txt")
