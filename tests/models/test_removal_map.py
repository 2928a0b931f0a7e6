"""Tests for drake_grind.models.removal_map (paper Section 2, Figs. 1 and 8, Eq. 4; Section 5)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drake_grind.models.contact import BowlWheel, contact_sector_area
from drake_grind.models.removal import (
    PAPER_GRINDING_TIME,
    PAPER_PATCH_AREA,
    mean_sliding_speed,
)
from drake_grind.models.removal_map import (
    DEFAULT_CONTACT_BAND,
    DEFAULT_PRESTON_COEFFICIENT,
    DEFAULT_SPIN_RPS,
    PAPER_FEED_SPEED,
    MillingMarks,
    RemovalMap,
    calibrate_preston_coefficient,
    contact_angle_from_depth,
)

WHEEL = BowlWheel()
R1, R2 = WHEEL.inner_radius, WHEEL.outer_radius          # 22.5 mm, 37.5 mm
K_P = DEFAULT_PRESTON_COEFFICIENT
N = DEFAULT_SPIN_RPS
TILT = math.radians(2.0)
AREA_RTOL = 1e-3    # anti-aliased grid area vs contact_sector_area at 1 mm cells (0.03 % seen)


def flat_map(**kw):
    """A 120 x 120 mm flat plate at 1 mm cells; the wheel at its centre is well inside."""
    return RemovalMap((0.0, 0.0, 0.12, 0.12), 1e-3, **kw)


# --- defaults and their derivation ------------------------------------------------------

def test_default_preston_coefficient_reproduces_the_paper_dose():
    """20 passes (672 s) at 16 N over 0.06 m^2 remove the marks' mean height, by construction."""
    mean_depth = (K_P * 16.0 * (mean_sliding_speed(R1, R2, N) + PAPER_FEED_SPEED)
                  * PAPER_GRINDING_TIME / PAPER_PATCH_AREA)
    np.testing.assert_allclose(mean_depth, MillingMarks().mean_height, rtol=1e-12, atol=0)
    np.testing.assert_allclose(K_P, 3.44e-12, rtol=5e-3, atol=0)
    # 3 m of zigzag path per pass (0.06 m^2 at 20 mm spacing), 20 passes in 672 s.
    np.testing.assert_allclose(PAPER_FEED_SPEED, 20 * 3.0 / 672.0, rtol=1e-12, atol=0)
    # 140 rev/s keeps the 75 mm rim under the usual 35 m/s wheel limit.
    assert math.pi * 0.075 * N < 35.0
    k = calibrate_preston_coefficient(50e-6, 16.0, 672.0, 0.06, N, PAPER_FEED_SPEED)
    np.testing.assert_allclose(k / K_P, 50e-6 / MillingMarks().mean_height, rtol=1e-12, atol=0)


# --- milling marks (Fig. 1) ---------------------------------------------------------------

@pytest.mark.parametrize("H, W", [(50e-6, 2e-3), (20e-6, 1e-3), (0.4e-3, 1e-3)])
def test_milling_mark_profile_has_peak_to_valley_H_and_period_W(H, W):
    m = MillingMarks(H=H, W=W, phase=0.3e-3)
    r = m.tool_radius
    np.testing.assert_allclose(r - math.sqrt(r * r - W * W / 4), H, rtol=1e-9, atol=0)
    s = m.phase + np.linspace(-3 * W, 3 * W, 6 * 64 + 1)       # bottoms and cusps on samples
    h = m.profile(s)
    np.testing.assert_allclose(h.max(), H, rtol=1e-12, atol=0)
    np.testing.assert_allclose(h.min(), 0.0, rtol=0, atol=1e-18)
    np.testing.assert_allclose(m.profile(m.phase + W / 2), H, rtol=1e-12, atol=0)
    np.testing.assert_allclose(m.profile(s + W), h, rtol=0, atol=1e-9 * H)
    np.testing.assert_allclose(m.profile(s[:64] + 0.37 * W), m.profile(s[:64] + 1.37 * W),
                               rtol=0, atol=1e-9 * H)
    # Concave groove: narrower near its bottom; circular arc of radius r about the bottom.
    u = np.linspace(-W / 2, W / 2, 101)
    np.testing.assert_allclose((r - m.profile(m.phase + u)) ** 2 + u**2, r * r, rtol=1e-12,
                               atol=0)
    fine = m.profile(m.phase + np.linspace(-W / 2, W / 2, 200001))
    np.testing.assert_allclose(m.mean_height, fine.mean(), rtol=1e-4, atol=0)


def test_mark_direction():
    mx = MillingMarks(direction="x")
    my = MillingMarks(direction="y")
    pts = np.array([0.0, 0.4e-3, 1.0e-3, 1.7e-3])
    np.testing.assert_allclose(mx.height_at(pts, 0.3e-3), mx.profile(0.3e-3), rtol=0, atol=0)
    np.testing.assert_allclose(my.height_at(pts, 0.3e-3), my.profile(pts), rtol=0, atol=0)
    grid = mx.heights(np.array([0.0, 1e-3, 2e-3]), pts)
    assert grid.shape == (4, 3)
    np.testing.assert_allclose(grid, np.repeat(mx.profile(pts)[:, None], 3, axis=1), rtol=0,
                               atol=0)


def test_marks_on_map_residual_is_H():
    res = 0.25e-3
    marks = MillingMarks(phase=res / 2)       # groove bottoms (and cusps) on cell centres
    m = RemovalMap((0.0, 0.0, 0.02, 0.02), res, initial=marks)
    np.testing.assert_allclose(m.residual_mark_height(), marks.H, rtol=1e-12, atol=0)
    np.testing.assert_allclose(m.heights.max(), marks.H, rtol=1e-12, atol=0)
    np.testing.assert_allclose(m.min_height(), 0.0, rtol=0, atol=1e-18)
    # The same marks seen as grooves along y read as nothing with the wrong direction.
    np.testing.assert_allclose(m.residual_mark_height(direction="y"), 0.0, rtol=0, atol=1e-18)


@pytest.mark.parametrize("patch, res, direction", [
    ((0.78, 0.19, 0.02, 0.03), 0.5e-3, "x"),      # the blade patch's origin, 0.5 mm cells
    ((0.0, 0.0, 0.02, 0.02), 0.5e-3, "x"),
    ((0.0123, -0.0071, 0.02, 0.02), 0.25e-3, "x"),
    ((0.0123, -0.0071, 0.02, 0.02), 0.5e-3, "y"),
])
def test_configured_marks_are_measured_at_their_full_height(patch, res, direction):
    """The configured H is what the map holds and measures before grinding.

    Sampled where they were, the default marks (phase 0) miss every cusp on these grids:
    the cell centres sit a quarter pitch from the crests and read 25 um of the 50 um.
    """
    marks = MillingMarks(direction=direction)
    m = RemovalMap(patch, res, initial=marks)
    np.testing.assert_allclose(m.residual_mark_height(), marks.H, rtol=1e-9, atol=0)
    np.testing.assert_allclose(m.heights.max(), marks.H, rtol=1e-9, atol=0)
    np.testing.assert_allclose(m.min_height(), 0.0, rtol=0, atol=1e-15)
    # Only the phase moved, by at most half a cell; the profile is the configured one.
    placed = m.marks
    assert (placed.H, placed.W, placed.direction) == (marks.H, marks.W, marks.direction)
    assert abs(placed.phase - marks.phase) <= res / 2 * (1 + 1e-9)
    # Sampled at cusps and bottoms, the grid's mean height over a pitch (the material the
    # marks hold) is the trapezoid rule of the profile: with 4 cells a pitch
    # (0 + 2 h(W/4) + H) / 4 = 18.74 um, for the profile's 16.65 um (the midpoint rule of
    # the cells a quarter pitch from the cusps held 15.6 um).
    if res == 0.5e-3:
        q = float(marks.profile(marks.W / 4))
        np.testing.assert_allclose(m.heights.mean(), (2 * q + marks.H) / 4, rtol=1e-9, atol=0)
        np.testing.assert_allclose(m.heights.mean(), 18.74e-6, rtol=1e-3, atol=0)


def test_marks_already_on_the_grid_keep_their_phase():
    res = 0.5e-3
    marks = MillingMarks(phase=res / 2)       # cusps at 1.25 mm + 2k mm: on cell centres
    m = RemovalMap((0.0, 0.0, 0.02, 0.02), res, initial=marks)
    assert m.marks == marks
    np.testing.assert_array_equal(m.heights, marks.heights(m.x, m.y))


@pytest.mark.parametrize("res", [0.4e-3, 0.3e-3])
def test_marks_whose_pitch_is_not_an_even_number_of_cells_raise(res):
    # 2 mm at 0.4 mm is 5 cells: the bottoms would fall between cell centres.
    with pytest.raises(ValueError, match=r"pitch W = 2\.0 mm must be an even number of cells"):
        RemovalMap((0.0, 0.0, 0.024, 0.024), res, initial=MillingMarks())


# --- Preston removal on a flat plate --------------------------------------------------------

@pytest.mark.parametrize("force", [4.0, 8.0, 12.0, 16.0])       # the paper's target forces
def test_flat_plate_closed_form_depth_at_known_radius(force):
    """Stationary wheel, full annulus, constant F and V: depth = k_p (F/A) (2 pi n r + v_f) t."""
    m = flat_map(contact_angle=2 * math.pi, contact_band=None)
    tcp = (m.x[60], m.y[60])                  # a cell centre
    vf, dt, steps = 0.05, 0.01, 50
    cp = m.contact_patch(tcp, (1.0, 0.0), TILT)
    for _ in range(steps):
        m.apply(tcp, (1.0, 0.0), force, dt, tilt=TILT, feed_speed=vf)
    r = m.x[90] - tcp[0]                      # 30 mm out, fully under the face
    np.testing.assert_allclose(r, 0.030, rtol=1e-12, atol=0)
    expected = K_P * force / cp.area * (2 * math.pi * N * r + vf) * dt * steps
    np.testing.assert_allclose(m.removal_depth[60, 90], expected, rtol=1e-12, atol=0)
    np.testing.assert_allclose(m.heights[60, 90], -expected, rtol=1e-12, atol=0)
    np.testing.assert_allclose(cp.area, contact_sector_area(R1, R2, 2 * math.pi),
                               rtol=AREA_RTOL, atol=0)
    # Inside the inner rim (the bowl's hollow) and beyond the outer rim nothing is removed.
    assert m.removal_depth[60, 60] == 0.0
    assert m.removal_depth[60, 100] == 0.0


def test_flat_plate_default_band_first_step_is_the_paper_model():
    """On a flat plate the whole sector is in contact: P = F / A of the paper."""
    a = flat_map()
    b = flat_map(contact_band=None)
    tcp = (0.06, 0.06)
    for m in (a, b):
        m.apply(tcp, (0.0, 1.0), 16.0, 0.01, tilt=TILT, feed_speed=PAPER_FEED_SPEED)
    np.testing.assert_allclose(a.removal_depth, b.removal_depth, rtol=1e-12, atol=0)


@pytest.mark.parametrize("angle", [math.pi / 2, math.pi, 2 * math.pi])
def test_removed_volume_is_the_preston_integral(angle):
    """Volume = sum(dh) cell_area = int k_p P v dA dt = k_p F <v> dt over the sector."""
    m = flat_map(contact_angle=angle, contact_band=None)
    f, vf, dt = 16.0, PAPER_FEED_SPEED, 0.02
    vol = m.apply((0.06, 0.06), (1.0, 1.0), f, dt, tilt=TILT, feed_speed=vf)
    np.testing.assert_allclose(vol, m.removal_depth.sum() * m.cell_area, rtol=1e-12, atol=0)
    np.testing.assert_allclose(vol, m.removed_volume, rtol=1e-12, atol=0)
    closed = K_P * f * (mean_sliding_speed(R1, R2, N) + vf) * dt
    np.testing.assert_allclose(vol, closed, rtol=AREA_RTOL, atol=0)


def test_overhanging_wheel_presses_the_patch_with_its_share():
    m = flat_map(contact_angle=2 * math.pi, contact_band=None)
    tcp = (0.0, 0.06)                         # axis on the patch edge: about half inside
    cp = m.contact_patch(tcp, (1.0, 0.0), TILT)
    np.testing.assert_allclose(cp.area / cp.sector_area, 0.5, rtol=0, atol=0.02)
    np.testing.assert_allclose(cp.sector_area, contact_sector_area(R1, R2, 2 * math.pi),
                               rtol=AREA_RTOL, atol=0)
    vol = m.apply(tcp, (1.0, 0.0), 16.0, 0.01, tilt=TILT, feed_speed=0.0)
    v_in = (cp.weights * 2 * math.pi * N * cp.radius).sum() / cp.weights.sum()
    np.testing.assert_allclose(vol, K_P * 16.0 * (cp.area / cp.sector_area) * v_in * 0.01,
                               rtol=1e-12, atol=0)


def test_over_grinding_is_tracked_not_clamped():
    m = flat_map(contact_band=None)
    for _ in range(200):
        m.apply((0.06, 0.06), (1.0, 0.0), 16.0, 0.05, tilt=TILT, feed_speed=0.0)
    np.testing.assert_allclose(m.min_height(), -m.removal_depth.max(), rtol=1e-12, atol=0)
    assert m.overgrind_depth() > 1e-6
    np.testing.assert_allclose(m.heights, -m.removal_depth, rtol=0, atol=0)


def test_wheel_wear_scales_the_coefficient_by_removed_volume():
    wear = 1e8                                # 1/m^3
    m = flat_map(contact_band=None, wear_rate=wear)
    ref = flat_map(contact_band=None)
    args = ((0.06, 0.06), (1.0, 0.0), 16.0, 0.05)
    v1 = m.apply(*args, tilt=TILT, feed_speed=0.0)
    np.testing.assert_allclose(v1, ref.apply(*args, tilt=TILT, feed_speed=0.0), rtol=1e-12,
                               atol=0)
    v2 = m.apply(*args, tilt=TILT, feed_speed=0.0)
    np.testing.assert_allclose(v2, v1 * math.exp(-wear * v1), rtol=1e-12, atol=0)
    np.testing.assert_allclose(m.effective_k_p, K_P * math.exp(-wear * (v1 + v2)), rtol=1e-12,
                               atol=0)


# --- contact sector (Fig. 8) --------------------------------------------------------------

@pytest.mark.parametrize("angle", [0.3, math.pi / 2, math.pi, 1.5 * math.pi, 2 * math.pi])
@pytest.mark.parametrize("tcp, travel", [((0.06, 0.06), (1.0, 0.0)),
                                         ((0.0603, 0.0597), (0.3, -1.0))])
def test_contact_patch_area_is_contact_sector_area(angle, tcp, travel):
    m = flat_map(contact_angle=angle)
    cp = m.contact_patch(tcp, travel, TILT)
    np.testing.assert_allclose(cp.area, contact_sector_area(R1, R2, angle), rtol=AREA_RTOL,
                               atol=0)
    np.testing.assert_allclose(cp.nominal_area, contact_sector_area(R1, R2, angle), rtol=1e-14,
                               atol=0)
    np.testing.assert_allclose(cp.sector_area, cp.area, rtol=1e-14, atol=0)
    assert cp.mask.dtype == bool and cp.weights.min() >= 0.0 and cp.weights.max() <= 1.0
    full = cp.full_weights(m.shape)
    np.testing.assert_allclose(full.sum() * m.cell_area, cp.area, rtol=1e-12, atol=0)


TRAVEL = np.array([1.0, 1.0]) / math.sqrt(2.0)


@pytest.mark.parametrize("azimuth, lowest", [
    (0.0, TRAVEL),                                   # the leading edge
    (math.pi, -TRAVEL),                              # the trailing edge
    (math.pi / 2, np.array([-1.0, 1.0]) / math.sqrt(2.0)),   # travel turned CCW: the left
    (-math.pi / 2, np.array([1.0, -1.0]) / math.sqrt(2.0)),  # and the right
])
def test_sector_lies_on_the_lowest_side(azimuth, lowest):
    m = flat_map(tilt_azimuth=azimuth)
    cp = m.contact_patch((0.06, 0.06), TRAVEL, TILT)
    full = cp.full_weights(m.shape)
    cx = (full.sum(axis=0) * m.x).sum() / full.sum() - 0.06
    cy = (full.sum(axis=1) * m.y).sum() / full.sum() - 0.06
    np.testing.assert_allclose(cp.lowest_dir, lowest, rtol=0, atol=1e-15)
    # Centroid of a quarter-annulus: (2/3) (R2^3 - R1^3)/(R2^2 - R1^2) sin(a)/a, a = pi/4.
    a = math.pi / 4
    dist = 2 / 3 * (R2**3 - R1**3) / (R2**2 - R1**2) * math.sin(a) / a
    np.testing.assert_allclose([cx, cy], dist * lowest, rtol=0, atol=2e-4)
    # The same footprint cuts there: a short stationary dwell removes only on that side.
    m.apply((0.06, 0.06), TRAVEL, 16.0, 0.01, tilt=TILT, feed_speed=0.0)
    rd = m.removal_depth
    side = ((m.x[None, :] - 0.06) * lowest[0] + (m.y[:, None] - 0.06) * lowest[1])
    assert rd[side > 0].sum() > 0.0 and rd[side < -1e-3].sum() == 0.0


def test_contact_angle_from_depth_and_tilt():
    drop = R2 * math.sin(TILT)
    np.testing.assert_allclose(contact_angle_from_depth(drop, TILT, R2), math.pi, rtol=1e-12,
                               atol=0)
    np.testing.assert_allclose(contact_angle_from_depth(drop * (1 - math.cos(0.4)), TILT, R2),
                               0.8, rtol=1e-12, atol=0)
    assert contact_angle_from_depth(2 * drop, TILT, R2) == 2 * math.pi
    assert contact_angle_from_depth(1e-6, 0.0, R2) == 2 * math.pi
    assert contact_angle_from_depth(0.0, TILT, R2) == 0.0
    m = flat_map()
    cp = m.contact_patch((0.06, 0.06), (1.0, 0.0), TILT, depth=drop)
    np.testing.assert_allclose(cp.angle, math.pi, rtol=1e-12, atol=0)
    np.testing.assert_allclose(cp.area, contact_sector_area(R1, R2, math.pi), rtol=AREA_RTOL,
                               atol=0)
    assert m.apply((0.06, 0.06), (1.0, 0.0), 16.0, 0.01, tilt=TILT, feed_speed=0.0,
                   depth=0.0) == 0.0
    assert m.removed_volume == 0.0


def test_wheel_far_outside_the_patch_removes_nothing():
    m = flat_map()
    assert m.contact_patch((5.0, -3.0), (1.0, 0.0), TILT).area == 0.0
    assert m.apply((5.0, -3.0), (1.0, 0.0), 16.0, 0.01, tilt=TILT, feed_speed=0.1) == 0.0
    assert not m.removal_depth.any()
    np.testing.assert_allclose(m.elapsed_time, 0.01, rtol=0, atol=0)


# --- marks shrink under repeated passes ------------------------------------------------------

def _run_passes(m, passes, k_track=0.03, dt=0.02):
    """Passes along +x at y = k_track over the whole 120 mm map; residual over the middle."""
    region = (0.03, 0.02, 0.06, 0.02)
    hist = [m.residual_mark_height(region=region)]
    xs = np.arange(0.0, 0.12, PAPER_FEED_SPEED * dt)
    for _ in range(passes):
        for x in xs:
            m.apply((x, k_track), (1.0, 0.0), 16.0, dt, tilt=TILT, feed_speed=PAPER_FEED_SPEED)
        hist.append(m.residual_mark_height(region=region))
    return np.array(hist)


def test_residual_mark_height_decreases_monotonically_under_constant_force():
    res = 0.5e-3
    marks = MillingMarks(phase=res / 2)
    m = RemovalMap((0.0, 0.0, 0.12, 0.06), res, initial=marks, k_p=10 * K_P)
    hist = _run_passes(m, 5)
    np.testing.assert_allclose(hist[0], marks.H, rtol=1e-12, atol=0)
    assert np.all(np.diff(hist) < 0.0), hist
    assert hist[-1] < 0.2 * hist[0], hist
    assert m.max_step_depth <= DEFAULT_CONTACT_BAND / 2 * (1 + 1e-9)
    # The cusps go first: in the middle the groove bottoms are not yet cut below the nominal
    # surface while every peak has come down by more than half.
    mid = m.heights[np.ix_((m.y > 0.02) & (m.y < 0.04), (m.x > 0.03) & (m.x < 0.09))]
    assert mid.min() >= -1e-12 and mid.max() < 0.5 * marks.H


def test_sub_stepping_makes_removal_independent_of_dt():
    """One 2 s step and twenty 0.1 s steps on marks agree within the contact band."""
    a = RemovalMap((0.0, 0.0, 0.12, 0.12), 0.5e-3, initial=MillingMarks())
    b = a.copy()
    a.apply((0.06, 0.06), (1.0, 0.0), 16.0, 2.0, tilt=TILT, feed_speed=0.0)
    for _ in range(20):
        b.apply((0.06, 0.06), (1.0, 0.0), 16.0, 0.1, tilt=TILT, feed_speed=0.0)
    assert a.removal_depth.max() > 4 * DEFAULT_CONTACT_BAND
    np.testing.assert_allclose(a.heights, b.heights, rtol=0, atol=DEFAULT_CONTACT_BAND)
    np.testing.assert_allclose(a.removed_volume, b.removed_volume, rtol=1e-2, atol=0)


def test_paper_literal_uniform_removal_only_translates_the_marks():
    """contact_band=None (whole sector, P = F/A): every cell at the same radius loses the same."""
    res = 0.5e-3
    m = RemovalMap((0.0, 0.0, 0.12, 0.06), res, initial=MillingMarks(phase=res / 2),
                   k_p=10 * K_P, contact_band=None)
    m.apply((0.06, 0.03), (1.0, 0.0), 16.0, 0.5, tilt=TILT, feed_speed=0.0)
    cp = m.contact_patch((0.06, 0.03), (1.0, 0.0), TILT)
    full_w = cp.full_weights(m.shape)
    j_cusp, j_valley = 60, 62                 # cusp and groove-bottom rows, 1 mm apart
    i = np.flatnonzero((full_w[j_cusp] == 1.0) & (full_w[j_valley] == 1.0))
    assert i.size > 10
    r_c = np.hypot(m.x[i] - 0.06, m.y[j_cusp] - 0.03)
    r_v = np.hypot(m.x[i] - 0.06, m.y[j_valley] - 0.03)
    rd = m.removal_depth
    np.testing.assert_allclose(rd[j_cusp, i] / r_c, rd[j_valley, i] / r_v, rtol=1e-12, atol=0)


# --- read-outs ------------------------------------------------------------------------------

def test_ground_area_and_uniformity_of_a_stationary_annulus():
    """A stationary full annulus, uniform pressure, no feed: the depth grows as 2 pi n r, so
    the ground area is the annulus and the spread of the depth is that of r over it."""
    m = RemovalMap((0.0, 0.0, 0.08, 0.08), 0.25e-3, contact_band=None,
                   contact_angle=2 * math.pi)
    m.apply((0.04, 0.04), (1.0, 0.0), 16.0, 0.5, tilt=TILT, feed_speed=0.0)
    annulus = contact_sector_area(R1, R2, 2 * math.pi)
    np.testing.assert_allclose(m.ground_area(), annulus, rtol=1e-2, atol=0)
    # A cell counts when its depth EXCEEDS the threshold: at 0, the untouched cells do not.
    np.testing.assert_allclose(m.ground_area(threshold=0.0), annulus, rtol=2e-2, atol=0)
    u = m.uniformity()
    np.testing.assert_allclose(u.ground_fraction, annulus / 0.08**2, rtol=1e-2, atol=0)
    # cv of r over the annulus' area: sqrt(E[r^2] - E[r]^2) / E[r] = 0.140 (the grid's
    # partly covered rim cells add a little: 0.146 measured).
    mean_r = 2 / 3 * (R2**3 - R1**3) / (R2**2 - R1**2)
    mean_r2 = (R2**4 - R1**4) / (2 * (R2**2 - R1**2))
    np.testing.assert_allclose(u.cv, math.sqrt(mean_r2 - mean_r**2) / mean_r, rtol=0.06, atol=0)
    # Nothing is ground in a strip left of the annulus, nor with a threshold above the depth.
    assert m.ground_area(region=(0.0, 0.0, 0.002, 0.08)) == 0.0
    assert m.ground_area(threshold=2 * m.removal_depth.max()) == 0.0
    fresh = flat_map()
    assert math.isnan(fresh.uniformity().cv) and fresh.uniformity().ground_fraction == 0.0


def test_height_at_is_exact_on_a_linear_ramp():
    m0 = flat_map()
    X, Y = np.meshgrid(m0.x, m0.y)
    a, bx, by = 3e-5, 2e-4, -7e-4
    m = RemovalMap((0.0, 0.0, 0.12, 0.12), 1e-3, initial=a + bx * X + by * Y)
    rng = np.random.default_rng(0)
    x = rng.uniform(m.x[0], m.x[-1], 25)
    y = rng.uniform(m.y[0], m.y[-1], 25)
    np.testing.assert_allclose(m.height_at(x, y), a + bx * x + by * y, rtol=1e-12, atol=1e-18)
    g = m.gradient_at(x, y)
    assert g.shape == (25, 2)
    np.testing.assert_allclose(g[:, 0], bx, rtol=1e-9, atol=0)
    np.testing.assert_allclose(g[:, 1], by, rtol=1e-9, atol=0)
    # Outside the patch: 0 and no slope.
    np.testing.assert_allclose(m.height_at([-0.01, 0.2], [0.05, 0.05]), 0.0, rtol=0, atol=0)
    np.testing.assert_allclose(m.gradient_at([-0.01], [0.05]), 0.0, rtol=0, atol=0)
    # At cell centres it returns the map itself.
    np.testing.assert_allclose(m.height_at(X, Y), m.heights, rtol=1e-12, atol=1e-18)


def test_snapshot_copy_restore():
    m = flat_map()
    s0 = m.snapshot()
    c = m.copy()
    m.apply((0.06, 0.06), (1.0, 0.0), 16.0, 0.1, tilt=TILT, feed_speed=0.0)
    assert m.removed_volume > 0.0 and c.removed_volume == 0.0
    assert not c.removal_depth.any() and not s0.removal_depth.any()
    s1 = m.snapshot()
    m.apply((0.06, 0.06), (1.0, 0.0), 16.0, 0.1, tilt=TILT, feed_speed=0.0)
    m.restore(s1)
    np.testing.assert_allclose(m.heights, s1.heights, rtol=0, atol=0)
    np.testing.assert_allclose(m.removed_volume, s1.removed_volume, rtol=0, atol=0)


# --- bad inputs -------------------------------------------------------------------------------

def _apply(m, **kw):
    args = dict(tcp_xy=(0.06, 0.06), travel_dir_xy=(1.0, 0.0), normal_force=16.0, dt=0.01,
                tilt=TILT, feed_speed=0.1)
    args.update(kw)
    return m.apply(**args)


@pytest.mark.parametrize("kw, match", [
    (dict(normal_force=-1.0), "normal_force must be >= 0"),
    (dict(normal_force=math.nan), "normal_force is NaN"),
    (dict(dt=0.0), "dt must be > 0"),
    (dict(dt=-0.01), "dt must be > 0"),
    (dict(tcp_xy=(math.nan, 0.0)), "tcp_xy has 1 non-finite"),
    (dict(tcp_xy=(0.0, 0.0, 0.0)), "tcp_xy must be a 2-vector"),
    (dict(travel_dir_xy=(0.0, 0.0)), "travel_dir_xy must be a nonzero"),
    (dict(tilt=-0.01), "tilt must be in"),
    (dict(tilt=1.0), "tilt must be in"),
    (dict(feed_speed=-0.1), "feed_speed must be >= 0"),
    (dict(depth=-1e-4), "depth must be >= 0"),
])
def test_apply_rejects_bad_inputs(kw, match):
    with pytest.raises(ValueError, match=match):
        _apply(flat_map(), **kw)


@pytest.mark.parametrize("make, match", [
    (lambda: RemovalMap((0.0, 0.0, -0.1, 0.1), 1e-3), "patch width must be > 0"),
    (lambda: RemovalMap((0.0, 0.0, 0.1), 1e-3), "patch must be"),
    (lambda: RemovalMap((0.0, 0.0, 0.1, 0.1), 0.0), "resolution must be > 0"),
    (lambda: RemovalMap((0.0, 0.0, 0.1005, 0.1), 1e-3), "patch width must be a whole number"),
    (lambda: RemovalMap((0.0, 0.0, 0.1, 0.1), 1e-3, initial=MillingMarks()),
     "resolution must be <= W/4"),
    (lambda: RemovalMap((0.0, 0.0, 0.1, 0.1), 1e-3, initial=np.zeros((3, 3))),
     "initial must have shape"),
    (lambda: RemovalMap((0.0, 0.0, 0.1, 0.1), 1e-3, k_p=0.0), "k_p must be > 0"),
    (lambda: RemovalMap((0.0, 0.0, 0.1, 0.1), 1e-3, spin_rps=math.nan), "spin_rps is NaN"),
    (lambda: RemovalMap((0.0, 0.0, 0.1, 0.1), 1e-3, contact_angle=7.0), "contact_angle must"),
    (lambda: RemovalMap((0.0, 0.0, 0.1, 0.1), 1e-3, contact_band=0.0), "contact_band must"),
    (lambda: RemovalMap((0.0, 0.0, 0.1, 0.1), 1e-3, wear_rate=-1.0), "wear_rate must be >= 0"),
    (lambda: RemovalMap((0.0, 0.0, 0.1, 0.1), 1e-3, wheel="75 mm"), "wheel must be a BowlWheel"),
    (lambda: MillingMarks(H=2e-3, W=2e-3), "H must be in"),
    (lambda: MillingMarks(W=-1.0), "W must be > 0"),
    (lambda: MillingMarks(direction="z"), "direction must be one of"),
    (lambda: flat_map().height_at([math.nan], [0.0]), "x and y must be finite"),
    (lambda: flat_map().gradient_at([0.0], [math.inf]), "x and y must be finite"),
    (lambda: flat_map().residual_mark_height(), "pitch and direction are required"),
    (lambda: flat_map().ground_area(region=(0.0, 0.0, 0.0, 0.1)), "region must be"),
    (lambda: flat_map().ground_area(threshold=-1.0), "threshold must be >= 0"),
    (lambda: calibrate_preston_coefficient(0.0, 16.0, 672.0, 0.06, N, 0.1), "depth must be > 0"),
])
def test_constructors_and_readouts_reject_bad_inputs(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_the_sector_window_holds_every_cell_the_full_window_weighs(monkeypatch):
    """The contact patch is computed on the box around the sector only; over the wheel's
    whole square window it would weigh the same cells the same (sector area to 1e-13)."""
    # 60 random wheel positions, on and off the map, travel directions, tilts and depths.
    import drake_grind.models.removal_map as rm_mod

    m = RemovalMap((0.0, 0.0, 0.2, 0.15), 0.5e-3)
    rng = np.random.default_rng(11)
    cases = [((rng.uniform(-0.02, 0.22), rng.uniform(-0.02, 0.17)),
              tuple(rng.normal(size=2)), rng.uniform(0.0, 0.3), rng.uniform(0.0, 1e-4))
             for _ in range(60)]
    fast = [m.contact_patch(c, d, tilt=t, depth=z) for c, d, t, z in cases]
    def full_box(c, u, r_lo, r_hi, half, margin):  # the wheel's whole square window
        return c[0] - r_hi, c[0] + r_hi, c[1] - r_hi, c[1] + r_hi

    monkeypatch.setattr(rm_mod, "_sector_box", full_box)
    for a, (c, d, t, z) in zip(fast, cases, strict=True):
        b = m.contact_patch(c, d, tilt=t, depth=z)
        full = np.zeros(m.heights.shape), np.zeros(m.heights.shape)
        full[0][a.rows, a.cols] = a.weights
        full[1][b.rows, b.cols] = b.weights
        np.testing.assert_array_equal(full[0], full[1])
        assert a.area == pytest.approx(b.area, rel=1e-13, abs=0)
        if b.area > 0.0:  # (a sector off the map removes nothing, whatever its grid area)
            np.testing.assert_allclose(a.sector_area, b.sector_area, rtol=1e-13, atol=0)
        assert a.angle == b.angle and a.nominal_area == b.nominal_area
