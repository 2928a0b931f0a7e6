"""models.path_timing: jerk-limited plateaus within the speed, acceleration and jerk limits,
the programmed speed where no limit binds, stops at rest, per-piece caps."""
import math

import numpy as np
import pytest
from pydrake.math import RigidTransform

from drake_grind.models.blending import BlendedPath
from drake_grind.models.path_timing import SpeedProfile, scurve_distance, scurve_time

A, J = 2.0, 50.0  # m/s^2, m/s^3


def _poses(points):
    return [RigidTransform(np.asarray(p, dtype=float)) for p in points]


def _numeric(profile, dt=1e-4):
    """Position, speed, acceleration and jerk of the timed path by finite differences."""
    t = np.arange(profile.start_time - 0.05, profile.end_time + 0.05, dt)
    p = profile.path.position(profile.s(t))
    v = np.diff(p, axis=0) / dt
    a = np.diff(v, axis=0) / dt
    j = np.diff(a, axis=0) / dt
    return t, (np.linalg.norm(x, axis=1) for x in (v, a, j)), v


def test_scurve_closed_forms():
    # dv >= a^2 / j: T = dv / a + a / j; below it the triangle 2 sqrt(dv / j)
    np.testing.assert_allclose(scurve_time(0.1, A, J), 0.1 / A + A / J, rtol=1e-15)
    np.testing.assert_allclose(scurve_time(0.05, A, J), 2 * math.sqrt(0.05 / J), rtol=1e-15)
    np.testing.assert_allclose(scurve_distance(0.02, 0.1, A, J), 0.06 * (0.08 / A + A / J),
                               rtol=1e-15)


def test_straight_path_runs_at_the_programmed_speed_between_its_two_ramps():
    v = 0.09
    prof = SpeedProfile(BlendedPath(_poses([(0, 0, 0), (0.3, 0, 0)]), 0.01), v, A, J, 1.0)
    # each ramp takes T_r = v / a + a / j (v >= a^2 / j here) and covers v T_r / 2
    ramp = v / A + A / J
    np.testing.assert_allclose(prof.end_time, 1.0 + 0.3 / v + ramp, rtol=1e-12)
    np.testing.assert_allclose(prof.plateau, [v], rtol=0)
    assert prof.cap_reason == ["feed"]
    t, (sp, acc, jerk), _ = _numeric(prof)
    np.testing.assert_allclose(sp.max(), v, rtol=1e-9)
    np.testing.assert_allclose(acc.max(), A, rtol=1e-3)          # reached on the ramps
    assert jerk.max() <= J * (1 + 1e-3)
    mid = (t > 1.0 + ramp + 0.01) & (t < prof.end_time - ramp - 0.01)
    np.testing.assert_allclose(prof.speed(t[mid]), v, rtol=1e-12)   # cruise at the feed
    np.testing.assert_allclose(prof.speed(np.array([0.5, 1.0, prof.end_time, 99.0])), 0.0,
                               atol=1e-12)


def test_short_path_peaks_where_its_two_ramps_meet():
    # 2 D(0, w) = L with the triangular S-curve (w < a^2 / j): w = (L sqrt(j) / 2)^(2/3)
    L = 0.002
    prof = SpeedProfile(BlendedPath(_poses([(0, 0, 0), (L, 0, 0)]), 0.0), 0.09, A, J)
    w = (L * math.sqrt(J) / 2) ** (2 / 3)
    np.testing.assert_allclose(prof.plateau, [w], rtol=1e-9)
    np.testing.assert_allclose(prof.end_time, 2 * 2 * math.sqrt(w / J), rtol=1e-9)


@pytest.mark.parametrize("feed", [0.09, 0.13, 0.2])
def test_zigzag_corners_keep_every_limit(feed):
    pts = [(0, 0, 0), (0.1, 0, 0), (0.1, 0.02, 0), (0, 0.02, 0), (0, 0.04, 0), (0.1, 0.04, 0)]
    path = BlendedPath(_poses(pts), 0.01)
    prof = SpeedProfile(path, feed, A, J)
    t, (sp, acc, jerk), vel = _numeric(prof)
    # Velocity continuous (no step larger than the acceleration limit allows), acceleration
    # and jerk within their limits, computed numerically from the path's positions.
    dv = np.linalg.norm(np.diff(vel, axis=0), axis=1)
    assert dv.max() <= A * 1e-4 * (1 + 1e-3)
    assert acc.max() <= A * (1 + 1e-3)
    assert jerk.max() <= J * (1 + 2e-3)
    assert sp.max() <= feed * (1 + 1e-9)
    # The 90-degree blends of 10 mm: peak curvature 212.13 1/m and |p'''| 5.04e4 1/m^2; the
    # speed there is sqrt(a / kappa) = 0.0971 m/s or (j / |p'''|)^(1/3) = 0.0997 m/s.
    blends = [k for k, pc in enumerate(path.pieces) if pc.kind == "blend"]
    v_blend = min(feed, math.sqrt(A / 212.132), (J / 50420.9) ** (1 / 3))
    np.testing.assert_allclose(prof.plateau[blends], v_blend, rtol=1e-4)
    if feed > 0.1:
        assert {prof.cap_reason[k] for k in blends} == {"acceleration"}
    else:                               # 0.09 m/s: no limit binds, the programmed speed
        np.testing.assert_allclose(prof.plateau, feed, rtol=0)


def test_stops_are_at_rest_and_at_the_taught_point():
    pts = [(0, 0, 0), (0.1, 0, 0), (0.1, 0.05, 0), (0.2, 0.05, 0)]
    path = BlendedPath(_poses(pts), 0.01, exact=[2])
    prof = SpeedProfile(path, 0.13, A, J, 0.5)
    t_stop = prof.time_at(path.s_taught[2])
    np.testing.assert_allclose(prof.speed(np.array([t_stop])), 0.0, atol=1e-9)
    np.testing.assert_allclose(path.position(prof.s(np.array([t_stop]))), [pts[2]], atol=1e-9)
    np.testing.assert_allclose(prof.acceleration(np.array([t_stop])), 0.0, atol=1e-6)
    # a reversal stops by itself; a straight-on point stops when asked; a blended corner
    # cannot be a stop
    back = BlendedPath(_poses([(0, 0, 0), (0.1, 0, 0), (0.0, 0, 0)]), 0.01)
    prof = SpeedProfile(back, 0.09, A, J)
    np.testing.assert_allclose(prof.speed(np.array([prof.time_at(0.1)])), 0.0, atol=1e-9)
    on = BlendedPath(_poses([(0, 0, 0), (0.1, 0, 0), (0.2, 0, 0)]), 0.01)
    assert SpeedProfile(on, 0.09, A, J).stop_points == [0, 2]
    prof = SpeedProfile(on, 0.09, A, J, stops=[1])
    assert prof.stop_points == [0, 1, 2]
    np.testing.assert_allclose(prof.speed(np.array([prof.time_at(0.1)])), 0.0, atol=1e-9)
    np.testing.assert_allclose(prof.end_time, 0.2 / 0.09 + 2 * (0.09 / A + A / J), rtol=1e-9)
    with pytest.raises(ValueError, match="taught point 1 is blended"):
        SpeedProfile(path, 0.09, A, J, stops=[1])


def test_a_cap_per_piece_lowers_that_piece_only():
    pts = [(0, 0, 0), (0.1, 0, 0), (0.2, 0.0, 0.001), (0.3, 0, 0)]
    path = BlendedPath(_poses(pts), 0.01)
    caps = np.full(len(path.pieces), np.inf)
    k = 2                                            # the line between the two blends
    assert path.pieces[k].kind == "line"
    caps[k] = 0.05
    prof = SpeedProfile(path, 0.09, A, J, caps=caps)
    np.testing.assert_allclose(prof.plateau[k], 0.05, rtol=0)
    assert prof.cap_reason[k] == "joints"
    # the blends around it hold no transition: they run at the lower neighbour's speed
    np.testing.assert_allclose(prof.plateau[[1, 3]], 0.05, rtol=0)
    np.testing.assert_allclose(prof.plateau[[0, 4]], 0.09, rtol=0)
    with pytest.raises(ValueError, match="caps needs one speed per piece"):
        SpeedProfile(path, 0.09, A, J, caps=[1.0])
    with pytest.raises(ValueError, match="max_jerk must be > 0"):
        SpeedProfile(path, 0.09, A, 0.0)


def test_s_at_times_is_s_at_on_an_array():
    # A corner path with a ramp, a cruise and a blend: the array clock equals the scalar
    # one sample by sample (the sampled nominal pose depends on it), before the start,
    # at the knots and after the end.
    path = BlendedPath(_poses([(0, 0, 0), (0.1, 0, 0), (0.1, 0.1, 0)]), 0.01)
    profile = SpeedProfile(path, 0.05, A, J, start_time=0.5)
    knots = np.array([k[0] for k in profile._knot_list])
    ts = np.concatenate([[0.0, 0.5], np.arange(0, 5000) * 1e-3, knots, [profile.end_time + 1]])
    got = profile.s_at_times(ts)
    np.testing.assert_array_equal(got, [profile.s_at(t) for t in ts])
    assert got[0] == 0.0 and got[-1] == path.length
    # half-way along the cruise of the first straight: s = v (t - t_knot) from its knot
    i = next(k for k, row in enumerate(profile._knot_list) if row[3] == 0.0 and row[2] > 0)
    t0, s0, v = profile._knot_list[i][:3]
    np.testing.assert_allclose(profile.s_at_times([t0 + 0.01]), [s0 + 0.01 * v], rtol=1e-14)
