"""Tests for drake_grind.models.annulus_mesh: the wheel's ring as tetrahedra, and OBJ patches."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
import pytest

from drake_grind.models.annulus_mesh import (
    MESH_RESOLUTIONS,
    MeshResolution,
    graded_stations,
    graph_patch_obj,
    make_annulus_mesh,
)

R1, R2, H = 0.0225, 0.0375, 2.5e-3
COARSE = MESH_RESOLUTIONS["coarse"]


@pytest.fixture(scope="module")
def mesh():
    return make_annulus_mesh(R1, R2, foundation_depth=H, resolution=COARSE)


def test_graded_stations_grow_geometrically_and_end_at_the_length():
    s = graded_stations(0.5e-3, 25e-6, 3.0)
    np.testing.assert_allclose(s, [0.0, 25e-6, 100e-6, 325e-6, 500e-6], rtol=1e-12, atol=0)
    # A remainder shorter than half the next cell is merged: 0, 1, 3 then 9 would overshoot 3.5.
    np.testing.assert_allclose(graded_stations(3.5, 1.0, 2.0), [0.0, 1.0, 3.5], rtol=0, atol=0)
    np.testing.assert_allclose(graded_stations(1.0, 5.0, 2.0), [0.0, 1.0], rtol=0, atol=0)


def test_mesh_volume_is_the_polygonal_ring(mesh):
    n = COARSE.n_phi
    polygon_area = 0.5 * n * math.sin(2 * math.pi / n) * (R2**2 - R1**2)
    np.testing.assert_allclose(mesh.volume(), polygon_area * 2 * H, rtol=1e-12, atol=0)
    assert mesh.tetrahedron_volumes().min() > 0.0


def test_mesh_conforms_and_its_boundary_is_the_rings_surface(mesh):
    faces = Counter()
    for t in mesh.tetrahedra.tolist():
        for f in ((t[0], t[1], t[2]), (t[0], t[1], t[3]), (t[0], t[2], t[3]),
                  (t[1], t[2], t[3])):
            faces[tuple(sorted(f))] += 1
    assert set(faces.values()) == {1, 2}            # no face shared by three tetrahedra
    nr, nd, nphi = mesh.radii.size - 1, mesh.depths.size - 1, COARSE.n_phi
    boundary = [f for f, c in faces.items() if c == 1]
    # face and back (2 nr nphi cells), inner and outer walls (2 nd nphi), two triangles each
    assert len(boundary) == 2 * 2 * nphi * (nr + nd)
    v = mesh.vertices[np.array(boundary)]
    r = np.hypot(v[..., 0], v[..., 1])
    on = (np.abs(v[..., 2]).max(axis=1) < 1e-15) | (np.abs(v[..., 2] + 2 * H).max(axis=1) < 1e-15)
    on |= (np.abs(r - R1).max(axis=1) < 1e-12) | (np.abs(r - R2).max(axis=1) < 1e-12)
    assert on.all()


def test_foundation_depth_and_exact_depth(mesh):
    np.testing.assert_allclose(mesh.foundation_depth, H, rtol=1e-12, atol=0)
    np.testing.assert_allclose(mesh.thickness, 2 * H, rtol=1e-12, atol=0)
    np.testing.assert_allclose(mesh.exact_depth, 200e-6, rtol=1e-9, atol=0)


def test_the_interpolated_distance_is_exact_near_both_rims(mesh):
    """Drake interpolates the vertex distances linearly in each tetrahedron. With the cells'
    diagonals along the kink d = s at both walls, that interpolant equals the true distance
    min(d, R2 - r, r - R1) everywhere within the exact depth, rim band included."""
    rng = np.random.default_rng(7)
    phi_v = mesh.distance_to_boundary()
    v = mesh.vertices[mesh.tetrahedra]
    depth = -v[..., 2].max(axis=1)                     # shallowest vertex of each tetrahedron
    r = np.hypot(v[..., 0], v[..., 1])
    near = (depth < mesh.exact_depth - 1e-12) & ((r.min(axis=1) > R2 - 1e-3)
                                                  | (r.max(axis=1) < R1 + 1e-3))
    idx = np.flatnonzero(near)
    assert idx.size > 1000
    b = rng.dirichlet(np.ones(4), size=idx.size)
    p = np.einsum("ij,ijk->ik", b, v[idx])
    interpolated = np.einsum("ij,ij->i", b, phi_v[mesh.tetrahedra[idx]])
    rp = np.hypot(p[:, 0], p[:, 1])
    # The walls of the mesh are chords: measure from the chord through the point's cell.
    half_cell = math.pi / COARSE.n_phi
    cell_phi = (np.floor(np.arctan2(p[:, 1], p[:, 0]) / (2 * half_cell)) + 0.5) * 2 * half_cell
    radial = rp * np.cos(np.arctan2(p[:, 1], p[:, 0]) - cell_phi)
    exact = np.minimum.reduce([-p[:, 2], R2 * math.cos(half_cell) - radial,
                               radial - R1 * math.cos(half_cell)])
    # The vertex distances are measured to the circle, the rim polygon's chords are at most
    # R2 (1 - cos(1.5 deg)) = 13 um inside it: compare within that sag.
    np.testing.assert_allclose(interpolated, np.maximum(exact, 0.0), rtol=0,
                               atol=R2 * (1 - math.cos(half_cell)) + 1e-12)
    # Where the point is deeper than it is close to a wall, the wall sets the pressure: the
    # band exists (breaking the outer-half flip of the Kuhn diagonal makes this fail).
    band = exact < -p[:, 2] - 20e-6
    assert band.sum() > 100


def test_vtk_text_round_trips(mesh):
    lines = mesh.to_vtk().splitlines()
    assert lines[0] == "# vtk DataFile Version 3.0" and lines[3] == "DATASET UNSTRUCTURED_GRID"
    n, m = len(mesh.vertices), len(mesh.tetrahedra)
    assert lines[4] == f"POINTS {n} double"
    pts = np.array([[float(x) for x in ln.split()] for ln in lines[5:5 + n]])
    np.testing.assert_array_equal(pts, mesh.vertices)
    assert lines[5 + n] == f"CELLS {m} {5 * m}"
    cells = np.array([[int(x) for x in ln.split()] for ln in lines[6 + n:6 + n + m]])
    np.testing.assert_array_equal(cells[:, 0], 4)
    np.testing.assert_array_equal(cells[:, 1:], mesh.tetrahedra)
    assert lines[6 + n + m] == f"CELL_TYPES {m}" and set(lines[7 + n + m:]) == {"10"}


def test_save_vtk_writes_the_text(mesh, tmp_path):
    p = mesh.save_vtk(tmp_path / "ring.vtk")
    assert p.read_text() == mesh.to_vtk()


def test_drake_accepts_the_mesh_as_a_compliant_volume(mesh):
    from pydrake.common import MemoryFile
    from pydrake.geometry import InMemoryMesh, Mesh

    small = make_annulus_mesh(R1, R2, resolution=MeshResolution(first_cell=1e-3, n_phi=24))
    shape = Mesh(InMemoryMesh(mesh_file=MemoryFile(small.to_vtk(), ".vtk", "ring.vtk")))
    assert shape.extension() == ".vtk"
    # Drake's own volume of the tetrahedra (it refuses non-positive ones when it loads them).
    from pydrake.geometry import VolumeElement, VolumeMesh

    vm = VolumeMesh([VolumeElement(*map(int, t)) for t in small.tetrahedra],
                    [np.asarray(v) for v in small.vertices])
    np.testing.assert_allclose(vm.CalcVolume(), small.volume(), rtol=1e-12, atol=0)
    assert min(vm.CalcTetrahedronVolume(e) for e in range(vm.num_elements())) > 0.0


@pytest.mark.parametrize("kwargs, match", [
    ({"r_inner": 0.03, "r_outer": 0.03}, r"r_outer must be > r_inner = 0\.03 m"),
    ({"r_inner": -0.01, "r_outer": 0.03}, r"r_inner must be > 0 m"),
    ({"foundation_depth": 0.01}, r"foundation_depth must be in \(0\.0005, 0\.0075"),
    ({"foundation_depth": 1e-4}, r"foundation_depth must be in \(0\.0005"),
    ({"resolution": "coarse"}, r"resolution must be a MeshResolution, got str"),
])
def test_bad_mesh_input_is_a_clear_error(kwargs, match):
    args = {"r_inner": R1, "r_outer": R2, **kwargs}
    with pytest.raises(ValueError, match=match):
        make_annulus_mesh(args.pop("r_inner"), args.pop("r_outer"), **args)


@pytest.mark.parametrize("kwargs, match", [
    ({"n_phi": 6}, r"n_phi must be an integer in >= 12, got 6"),
    ({"growth": 0.5}, r"growth must be in \[1\.0, 100\.0\]"),
    ({"first_cell": 0.0}, r"first_cell must be > 0 m"),
])
def test_bad_resolution_is_a_clear_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        MeshResolution(**kwargs)


def test_graph_patch_obj_lies_on_the_surface_and_faces_up():
    def height(x, y):
        return 0.5 * x * x / 0.2 + 0.0 * y

    text = graph_patch_obj(height, 0.05, 0.01, 0.05)
    v = np.array([[float(a) for a in ln.split()[1:]] for ln in text.splitlines()
                  if ln.startswith("v ")])
    f = np.array([[int(a) for a in ln.split()[1:]] for ln in text.splitlines()
                  if ln.startswith("f ")]) - 1
    assert v.shape == (11 * 3, 3) and f.shape == (2 * 10 * 2, 3)
    np.testing.assert_allclose(v[:, 2], height(v[:, 0], v[:, 1]), rtol=0, atol=1e-17)
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    assert (n[:, 2] > 0.0).all()                          # out of the material, toward +z
    # The area of the trough z = x^2 / (2 R): 0.1 m * integral of sqrt(1 + x^2 / R^2), chords
    # slightly shorter than the arcs.
    a, rr = 0.05, 0.2
    arc = rr * (math.asinh(a / rr) + (a / rr) * math.sqrt(1 + (a / rr) ** 2))
    # (a chord of 10 mm turning by 0.05 rad is shorter than its arc by 0.05^2 / 24 = 1e-4)
    np.testing.assert_allclose(0.5 * np.linalg.norm(n, axis=1).sum(), 0.1 * arc, rtol=2e-4)


def test_graph_patch_obj_rejects_bad_spacing():
    with pytest.raises(ValueError, match=r"spacing must be in \(0\.0, 0\.05\] m, got 0\.0"):
        graph_patch_obj(lambda x, y: 0 * x, 0.05, 0.0)
    with pytest.raises(ValueError, match=r"height\(x, y\) has 1 non-finite entries"):
        graph_patch_obj(lambda x, y: np.where((x == 0) & (y == 0), np.nan, 0.0), 0.05, 0.05)
