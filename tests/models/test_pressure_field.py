"""Tests for drake_grind.models.pressure_field: arcs of load, the field's read-outs on
constructed fields with known answers, the elastic-foundation reference, the sector model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drake_grind.models.contact import BowlWheel
from drake_grind.models.pressure_field import (
    LocalSurface,
    PressureField,
    angular_extent,
    comparison_table,
    foundation_pressure_field,
    plot_pressure_annulus,
    rim_contact_angle,
    sector_comparison,
    sector_model,
    smallest_arc,
    touch_height,
    wheel_rotation,
)
from drake_grind.models.removal_map import contact_angle_from_depth
from drake_grind.models.workpiece import BladeSurface, Cylinder, Plane

WHEEL = BowlWheel()
R1, R2 = WHEEL.inner_radius, WHEEL.outer_radius
DEG = math.pi / 180


def _bins(a0, a1, n):
    e = np.linspace(a0, a1, n + 1)
    return e[:-1], e[1:]


# --- arcs ----------------------------------------------------------------------------------

def test_uniform_annulus_holds_90_percent_in_324_deg():
    lo, hi = _bins(0.0, 2 * math.pi, 360)
    np.testing.assert_allclose(smallest_arc(lo, hi, np.ones(360), 0.9), 0.9 * 2 * math.pi,
                               rtol=1e-9, atol=0)
    np.testing.assert_allclose(angular_extent(lo, hi), 2 * math.pi, rtol=0, atol=0)


@pytest.mark.parametrize("centre_deg", [0.0, 90.0, 359.0])
def test_uniform_sector_holds_90_percent_in_0p9_of_its_angle(centre_deg):
    """Wherever the sector lies, also across phi = 0 (where the arc must wrap)."""
    a = 40 * DEG
    c = centre_deg * DEG
    lo, hi = _bins(c - a / 2, c + a / 2, 37)
    np.testing.assert_allclose(smallest_arc(lo, hi, np.ones(37), 0.9), 0.9 * a, rtol=1e-9,
                               atol=0)
    np.testing.assert_allclose(angular_extent(lo, hi), a, rtol=1e-12, atol=0)


@pytest.mark.parametrize("shift_deg", [0.0, -20.0])
def test_triangular_load_holds_90_percent_in_the_densest_part(shift_deg):
    """Load density 2 (a - phi) / a^2 on [0, a]: the shortest arc with a share q is [0, x]
    with x = a (1 - sqrt(1 - q)), 0.6838 a at q = 0.9."""
    a, n = 40 * DEG, 4000
    lo, hi = _bins(0.0, a, n)
    mid = 0.5 * (lo + hi)
    s = shift_deg * DEG
    got = smallest_arc(lo + s, hi + s, (a - mid) * (hi - lo), 0.9)
    np.testing.assert_allclose(got, a * (1 - math.sqrt(0.1)), rtol=1e-6, atol=0)


def test_the_shortest_arc_may_end_at_an_edge_and_start_inside_an_element():
    """Load 1 on [0, 1] rad and 1 on [1, 1.1] rad: 90 % of 2 is all of the dense element and
    0.8 of the sparse one, [0.2, 1.1], 0.9 rad long (starting only at edges gives 1.08)."""
    got = smallest_arc([0.0, 1.0], [1.0, 1.1], [1.0, 1.0], 0.9)
    np.testing.assert_allclose(got, 0.9, rtol=1e-9, atol=0)


def test_two_loads_need_the_arc_between_them():
    lo = np.array([10.0, 110.0]) * DEG
    w = np.array([1.0, 1.0])
    np.testing.assert_allclose(smallest_arc(lo, lo, w, 0.9), 100 * DEG, rtol=1e-9, atol=0)
    # Half of the load sits in one point (given a width of 1e-9 rad).
    np.testing.assert_allclose(smallest_arc(lo, lo, w, 0.5), 0.0, rtol=0, atol=2e-9)
    # Two loads 20 deg apart across phi = 0.
    lo = np.array([350.0, 10.0]) * DEG
    np.testing.assert_allclose(smallest_arc(lo, lo, w, 1.0), 20 * DEG, rtol=0, atol=2e-9)
    np.testing.assert_allclose(angular_extent(lo, lo), 20 * DEG, rtol=1e-12, atol=0)


@pytest.mark.parametrize("args, match", [
    (([0.0], [1.0], [1.0], 0.0), r"fraction must be in \(0\.0, 1\.0\], got 0\.0"),
    (([0.0], [1.0], [1.0], 1.5), r"fraction must be in \(0\.0, 1\.0\], got 1\.5"),
    (([0.0], [1.0], [-1.0], 0.5), r"weights must be >= 0"),
    (([0.0], [1.0], [0.0], 0.5), r"weights must not all be zero"),
    (([0.0], [1.0], [1.0, 2.0], 0.5), r"weights must have one entry per element \(1\)"),
    (([1.0], [0.0], [1.0], 0.5), r"phi_hi - phi_lo must be in \[0, 2 pi\)"),
])
def test_bad_arc_input_is_a_clear_error(args, match):
    with pytest.raises(ValueError, match=match):
        smallest_arc(*args)


# --- fields with known answers -------------------------------------------------------------

def _polar_field(pressure, r_edges, phi_edges, tilt=0.0, penetration=1e-6, label="test"):
    """A field on polar cells with pressure(r, phi) (vectorised)."""
    rc = 0.5 * (r_edges[1:] + r_edges[:-1])
    pc = 0.5 * (phi_edges[1:] + phi_edges[:-1])
    rr, pp = np.meshgrid(rc, pc, indexing="ij")
    area = (0.5 * np.diff(r_edges**2))[:, None] * np.diff(phi_edges)[None, :]
    # The centroid of an annular cell lies at r = (2/3)(r1^3 - r0^3)/(r1^2 - r0^2) sinc(dphi/2).
    r0, r1 = r_edges[:-1, None], r_edges[1:, None]
    dphi = np.diff(phi_edges)[None, :]
    rbar = 2 / 3 * (r1**3 - r0**3) / (r1**2 - r0**2) * np.sinc(dphi / 2 / math.pi)
    p = pressure(rr, pp) * np.ones_like(rr)
    f = float((p * area).sum())
    return PressureField(x=(rbar * np.cos(pp)).ravel(), y=(rbar * np.sin(pp)).ravel(),
                         pressure=p.ravel(), area=area.ravel(),
                         phi_lo=(pp - dphi / 2).ravel(), phi_hi=(pp + dphi / 2).ravel(),
                         force=np.array([0.0, 0.0, f]), penetration=penetration, tilt=tilt,
                         label=label)


def test_uniform_annulus_field():
    f = _polar_field(lambda r, p: 5.0e3 + 0 * r, np.linspace(R1, R2, 11),
                     np.linspace(0, 2 * math.pi, 721))
    np.testing.assert_allclose(f.contact_area, WHEEL.face_area, rtol=1e-12, atol=0)
    np.testing.assert_allclose(f.total_load, 5.0e3 * WHEEL.face_area, rtol=1e-12, atol=0)
    r, _ = f.centre_of_pressure()
    np.testing.assert_allclose(r, 0.0, rtol=0, atol=1e-15)
    np.testing.assert_allclose(f.load_arc(0.9), 0.9 * 2 * math.pi, rtol=1e-9, atol=0)
    np.testing.assert_allclose(f.peak_pressure, f.mean_pressure, rtol=1e-12, atol=0)


def test_uniform_sector_field_matches_the_sector_model():
    """A uniform sector whose angle is that of contact_angle_from_depth for its penetration:
    every row of the comparison agrees with the sector model."""
    tilt, depth = 2 * DEG, 0.3e-3
    th = contact_angle_from_depth(depth, tilt, R2)
    f_n = 16.0
    field = _polar_field(lambda r, p: f_n / WHEEL.contact_area(th) + 0 * r,
                         np.linspace(R1, R2, 31), np.linspace(-th / 2, th / 2, 401),
                         tilt=tilt, penetration=depth)
    s = sector_model(WHEEL, tilt, depth, f_n)
    np.testing.assert_allclose(math.degrees(s.angle), 79.2, rtol=0, atol=0.05)   # doc example
    row = sector_comparison(field, WHEEL, min_tilt=1 * DEG)
    np.testing.assert_allclose(row["tilt_over_min"], 2.0, rtol=1e-12)
    for key in ("area_mm2", "angle_deg", "arc90_deg", "cop_radius_mm", "peak_MPa"):
        np.testing.assert_allclose(row[f"{key}_field"], row[f"{key}_sector"], rtol=1e-6,
                                   atol=1e-9, err_msg=key)
    np.testing.assert_allclose(row["cop_azimuth_deg_field"], 0.0, rtol=0, atol=1e-9)
    assert row["angle_deg_rim"] is None
    table = comparison_table([row])
    assert table.count("\n") == 2 and "| test | 2.00 | 2.0 | 300 |" in table


def test_sector_model_centroid_radius():
    """A full annulus has its centroid at the centre; a narrow sector at
    (2/3) (R2^3 - R1^3) / (R2^2 - R1^2)."""
    s = sector_model(WHEEL, 0.0, 1e-6, 16.0)
    np.testing.assert_allclose(s.angle, 2 * math.pi, rtol=0, atol=0)
    np.testing.assert_allclose(s.cop_radius, 0.0, rtol=0, atol=1e-17)
    np.testing.assert_allclose(s.pressure, 16.0 / WHEEL.face_area, rtol=1e-12, atol=0)
    narrow = sector_model(WHEEL, 10 * DEG, 1e-12, 16.0)
    np.testing.assert_allclose(narrow.cop_radius, 2 / 3 * (R2**3 - R1**3) / (R2**2 - R1**2),
                               rtol=1e-9, atol=0)


# --- the workpiece in L ---------------------------------------------------------------------

def test_local_surface_of_a_cylinder_is_its_trough():
    s = LocalSurface(Cylinder(0.2, axis="y"))
    x = np.linspace(-0.05, 0.05, 11)
    np.testing.assert_allclose(s.height(x, 0.01), 0.2 - np.sqrt(0.04 - x * x), rtol=1e-12,
                               atol=1e-18)
    np.testing.assert_allclose(s.radius, 0.2, rtol=1e-12)
    np.testing.assert_allclose(s.second_form, (5.0, 0.0, 0.0), rtol=1e-12, atol=1e-12)
    assert not s.is_flat and LocalSurface(Plane()).is_flat


def test_local_surface_of_the_blade_round_trips():
    """Surface points near the patch centre, taken to L, lie at the height L reports."""
    b = BladeSurface()
    x0, y0, w, h = b.paper_patch()
    s = LocalSurface(b, at=(x0 + w / 2, y0 + h / 2))
    u, v = np.meshgrid(np.linspace(-0.04, 0.04, 9) + s.at[0], np.linspace(-0.04, 0.04, 9)
                       + s.at[1])
    p_L = (b.point(u, v) - s.p_PL) @ s.R_PL
    np.testing.assert_allclose(s.height(p_L[..., 0], p_L[..., 1]), p_L[..., 2], rtol=0,
                               atol=1e-15)
    np.testing.assert_allclose(s.normal(0.0, 0.0), [0.0, 0.0, 1.0], rtol=0, atol=1e-9)
    # Zone 3 of the paper: |k| in 0.00016 to 0.00058 1/mm.
    assert 0.16 < s.max_abs_curvature < 0.58


def test_touch_height_of_a_tilted_face_on_a_plane():
    """The lowest point is R2 sin(tilt) below the centre: the centre touches at that height."""
    s = LocalSurface(Plane())
    np.testing.assert_allclose(touch_height(s, WHEEL, 3 * DEG), R2 * math.sin(3 * DEG),
                               rtol=1e-12, atol=0)
    r = wheel_rotation(3 * DEG)
    np.testing.assert_allclose(r @ r.T, np.eye(3), rtol=0, atol=1e-15)
    np.testing.assert_allclose(r[:, 0], [math.cos(3 * DEG), 0, -math.sin(3 * DEG)], atol=1e-15)


# --- the foundation reference ---------------------------------------------------------------

E, H = 1.0e9, 2.5e-3


def test_flat_untilted_face_presses_uniformly():
    """delta = F H / (E A), p = F / A over the whole annulus."""
    f = foundation_pressure_field(LocalSurface(Plane()), 0.0, 16.0, modulus=E,
                                  foundation_depth=H, law="winkler", n_phi=360)
    a = WHEEL.face_area
    np.testing.assert_allclose(f.penetration, 16.0 * H / (E * a), rtol=1e-9)
    np.testing.assert_allclose(f.pressure, 16.0 / a, rtol=1e-9)
    np.testing.assert_allclose(f.contact_area, a, rtol=1e-12)
    np.testing.assert_allclose(f.normal_force, 16.0, rtol=1e-9)


@pytest.mark.parametrize("tilt_deg", [1.0, 20.0])
def test_tilted_face_on_a_plane_is_a_crescent(tilt_deg):
    """Winkler foundation on a plane: the contact is the circular segment of depth
    h = delta / sin(tilt) at the outer rim, and F = (k sin / cos^2) 2 sqrt(2 R2) (4/15) h^(5/2)
    (chord half-width sqrt(2 R2 s), s << R2; the pressure is k times the depth along the tool
    axis, delta / cos, on an area / cos), k = E / H. Its rim angle is the plane's
    contact_angle_from_depth."""
    t = tilt_deg * DEG
    f = foundation_pressure_field(LocalSurface(Plane()), t, 16.0, modulus=E,
                                  foundation_depth=H, law="winkler")
    h = f.penetration / math.sin(t)
    force = E / H * math.sin(t) / math.cos(t) ** 2 * 2 * math.sqrt(2 * R2) * 4 / 15 * h**2.5
    np.testing.assert_allclose(force, 16.0, rtol=0.02)          # h / R2 = 2 %: the chord law
    np.testing.assert_allclose(f.contact_angle(), contact_angle_from_depth(f.penetration, t, R2),
                               rtol=0, atol=0.25 * DEG)          # one cell of the grid
    # Segment area (4/3) sqrt(2 R2 h) h on the face, / cos(tilt) on the plane (cells count
    # whole: the segment's chord is resolved to a cell, 3.4 % of the 1.2 mm^2 at 20 deg).
    segment = 4 / 3 * math.sqrt(2 * R2 * h) * h / math.cos(t)
    np.testing.assert_allclose(f.contact_area, segment, rtol=0.05)
    # The peak is at the centre of the outermost cell on phi = 0, 2.5 um inside the rim.
    peak = E / H * (f.penetration - 2.5e-6 * math.sin(t)) / math.cos(t)
    np.testing.assert_allclose(f.peak_pressure, peak, rtol=1e-9)


def test_the_rim_band_softens_the_hydroelastic_law():
    """Drake's law min(d, R2 - r): the same force needs a deeper penetration than Winkler's,
    and the peak moves off the rim."""
    s = LocalSurface(Plane())
    w = foundation_pressure_field(s, 4 * DEG, 16.0, law="winkler")
    d = foundation_pressure_field(s, 4 * DEG, 16.0, law="hydroelastic")
    assert d.penetration > 1.02 * w.penetration
    assert d.peak_pressure < 0.97 * w.peak_pressure
    i = int(np.argmax(d.pressure))
    assert R2 - math.hypot(d.x[i], d.y[i]) > 0.5 * d.penetration


@pytest.mark.parametrize("multiple", [1.0, 4.0])
def test_rim_contact_angle_holds_on_a_concave_cylinder(multiple):
    """The plane's contact_angle_from_depth over-estimates the angle on a concave cylinder by
    about sqrt(1 + 2 / m) at m theta_min; rim_contact_angle, with the curvature, matches the
    foundation field's angle within 2 %."""
    r = 0.2
    s = LocalSurface(Cylinder(r, axis="y", x_range=(-0.19, 0.19), y_range=(-0.2, 0.2)))
    t = multiple * WHEEL.min_tilt_angle(r)
    f = foundation_pressure_field(s, t, 16.0, law="winkler")
    rim = rim_contact_angle(f.penetration, t, R2, *s.second_form[::2])
    np.testing.assert_allclose(f.contact_angle(), rim, rtol=0.01, atol=0.3 * DEG)   # a cell
    plane = contact_angle_from_depth(f.penetration, t, R2)
    np.testing.assert_allclose(plane / rim, math.sqrt(1 + 2 / multiple), rtol=0.06)


def test_untilted_wheel_in_a_trough_touches_both_rims():
    """Tilt 0 in a trough: the rim dips below at both ends of the curved diameter; the
    shortest arc holding both is 180 deg plus one part, as the foundation field says."""
    r = 0.3
    s = LocalSurface(Cylinder(r, axis="y", x_range=(-0.29, 0.29), y_range=(-0.3, 0.3)))
    f = foundation_pressure_field(s, 0.0, 16.0, law="winkler")
    rim = rim_contact_angle(f.penetration, 0.0, R2, *s.second_form[::2])
    # One part: a u (2 - u) = delta with a = R2^2 / (2 R), u = 1 - cos(phi).
    a = R2**2 / (2 * r)
    one = 2 * math.acos(math.sqrt(1 - f.penetration / a))
    np.testing.assert_allclose(rim, math.pi + one, rtol=1e-9)
    np.testing.assert_allclose(f.contact_angle(), rim, rtol=0, atol=0.5 * DEG)   # 2 parts


def test_rim_contact_angle_is_the_plane_formula_without_curvature():
    for depth, tilt in [(1e-5, 1 * DEG), (3e-4, 2 * DEG), (1e-3, 0.5 * DEG)]:
        np.testing.assert_allclose(rim_contact_angle(depth, tilt, R2),
                                   contact_angle_from_depth(depth, tilt, R2), rtol=1e-12)
    assert rim_contact_angle(0.0, 1 * DEG, R2) == 0.0


@pytest.mark.parametrize("kwargs, match", [
    ({"normal_force": -16.0}, r"normal_force must be > 0 N, got -16\.0 N"),
    ({"tilt": 0.8}, r"tilt must be in \[0\.0, 0\.785398\d*\) rad, got 0\.8 rad"),
    ({"tilt": -0.01}, r"tilt must be in \[0\.0, 0\.785398\d*\) rad"),
    ({"modulus": 1.0}, r"needs a penetration beyond H/2 = 0\.00125 m: modulus 1\.0 Pa is too soft"),
    ({"law": "hertz"}, r"law must be one of \['hydroelastic', 'winkler'\], got 'hertz'"),
])
def test_bad_foundation_input_is_a_clear_error(kwargs, match):
    args = {"tilt": 1 * DEG, "normal_force": 16.0, **kwargs}
    with pytest.raises(ValueError, match=match):
        foundation_pressure_field(LocalSurface(Plane()), args.pop("tilt"),
                                  args.pop("normal_force"), **args)


def test_local_surface_rejects_a_point_off_the_domain():
    with pytest.raises(ValueError, match=r"at = \(5\.0, 0\.0\) m is outside the surface"):
        LocalSurface(Cylinder(0.2, axis="y"), at=(5.0, 0.0))


def test_plot_draws_the_face_and_the_unrolled_contact():
    f = foundation_pressure_field(LocalSurface(Plane()), 2 * DEG, 16.0, n_phi=360)
    fig = plot_pressure_annulus(f, WHEEL)
    face, unrolled, bar = fig.axes
    assert "pressure (MPa)" in bar.get_ylabel()
    assert face.get_xlim()[1] > R2 * 1e3 and "plane: tilt 2.00 deg" in fig._suptitle.get_text()
    with pytest.raises(ValueError, match="fig must be empty"):
        plot_pressure_annulus(f, WHEEL, fig=fig)
