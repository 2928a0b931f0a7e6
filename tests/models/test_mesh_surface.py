"""A mesh patch as a graph surface: known radii, the blade read back from a file, bad meshes."""

import numpy as np
import pytest

from drake_grind.models.mesh_files import (
    BLADE_MESH_URL,
    blade_patch_mesh,
    grid_mesh,
    load_mesh,
    save_mesh,
)
from drake_grind.models.mesh_surface import MeshPatchSurface
from drake_grind.models.workpiece import (
    BladeSurface,
    Cylinder,
    Plane,
    Sphere,
    zone_map,
    zone_of,
)
from drake_grind.validation import check_model_file

trimesh = pytest.importorskip("trimesh")

R = 0.5  # m, the radius of the test sphere and cylinder
HALF = 0.1  # m, half-size of their patch


def _patch_grid(m, n=9):
    (x0, x1), (y0, y1) = (-m.patch[2] / 2, m.patch[2] / 2), (-m.patch[3] / 2, m.patch[3] / 2)
    return np.meshgrid(np.linspace(x0, x1, n), np.linspace(y0, y1, n))


@pytest.mark.parametrize("concave", [True, False])
def test_sphere_of_known_radius_gives_its_curvature_within_1_percent(concave):
    s = Sphere(R, concave=concave, x_range=(-0.2, 0.2), y_range=(-0.2, 0.2))
    V, F = grid_mesh(s, (-0.2, -0.2, 0.4, 0.4), 0.004)
    m = MeshPatchSurface(V, F, patch_point=[0, 0, 0], patch_normal=[0, 0, 1],
                         patch_size=(2 * HALF, 2 * HALF))
    X, Y = _patch_grid(m)
    k1, k2, _, _ = m.principal_curvatures(X, Y)
    sign = 1.0 if concave else -1.0
    np.testing.assert_allclose(k1, sign / R, rtol=0.01)
    np.testing.assert_allclose(k2, sign / R, rtol=0.01)
    # A noise-free mesh of a smooth surface: the fit passes within a micrometre of every
    # vertex (the chords between them are the mesh's, not the fit's, error).
    assert m.fit_max < 1e-6


@pytest.mark.parametrize("concave", [True, False])
def test_cylinder_of_known_radius_gives_its_curvature_and_axis(concave):
    c = Cylinder(R, axis="x", concave=concave, x_range=(-0.2, 0.2), y_range=(-0.2, 0.2))
    V, F = grid_mesh(c, (-0.2, -0.2, 0.4, 0.4), 0.004)
    m = MeshPatchSurface(V, F, patch_point=[0, 0, 0], patch_normal=[0, 0, 1],
                         patch_size=(2 * HALF, 2 * HALF))
    X, Y = _patch_grid(m)
    k1, k2, d1, d2 = m.principal_curvatures(X, Y)
    curved, flat, d_curved = (k1, k2, d1) if concave else (k2, k1, d2)
    np.testing.assert_allclose(curved, (1.0 if concave else -1.0) / R, rtol=0.01)
    np.testing.assert_allclose(flat, 0.0, atol=0.01 / R)
    # The curved direction runs across the axis (x): |d . x| is 0 there.
    np.testing.assert_allclose(np.abs(d_curved[..., 0]), 0.0, atol=1e-3)


def test_fit_frame_is_the_best_fit_plane_of_a_tilted_plane():
    # A plane tilted 20 deg about x, meshed in a frame where it is not horizontal: the fit
    # frame's z is its normal exactly, the fitted height is 0, and the patch's width runs
    # along the given x direction.
    a = np.radians(20.0)
    X_MP = np.eye(4)
    X_MP[:3, :3] = [[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]]
    X_MP[:3, 3] = [0.1, 0.2, 0.3]
    V, F = grid_mesh(Plane(), (-0.15, -0.15, 0.3, 0.3), 0.005, X_MP=X_MP)
    m = MeshPatchSurface(V, F, patch_point=X_MP[:3, 3], patch_normal=[0, 0.2, 1.0],
                         patch_size=(0.1, 0.1))
    np.testing.assert_allclose(m.X_MP[:3, 2], X_MP[:3, 2], atol=1e-9)
    np.testing.assert_allclose(m.X_MP[:3, 0], [1.0, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(m.height(*_patch_grid(m)), 0.0, atol=1e-9)
    np.testing.assert_allclose(m.to_mesh_frame([0.0, 0.0, 0.0]), X_MP[:3, 3], atol=1e-9)
    assert m.patch == pytest.approx((-0.05, -0.05, 0.1, 0.1))
    assert m.x_range == pytest.approx((-0.05 - 0.0375, 0.05 + 0.0375))


# ---------------------------------------------------------------------------
# The blade, exported as a mesh and read back (the mesh route against the analytic one)
# ---------------------------------------------------------------------------

def _blade_errors(m, blade, n=21):
    """Height (m), normal (deg) and absolute-curvature (relative) errors over the patch."""
    X, Y = _patch_grid(m, n)
    p_M = m.to_mesh_frame(m.point(X, Y))          # the mesh frame is the blade's frame
    x, y = p_M[..., 0], p_M[..., 1]
    dz = np.abs(p_M[..., 2] - blade.height(x, y))
    n_M = m.normal(X, Y) @ m.X_MP[:3, :3].T
    cos = np.clip(np.sum(n_M * blade.normal(x, y), axis=-1), -1.0, 1.0)
    ka, kb = m.max_abs_curvature(X, Y), blade.max_abs_curvature(x, y)
    return dz.max(), np.degrees(np.arccos(cos)).max(), (np.abs(ka - kb) / kb).max()


@pytest.fixture(scope="module")
def blade_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("blade")
    out = {}
    for noise in (0.0, 2e-5):
        V, F, patch = blade_patch_mesh(noise_std=noise)
        path = d / f"blade_{noise:g}.stl"
        save_mesh(path, V, F, units="mm")
        out[noise] = (path, patch)
    return out


@pytest.mark.parametrize("noise, dz_um, n_deg, k_rel", [
    (0.0, 1.0, 0.005, 0.005),      # measured 0.0 um, 0.000 deg, 0.0 %
    (2e-5, 15.0, 0.1, 0.05),       # measured 9.0 um, 0.060 deg, 3.2 % (50 mm knots)
])
def test_blade_read_back_from_an_stl_matches_the_analytic_blade(blade_files, noise, dz_um,
                                                                n_deg, k_rel):
    path, patch = blade_files[noise]
    m = MeshPatchSurface.load(path, units="mm", knot_spacing=0.05, **patch)
    dz, dn, dk = _blade_errors(m, BladeSurface())
    assert dz < dz_um * 1e-6
    assert dn < n_deg
    assert dk < k_rel
    # The residual is the scanner's noise (20 um std): the spline keeps the shape and
    # leaves the noise; the noise-free mesh leaves (almost) nothing.
    np.testing.assert_allclose(m.fit_rms, noise, rtol=0.1, atol=0.2e-6)


def test_blade_mesh_patch_lies_in_the_paper_zone_3(blade_files):
    path, patch = blade_files[2e-5]
    m = MeshPatchSurface.load(path, units="mm", **patch)
    # Over the patch (the margin around it is the wheel's overhang, fitted so that the
    # spline's edges stay off the patch): all Zone 3, like the analytic patch, and its
    # absolute curvature spans the analytic patch's range (0.00042 to 0.00051 1/mm) within
    # the 5 % of the read-back test.
    X, Y = _patch_grid(m, 21)
    k = m.max_abs_curvature(X, Y)
    np.testing.assert_array_equal(zone_of(k), 3)
    p_M = m.to_mesh_frame(m.point(X, Y))
    kb = BladeSurface().max_abs_curvature(p_M[..., 0], p_M[..., 1])
    assert 0.95 * kb.min() < k.min() and k.max() < 1.05 * kb.max()
    # zone_map works on the mesh surface as on any other (the margin included).
    zm = zone_map(m, 40, 50)
    assert sum(zm["area_fraction"].values()) == pytest.approx(1.0)
    assert zm["area_fraction"][3] > 0.9


def test_shipped_example_is_the_blade_patch_mesh_and_small():
    path = check_model_file("mesh", BLADE_MESH_URL, (".stl",))
    assert path.stat().st_size < 1_000_000
    V, F = load_mesh(path, units="mm")
    V0, F0, _ = blade_patch_mesh()
    assert len(F) == len(F0) == 16800
    # The same vertices, every one (an STL stores float32 mm: 1e-4 mm at 900 mm).
    from scipy.spatial import cKDTree

    assert len(V) == len(V0)
    np.testing.assert_allclose(cKDTree(V0).query(V)[0], 0.0, atol=1e-7)
    np.testing.assert_allclose(cKDTree(V).query(V0)[0], 0.0, atol=1e-7)


# ---------------------------------------------------------------------------
# Bad meshes: each named, with the file and the place
# ---------------------------------------------------------------------------

def _plane(spacing=0.005, size=0.3):
    return grid_mesh(Plane(), (-size / 2, -size / 2, size, size), spacing)


PATCH = {"patch_point": [0, 0, 0], "patch_normal": [0, 0, 1], "patch_size": (0.1, 0.1)}


def _write(tmp_path, V, F, name="part.stl", units="m"):
    path = tmp_path / name
    save_mesh(path, V, F, units=units)
    return path


def test_hole_under_the_path_is_named_with_its_place_in_mm(tmp_path):
    V, F = _plane()
    c = V[F].mean(axis=1)
    keep = np.hypot(c[:, 0] - 0.02, c[:, 1] + 0.01) > 0.006
    path = _write(tmp_path, V, F[keep])
    with pytest.raises(ValueError, match=r"part.stl: a hole in the mesh under the path, about "
                       r"1\d mm across, at \((19|20|21)\.\d, -(9|10|11)\.\d, 0\.0\) mm"):
        MeshPatchSurface.load(path, **PATCH)


def test_patch_falling_off_the_mesh_is_named(tmp_path):
    V, F = _plane(size=0.2)
    path = _write(tmp_path, V, F)
    # The patch, 100 mm wide and grown by the wheel's 37.5 mm radius, reaches 87.5 mm from
    # its centre: 20 mm beyond the edge of a 200 mm mesh when centred 30 mm off-centre.
    with pytest.raises(ValueError, match=r"part.stl: the patch falls off the mesh: \d+ % of "
                       r"the patch grown by 37.5 mm"):
        MeshPatchSurface.load(path, **{**PATCH, "patch_point": [0.03, 0, 0]})
    # 10 mm less off-centre, it fits exactly (the boundary belongs to the mesh).
    m = MeshPatchSurface.load(path, **{**PATCH, "patch_point": [0.0125, 0, 0]})
    assert m.x_range == pytest.approx((-0.0875, 0.0875))


def test_patch_point_off_the_surface_and_off_the_mesh(tmp_path):
    V, F = _plane()
    path = _write(tmp_path, V, F)
    with pytest.raises(ValueError, match=r"part.stl: the patch point \(0.0, 0.0, 20.0\) mm is "
                       r"20.0 mm off the mesh surface"):
        MeshPatchSurface.load(path, **{**PATCH, "patch_point": [0, 0, 0.02]})
    with pytest.raises(ValueError, match="part.stl: the patch falls off the mesh: no triangle"):
        MeshPatchSurface.load(path, **{**PATCH, "patch_point": [1.0, 0, 0]})


def test_triangles_too_coarse_for_the_wheel(tmp_path):
    V, F = _plane(spacing=0.03)
    path = _write(tmp_path, V, F)
    with pytest.raises(ValueError, match=r"part.stl: triangles too coarse for the wheel: an "
                       r"edge of 42.4 mm .* <= 0.333 x wheel diameter = 25.0 mm"):
        MeshPatchSurface.load(path, **PATCH)
    # 17.7 mm squares (25 mm diagonals) pass.
    V, F = _plane(spacing=0.025 / np.sqrt(2), size=0.3)
    MeshPatchSurface.load(_write(tmp_path, V, F, "fine.stl"), **PATCH)


def test_inconsistent_and_inside_out_normals(tmp_path):
    V, F = _plane()
    G = F.copy()
    c = V[F].mean(axis=1)
    flip = np.flatnonzero(np.hypot(c[:, 0], c[:, 1]) < 0.01)
    G[flip] = G[flip][:, ::-1]
    path = _write(tmp_path, V, G, "flipped.obj")
    with pytest.raises(ValueError, match=rf"flipped.obj: inconsistent normals: {len(flip)} of "
                       r"\d+ triangles under the patch are wound the other way"):
        MeshPatchSurface.load(path, **PATCH)
    path = _write(tmp_path, V, F[:, ::-1], "inside_out.ply")
    with pytest.raises(ValueError, match="inside_out.ply: the triangles under the patch face "
                       "against workpiece.patch_normal"):
        MeshPatchSurface.load(path, **PATCH)


def test_non_manifold_edge_under_the_patch(tmp_path):
    V, F = _plane()
    c = V[F].mean(axis=1)
    i = int(np.argmin(np.hypot(c[:, 0] - 0.01, c[:, 1])))
    a, b = F[i, 0], F[i, 1]
    fin = np.vstack([V, (V[a] + V[b]) / 2 + [0, 0, 0.01]])
    G = np.vstack([F, [[a, b, len(V)]]])
    path = _write(tmp_path, fin, G, "fin.obj")
    with pytest.raises(ValueError, match=r"fin.obj: non-manifold: 1 edge under the patch "
                       r"shared by more than two triangles, the first at \((7|8|9|10|11|12)\.\d"):
        MeshPatchSurface.load(path, **PATCH)


def test_units_that_the_size_contradicts_get_a_hint(tmp_path):
    V, F = _plane()
    path = _write(tmp_path, V, F, units="mm")           # 300 mm written in mm ...
    with pytest.raises(ValueError, match="the mesh is 300 m across, read in m: it looks like a "
                       "mesh in mm; set workpiece.mesh_units: mm"):
        load_mesh(path, units="m")                       # ... read as m
    V, F = _plane(size=0.005, spacing=0.001)
    path = _write(tmp_path, V, F, "tiny.stl")             # 5 mm written in m ...
    with pytest.raises(ValueError, match="tiny.stl: the mesh is 0.005 mm across, read in mm: "
                       "it looks like a mesh in m; set workpiece.mesh_units: m"):
        load_mesh(path, units="mm")                      # ... read as mm
    V2, F2 = load_mesh(_write(tmp_path, *_plane(), "ok.stl", units="mm"), units="mm")
    np.testing.assert_allclose(np.ptp(V2, axis=0)[:2], 0.3, rtol=1e-6)


def test_files_that_are_not_triangle_meshes(tmp_path):
    cloud = tmp_path / "cloud.ply"
    trimesh.PointCloud(np.random.default_rng(0).random((50, 3))).export(str(cloud))
    with pytest.raises(ValueError, match="cloud.ply: not a triangle mesh"):
        load_mesh(cloud)
    empty = tmp_path / "empty.obj"
    empty.write_text("# nothing here\n")
    with pytest.raises(ValueError, match="empty.obj: the mesh is empty"):
        load_mesh(empty)
    junk = tmp_path / "junk.stl"
    junk.write_bytes(b"\x00\x01garbage")
    with pytest.raises(ValueError, match="junk.stl: "):
        load_mesh(junk)
    with pytest.raises(ValueError, match="part.step: a mesh must be one of .stl, .obj, .ply"):
        load_mesh(tmp_path / "part.step")
    with pytest.raises(ValueError, match="no such mesh file"):
        load_mesh(tmp_path / "missing.stl")


def test_bad_patch_arguments_name_the_argument():
    V, F = _plane()
    with pytest.raises(ValueError, match="patch_normal must be a non-zero vector"):
        MeshPatchSurface(V, F, **{**PATCH, "patch_normal": [0, 0, 0]})
    with pytest.raises(ValueError, match="patch_size width must be > 0 m"):
        MeshPatchSurface(V, F, **{**PATCH, "patch_size": (0.0, 0.1)})
    with pytest.raises(ValueError, match="patch_x_axis .* lies within 10 deg of the patch normal"):
        MeshPatchSurface(V, F, **PATCH, patch_x_axis=[0, 0.05, 1])
    with pytest.raises(ValueError, match=r"mesh: not a triangle mesh or empty: faces of shape "
                       r"\(4, 4\)"):
        MeshPatchSurface(V, np.zeros((4, 4), int), **PATCH)


def test_polygon_patch_is_its_bounding_rectangle_on_the_fitted_plane():
    V, F = _plane()
    tri = np.array([[-0.05, -0.04, 0.0], [0.07, -0.04, 0.0], [-0.05, 0.06, 0.0]])
    m = MeshPatchSurface(V, F, patch_normal=[0, 0, 1], patch_polygon=tri)
    # The plane's fit frame is the mesh frame moved to the rectangle's centre (0.01, 0.01).
    np.testing.assert_allclose(m.X_MP[:3, 3], [0.01, 0.01, 0.0], atol=1e-12)
    np.testing.assert_allclose(m.polygon, tri[:, :2] - 0.01, atol=1e-12)
    assert m.patch == pytest.approx((-0.06, -0.05, 0.12, 0.1))
    with pytest.raises(ValueError, match="give the patch as patch_point and patch_size, or "
                       "as patch_polygon"):
        MeshPatchSurface(V, F, patch_normal=[0, 0, 1], patch_polygon=tri, **{
            k: PATCH[k] for k in ("patch_point", "patch_size")})
    with pytest.raises(ValueError, match="patch_polygon has no area"):
        MeshPatchSurface(V, F, patch_normal=[0, 0, 1],
                         patch_polygon=[[0, 0, 0], [0.1, 0, 0], [0.2, 0, 0]])
