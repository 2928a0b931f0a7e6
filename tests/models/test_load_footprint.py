"""The removal map's optional load footprint (issue 14): the force shared as a pressure field
says instead of uniformly over the sector, and what that changes in one pass."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drake_grind.models.contact import BowlWheel
from drake_grind.models.pressure_field import LocalSurface, foundation_pressure_field, one_pass
from drake_grind.models.removal import preston_removal_rate, sliding_speed
from drake_grind.models.removal_map import LoadFootprint, RemovalMap, contact_angle_from_depth
from drake_grind.models.workpiece import Plane

WHEEL = BowlWheel()
R2 = WHEEL.outer_radius
DEG = math.pi / 180


def _point(x, y):
    return LoadFootprint(np.array([x]), np.array([y]), np.array([1.0]), 0.1, 1e-6)


@pytest.mark.parametrize("travel, expect", [((1.0, 0.0), (0.0302, -0.0052)),
                                            ((0.0, 1.0), (0.0052, 0.0302))])
def test_a_point_footprint_grinds_the_cell_under_it(travel, expect):
    """All the force on the face point x_T = 30.2 mm, y_T = 5.2 mm: it lands 30.2 mm ahead of
    the wheel's axis along the travel (the lowest point leads) and 5.2 mm to its right
    (y_T is minus the left normal), and that cell alone is cut by K_p (F / A_cell) v dt."""
    res, f, dt, vf = 1e-3, 16.0, 0.01, 0.0
    m = RemovalMap((-0.05, -0.05, 0.1, 0.1), res, footprint=_point(0.0302, 0.0052),
                   contact_band=None)
    m.apply((0.0, 0.0), travel, f, dt, tilt=0.0, feed_speed=vf)
    cut = m.removal_depth
    j, i = np.unravel_index(np.argmax(cut), cut.shape)
    np.testing.assert_allclose((m.x[i], m.y[j]), expect, rtol=0, atol=0.5 * res)
    assert np.count_nonzero(cut) == 1
    r = math.hypot(m.x[i], m.y[j])
    v = sliding_speed(r, m.spin_rps, vf)
    depth = preston_removal_rate(m.k_p, f / m.cell_area, v) * dt
    np.testing.assert_allclose(cut[j, i], depth, rtol=1e-12)


def test_the_footprint_is_off_by_default_and_shortens_x_by_cos_tilt():
    assert RemovalMap((0.0, 0.0, 0.1, 0.1)).footprint is None
    m = RemovalMap((-0.05, -0.05, 0.1, 0.1), 1e-3, footprint=_point(0.0375, 0.0))
    cp = m.contact_patch((0.0, 0.0), (1.0, 0.0), 20 * DEG)
    j, i = np.unravel_index(np.argmax(cp.full_weights(m.shape)), m.shape)
    np.testing.assert_allclose(m.x[i], 0.0375 * math.cos(20 * DEG), rtol=0, atol=0.5e-3)
    np.testing.assert_allclose((cp.angle, cp.nominal_area), (0.1, 1e-6), rtol=0)


@pytest.mark.parametrize("kwargs, match", [
    ({"share": [0.5, 0.4]}, r"share must be >= 0 and sum to 1, got sum 0\.9"),
    ({"x": [0.0]}, r"x, y and share must be non-empty and of one length, got 1, 2, 2"),
    ({"angle": 0.0}, r"angle must be in \(0\.0, 6\.28"),
    ({"area": -1.0}, r"area must be > 0 m\^2"),
])
def test_bad_footprint_is_a_clear_error(kwargs, match):
    args = {"x": [0.0, 0.01], "y": [0.0, 0.0], "share": [0.5, 0.5], "angle": 0.2, "area": 1e-6,
            **kwargs}
    with pytest.raises(ValueError, match=match):
        LoadFootprint(**{k: np.asarray(v) if isinstance(v, list) else v
                         for k, v in args.items()})
    with pytest.raises(ValueError, match=r"footprint must be a LoadFootprint or None, got dict"):
        RemovalMap((0.0, 0.0, 0.1, 0.1), footprint={})


def test_one_pass_with_the_hydroelastic_footprint_leaves_strips():
    """At 2 theta_min(1 m) on a plane the crescent is as wide across the travel as the sector
    of contact_angle_from_depth (the chord 2 R2 sin(theta_c / 2) = 13 mm), far narrower than
    the job's 90 deg sector (53 mm): at 20 mm track spacing one pass leaves strips unground.
    With the load at the outer rim the cut is deeper than the sector's (faster there)."""
    tilt = 2 * WHEEL.min_tilt_angle(1.0)
    field = foundation_pressure_field(LocalSurface(Plane()), tilt, 16.0, n_phi=360)
    wide = one_pass(tilt=tilt)
    sector = one_pass(tilt=tilt, depth=field.penetration)
    crescent = one_pass(tilt=tilt, footprint=field.footprint())
    chord = 2 * R2 * math.sin(contact_angle_from_depth(field.penetration, tilt, R2) / 2)
    np.testing.assert_allclose(wide.track_width, 2 * R2 * math.sin(math.pi / 4), atol=1e-3)
    np.testing.assert_allclose(sector.track_width, chord, rtol=0, atol=1e-3)
    np.testing.assert_allclose(crescent.track_width, chord, rtol=0, atol=1e-3)
    assert wide.uniformity.ground_fraction == 1.0
    assert crescent.uniformity.ground_fraction < 0.7 and sector.uniformity.ground_fraction < 0.7
    # Removed volume K_p F <v> t: the load-weighted speed is r_cop / r_sector faster.
    rc = field.centre_of_pressure()[0]
    ratio = crescent.removal_map.removed_volume / sector.removal_map.removed_volume
    assert 1.15 < ratio < rc / 0.0300


def test_a_fields_footprint_keeps_its_load_and_centre():
    """Spread along each element's arc, the shares still sum to 1 and sit where the load is."""
    field = foundation_pressure_field(LocalSurface(Plane()), 2 * DEG, 16.0, n_phi=360)
    fp = field.footprint(spacing=1e-4)
    np.testing.assert_allclose(fp.share.sum(), 1.0, rtol=1e-12)
    rc, ac = field.centre_of_pressure()
    np.testing.assert_allclose((fp.share @ fp.x, fp.share @ fp.y),
                               (rc * math.cos(ac), rc * math.sin(ac)), rtol=0, atol=1e-6)
    gaps = np.diff(np.sort(fp.y[np.abs(fp.x - fp.x.max()) < 0.2e-3]))
    assert gaps.max() < 1e-4 + 1e-9             # no point farther than the spacing from the next
    np.testing.assert_allclose((fp.angle, fp.area), (field.contact_angle(), field.contact_area))
