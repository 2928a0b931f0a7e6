"""Tests for drake_grind.models.contact (paper Section 2.2, Eq. 1-3, Figs. 5 and 8)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drake_grind.models.contact import (
    ASSUMED_INNER_DIAMETER,
    PAPER_WHEEL_DIAMETER,
    BowlWheel,
    contact_sector_area,
    gap_and_tilt_curve,
    max_gap,
    min_tilt_angle,
    plot_gap_and_tilt,
    radius_for_tilt_angle,
)

D75 = 0.075


# --- reference values of EQUATIONS.md Section 2.2 ----------------------------------------

@pytest.mark.parametrize("radius, theta_deg", [(0.5, 2.15), (1.0, 1.07)])
def test_min_tilt_reference_values(radius, theta_deg):
    """EQUATIONS.md: about 2.15 deg at R = 500 mm and 1.07 deg at 1000 mm for D = 75 mm."""
    np.testing.assert_allclose(math.degrees(min_tilt_angle(radius, D75)), theta_deg,
                               rtol=0, atol=0.005)


def test_max_gap_hand_value():
    # R = 500 mm, D = 75 mm: 500 - sqrt(248593.75) = 1.40823312052... mm (30-digit decimal)
    np.testing.assert_allclose(max_gap(0.5, D75) * 1e3, 1.4082331205217344, rtol=1e-13, atol=0)


@pytest.mark.parametrize("radius, diameter", [
    (r, d) for d in (0.05, 0.075, 0.1) for r in (0.026, 0.051, 0.2, 0.5, 1.0, 2.0) if r > d / 2])
def test_max_gap_satisfies_pythagoras(radius, diameter):
    h = max_gap(radius, diameter)
    np.testing.assert_allclose((diameter / 2) ** 2 + (radius - h) ** 2, radius**2,
                               rtol=1e-12, atol=0)
    np.testing.assert_allclose(h, radius - math.sqrt(radius**2 - diameter**2 / 4),
                               rtol=1e-9, atol=0)


def test_max_gap_large_radius_no_cancellation():
    # Series h = D^2/(8R) (1 + D^2/(16 R^2) + ...): at R = 1e6 m the naive form loses every digit.
    r = 1e6
    np.testing.assert_allclose(max_gap(r, D75), D75**2 / (8 * r), rtol=1e-12, atol=0)


def test_flat_surface_is_infinite_radius():
    np.testing.assert_allclose(max_gap(math.inf, D75), 0.0, rtol=0, atol=0)
    np.testing.assert_allclose(min_tilt_angle(math.inf, D75), 0.0, rtol=0, atol=0)


def test_min_tilt_matches_half_subtended_angle():
    """2 h_max / D = tan(a/2) with sin(a) = D / (2R), so theta_min = arcsin(D/2R)/2 exactly."""
    r = np.geomspace(0.0376, 5.0, 50)
    np.testing.assert_allclose(min_tilt_angle(r, D75), 0.5 * np.arcsin(D75 / (2 * r)),
                               rtol=1e-12, atol=0)


@pytest.mark.parametrize("radius, rtol", [(2.0, 1e-4), (20.0, 1e-6), (200.0, 1e-8)])
def test_min_tilt_small_angle_limit(radius, rtol):
    # Relative error of D/(4R) is about (D/2R)^2 / 6.
    np.testing.assert_allclose(min_tilt_angle(radius, D75), D75 / (4 * radius), rtol=rtol, atol=0)


def test_min_tilt_decreases_with_radius_and_vectorises():
    r = np.linspace(0.05, 2.0, 200)
    th = min_tilt_angle(r, D75)
    assert isinstance(th, np.ndarray) and th.shape == r.shape
    np.testing.assert_array_less(np.diff(th), 0.0)
    np.testing.assert_allclose(th[[0, 100]], [min_tilt_angle(r[0], D75),
                                              min_tilt_angle(r[100], D75)], rtol=1e-15, atol=0)


def test_scalar_in_float_out():
    assert isinstance(max_gap(0.5), float)
    assert isinstance(min_tilt_angle(0.5), float)


@pytest.mark.parametrize("radius", [0.04, 0.5, 1.7])
def test_radius_for_tilt_round_trip(radius):
    np.testing.assert_allclose(radius_for_tilt_angle(min_tilt_angle(radius, D75), D75), radius,
                               rtol=1e-12, atol=0)


# --- contact sector (Fig. 8) ---------------------------------------------------------------

@pytest.mark.parametrize("r1, r2", [(0.0, 0.0375), (0.0225, 0.0375), (0.01, 0.02)])
def test_full_annulus_area(r1, r2):
    np.testing.assert_allclose(contact_sector_area(r1, r2, 2 * math.pi),
                               math.pi * r2**2 - math.pi * r1**2, rtol=1e-14, atol=0)


def test_default_wheel_face_area():
    # pi (37.5^2 - 22.5^2) mm^2 = 900 pi mm^2 = 28.274 cm^2
    np.testing.assert_allclose(BowlWheel().face_area, 900e-6 * math.pi, rtol=1e-14, atol=0)


@pytest.mark.parametrize("fraction", [0.1, 0.25, 0.5, 1.0])
def test_sector_area_is_fraction_of_annulus(fraction):
    w = BowlWheel()
    np.testing.assert_allclose(w.contact_area(fraction * 2 * math.pi), fraction * w.face_area,
                               rtol=1e-14, atol=0)


def test_sector_area_matches_quadrature():
    r1, r2, th = 0.0225, 0.0375, 1.3
    r = np.linspace(r1, r2, 2001)
    rm = 0.5 * (r[1:] + r[:-1])
    numeric = th * np.sum(rm * np.diff(r))   # midpoint rule of int r dr dtheta (exact for r)
    np.testing.assert_allclose(contact_sector_area(r1, r2, th), numeric, rtol=1e-12, atol=0)


# --- the wheel ----------------------------------------------------------------------------

def test_bowl_wheel_defaults_and_methods():
    w = BowlWheel()
    np.testing.assert_allclose([w.outer_diameter, w.inner_diameter],
                               [PAPER_WHEEL_DIAMETER, ASSUMED_INNER_DIAMETER], rtol=0, atol=0)
    np.testing.assert_allclose([w.outer_radius, w.inner_radius], [0.0375, 0.0225],
                               rtol=1e-15, atol=0)
    np.testing.assert_allclose(w.max_gap(0.5), max_gap(0.5, 0.075), rtol=1e-15, atol=0)
    np.testing.assert_allclose(w.min_tilt_angle(1.0), min_tilt_angle(1.0, 0.075),
                               rtol=1e-15, atol=0)
    np.testing.assert_allclose(w.radius_for_tilt_angle(math.radians(2.0)),
                               0.075 / (2 * math.sin(math.radians(4.0))), rtol=1e-14, atol=0)
    with pytest.raises(AttributeError):
        w.outer_diameter = 0.1  # frozen


# --- Fig. 5 helpers ------------------------------------------------------------------------

def test_gap_and_tilt_curve():
    c = gap_and_tilt_curve(D75, 0.05, 2.0, 40)
    np.testing.assert_allclose(c.radius[[0, -1]], [0.05, 2.0], rtol=1e-15, atol=0)
    np.testing.assert_allclose(c.max_gap, max_gap(c.radius, D75), rtol=1e-15, atol=0)
    np.testing.assert_allclose(c.min_tilt_angle, min_tilt_angle(c.radius, D75),
                               rtol=1e-15, atol=0)


def test_plot_gap_and_tilt_plots_the_curve_in_mm_and_deg():
    from matplotlib.figure import Figure

    fig = plot_gap_and_tilt(D75, 0.05, 2.0, num=50, mark_radii=(0.5,))
    assert isinstance(fig, Figure)
    ax_h, ax_t = fig.axes
    c = gap_and_tilt_curve(D75, 0.05, 2.0, 50)
    x, y = ax_h.lines[0].get_data()
    np.testing.assert_allclose(x, c.radius * 1e3, rtol=1e-15, atol=0)
    np.testing.assert_allclose(y, c.max_gap * 1e3, rtol=1e-15, atol=0)
    np.testing.assert_allclose(ax_t.lines[0].get_ydata(), np.degrees(c.min_tilt_angle),
                               rtol=1e-15, atol=0)


# --- bad inputs ----------------------------------------------------------------------------

@pytest.mark.parametrize("call, match", [
    (lambda: max_gap(0.0375, D75), r"radius must be > wheel_diameter/2 = 0\.0375 m"),
    (lambda: max_gap([0.5, 0.02], D75), r"radius must be > wheel_diameter/2.*flat index 1"),
    (lambda: min_tilt_angle(0.01, D75), r"radius must be > wheel_diameter/2"),
    (lambda: max_gap(float("nan"), D75), r"radius .*NaN"),
    (lambda: max_gap(0.5, 0.0), r"wheel_diameter must be > 0"),
    (lambda: min_tilt_angle(0.5, -0.075), r"wheel_diameter must be > 0"),
    (lambda: contact_sector_area(0.02, 0.02, 1.0), r"r_outer must be > r_inner"),
    (lambda: contact_sector_area(-0.01, 0.02, 1.0), r"r_inner must be >= 0"),
    (lambda: contact_sector_area(0.01, 0.02, 0.0), r"angle must be in \(0, 2 pi\]"),
    (lambda: contact_sector_area(0.01, 0.02, 7.0), r"angle must be in \(0, 2 pi\]"),
    (lambda: radius_for_tilt_angle(math.pi / 4, D75), r"angle must be in \(0, pi/4\)"),
    (lambda: BowlWheel(0.075, 0.075), r"inner_diameter must be in \[0.0, 0.075\)"),
    (lambda: BowlWheel(-0.075, 0.0), r"outer_diameter must be > 0"),
    (lambda: gap_and_tilt_curve(D75, 0.03, 2.0), r"radius_min must be in \(0.0375"),
    (lambda: gap_and_tilt_curve(D75, 0.05, 0.04), r"radius_max must be in \(0.05"),
    (lambda: gap_and_tilt_curve(D75, 0.05, 2.0, 1), r"num must be an integer >= 2"),
])
def test_bad_inputs_name_the_field(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_plot_gap_and_tilt_draws_into_given_figure():
    from matplotlib.figure import Figure

    fig = Figure()
    assert plot_gap_and_tilt(num=10, fig=fig) is fig
    assert len(fig.axes) == 2
    with pytest.raises(ValueError, match=r"fig must be empty"):
        plot_gap_and_tilt(num=10, fig=fig)
