"""Tests of drake_grind.cell.contact_pressure: Drake's hydroelastic pressure under the tilted
bowl wheel (paper Fig. 7b) at the force-balanced penetration, against closed forms and the
elastic-foundation reference of drake_grind.models.pressure_field.

One rig with the coarse mesh (36 k tetrahedra, about 2.5 s to build) serves the module."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drake_grind.cell.contact_pressure import (
    DEFAULT_FOUNDATION_DEPTH,
    DEFAULT_HYDROELASTIC_MODULUS,
    DEFAULT_WHEEL,
    WheelContactRig,
    blade_patch,
    concave_cylinder,
    flat_plane,
    sector_sweep,
)
from drake_grind.models.annulus_mesh import MeshResolution
from drake_grind.models.pressure_field import foundation_pressure_field, rim_contact_angle
from drake_grind.models.removal_map import contact_angle_from_depth

F_N = 16.0
DEG = math.pi / 180
R1, R2 = DEFAULT_WHEEL.inner_radius, DEFAULT_WHEEL.outer_radius
E, H = DEFAULT_HYDROELASTIC_MODULUS, DEFAULT_FOUNDATION_DEPTH


@pytest.fixture(scope="module")
def rig():
    return WheelContactRig([flat_plane(), concave_cylinder(0.2), concave_cylinder(0.5),
                            blade_patch()], mesh="coarse")


@pytest.fixture(scope="module")
def flat(rig):
    return rig.solve("plane", 0.0, F_N)


def test_the_rig_holds_the_coarse_mesh(rig):
    assert len(rig.mesh.tetrahedra) == 36000
    np.testing.assert_allclose(rig.foundation_depth, H, rtol=1e-12)
    assert [w.label for w in rig.workpieces] == ["plane", "R200", "R500", "blade"]


def test_flat_untilted_face_is_in_contact_all_round_and_symmetric(flat):
    """Full annulus in contact, pressure uniform, the load symmetric about both axes."""
    n = 120
    polygon_area = 0.5 * n * math.sin(2 * math.pi / n) * (R2**2 - R1**2)
    np.testing.assert_allclose(flat.contact_area, polygon_area, rtol=1e-9)
    np.testing.assert_allclose(math.degrees(flat.contact_angle()), 360.0, rtol=0, atol=1e-9)
    # (each polygon's load spread evenly over its angular extent: exact for polygons bounded
    # by radial lines; the plane's 2 mm triangles cut them otherwise, 0.07 deg here)
    np.testing.assert_allclose(math.degrees(flat.load_arc(0.9)), 324.0, rtol=0, atol=0.1)
    w = flat.load
    for side in (flat.x, flat.y):
        np.testing.assert_allclose(w[side > 0].sum(), w[side < 0].sum(), rtol=1e-9)
    r_cop, _ = flat.centre_of_pressure()
    np.testing.assert_allclose(r_cop, 0.0, rtol=0, atol=1e-12)
    # p = E delta / H, but within delta = 14 nm of the rim walls (slivers of the polygons
    # next to them), where Drake's distance field takes over; their share of the area is
    # 2 pi (R1 + R2) delta / A = 2e-6. Drake measures the distance to the rim polygon's
    # chords, so the vertices one cell in from a rim vertex are cos(pi / n) closer to it:
    # elsewhere the pressure is uniform within 1 - cos(1.5 deg) = 3.4e-4.
    uniform = np.abs(flat.pressure * polygon_area / F_N - 1) <= 1.01 * (1 - math.cos(math.pi / n))
    assert flat.area[~uniform].sum() < 1e-5 * polygon_area
    np.testing.assert_allclose(flat.penetration, F_N * H / (E * polygon_area), rtol=1e-4)


@pytest.mark.parametrize("label, tilt", [("plane", 0.0), ("plane", 1.0 * DEG),
                                         ("R200", 4 * DEFAULT_WHEEL.min_tilt_angle(0.2)),
                                         ("blade", 1.0 * DEG)])
def test_integrated_pressure_is_the_applied_force(rig, flat, label, tilt):
    """The pressure integrated over the contact surface's polygons (this module's reading of
    ContactResults) equals Drake's own resultant F_Ac_W, whose normal part is F_n."""
    f = flat if tilt == 0.0 else rig.solve(label, tilt, F_N)
    np.testing.assert_allclose(f.normal_force, F_N, rtol=1e-8)
    np.testing.assert_allclose(f.meta["integrated_force_L"], f.meta["drake_force_L"],
                               rtol=1e-9, atol=1e-9 * F_N)
    # The scalar integral of p dA exceeds F_n where the surface's normal turns (by the
    # cosine of its slope at the rim: 0.19 rad on R = 200 mm), and equals it on a plane.
    if label == "plane":
        np.testing.assert_allclose(f.total_load, F_N, rtol=1e-8)
    else:
        assert F_N < f.total_load < F_N / math.cos(1.05 * R2 / rig.workpieces[1].radius)


@pytest.mark.parametrize("label, multiple", [("plane", 1.0), ("plane", 4.0), ("R200", 0.0),
                                             ("R200", 4.0), ("R500", 2.0), ("blade", 2.0)])
def test_penetration_and_load_match_the_foundation_reference(rig, label, multiple):
    """Drake's field against the same law evaluated without a mesh: within the coarse mesh's
    resolution (3 deg cells: the rim polygon sits up to 13 um inside the circle; the default
    mesh's 1 deg cells agree within 0.5 % on the penetration, notebook 10)."""
    s = rig.workpieces[[w.label for w in rig.workpieces].index(label)]
    r = 1.0 if s.is_flat else s.radius
    tilt = multiple * DEFAULT_WHEEL.min_tilt_angle(r)
    f = rig.solve(label, tilt, F_N)
    ref = foundation_pressure_field(s, tilt, F_N, wheel=DEFAULT_WHEEL)
    np.testing.assert_allclose(f.penetration, ref.penetration, rtol=0.05)
    np.testing.assert_allclose(f.load_arc(0.9), ref.load_arc(0.9), rtol=0.05)
    np.testing.assert_allclose(f.centre_of_pressure()[0], ref.centre_of_pressure()[0],
                               rtol=0, atol=0.1e-3)
    np.testing.assert_allclose(f.contact_area, ref.contact_area, rtol=0.05)


@pytest.mark.parametrize("multiple", [0.5, 1.0, 2.0, 4.0])
def test_contact_angle_on_a_plane_is_contact_angle_from_depth(rig, multiple):
    """On a plane the sector's angle from the penetration is the angle of the rim below the
    surface: the field's contact angle matches it within half a coarse cell (1.5 deg)."""
    tilt = multiple * DEFAULT_WHEEL.min_tilt_angle(1.0)
    f = rig.solve("plane", tilt, F_N)
    np.testing.assert_allclose(f.contact_angle(),
                               contact_angle_from_depth(f.penetration, tilt, R2),
                               rtol=0, atol=1.5 * DEG)


def test_contact_angle_on_a_concave_cylinder_needs_the_curvature(rig):
    """On R = 200 mm at 4 theta_min the plane formula over-estimates the angle (by about
    sqrt(1 + 2/4) = 1.22); rim_contact_angle, with the curvature, holds."""
    s = rig.workpieces[1]
    tilt = 4 * DEFAULT_WHEEL.min_tilt_angle(s.radius)
    f = rig.solve("R200", tilt, F_N)
    rim = rim_contact_angle(f.penetration, tilt, R2, *s.second_form[::2])
    np.testing.assert_allclose(f.contact_angle(), rim, rtol=0, atol=1.5 * DEG)
    assert contact_angle_from_depth(f.penetration, tilt, R2) > 1.15 * f.contact_angle()


def test_an_untilted_wheel_in_a_trough_touches_at_both_rims(rig):
    f = rig.solve("R200", 0.0, F_N)
    ang = np.degrees(np.arctan2(f.y, f.x))
    w = f.load
    np.testing.assert_allclose(w[np.abs(ang) < 90].sum(), w[np.abs(ang) > 90].sum(), rtol=1e-6)
    assert f.contact_angle() > math.pi                 # the two crescents, 180 deg apart
    rim = rim_contact_angle(f.penetration, 0.0, R2, *rig.workpieces[1].second_form[::2])
    np.testing.assert_allclose(f.contact_angle(), rim, rtol=0, atol=3.0 * DEG)  # 2 x half a cell
    assert (np.abs(np.abs(ang[f.contact]) - 90.0) > 80.0).all()


def test_sweep_rows_over_tilt_and_radius(rig):
    out = sector_sweep(radii=(0.5, math.inf), tilt_multiples=(1.0,), rig=rig)
    assert [(r["label"], r["tilt_over_min"]) for r in out.rows] == [("R500", 1.0),
                                                                    ("plane", 1.0)]
    np.testing.assert_allclose([r["tilt_deg"] for r in out.rows],
                               [math.degrees(DEFAULT_WHEEL.min_tilt_angle(r)) for r in (0.5, 1.0)],
                               rtol=1e-12)
    plane = out.rows[1]
    # the sector spans the rim's whole width; the load sits in a crescent at the outer rim
    assert plane["area_ratio"] > 10 and plane["peak_ratio"] > 10
    assert plane["inner_radius_mm"] > R2 * 1e3 - 1.0
    np.testing.assert_allclose(plane["angle_deg_rim"], plane["angle_deg_sector"], rtol=1e-12)


def test_bad_input_is_a_clear_error(rig):
    with pytest.raises(ValueError, match=r"normal_force must be > 0 N, got -16\.0 N"):
        rig.solve("plane", 0.0, -16.0)
    with pytest.raises(ValueError, match=r"tilt must be in \[0\.0, 0\.785398\d*\) rad, got 1\.0"):
        rig.solve("plane", 1.0, F_N)
    with pytest.raises(ValueError, match=r"workpiece must be one of \['R200', 'R500', 'blade', "
                                         r"'plane'\], got 'R300'"):
        rig.solve("R300", 0.0, F_N)
    with pytest.raises(ValueError, match=r"radius must be in \(0\.0375, inf\) m, got 0\.03 m"):
        concave_cylinder(0.03)
    with pytest.raises(ValueError, match=r"mesh must be one of \['coarse', 'default', 'fine'\]"):
        WheelContactRig(flat_plane(), mesh="medium")
    with pytest.raises(ValueError, match=r"workpiece labels must be unique"):
        WheelContactRig([flat_plane(), flat_plane()], mesh="coarse")


def test_a_soft_wheel_warns_then_refuses():
    """Beyond the mesh's exact depth the rim band is interpolated (a warning); beyond H/2 the
    foundation is no longer linear (an error)."""
    tiny = MeshResolution(first_cell=1e-4, growth=3.0, n_phi=24)
    rig = WheelContactRig(flat_plane(), modulus=3e4, mesh=tiny)
    np.testing.assert_allclose(rig.mesh.exact_depth, 100e-6, rtol=1e-9)
    with pytest.warns(RuntimeWarning, match=r"reaches \d+ um behind the face, beyond the "
                                            r"mesh's exact depth of 100 um"):
        rig.solve("plane", 0.0, F_N)
    with pytest.raises(ValueError, match=r"modulus 30000\.0 Pa is too soft"):
        rig.solve("plane", 0.0, 100.0)
