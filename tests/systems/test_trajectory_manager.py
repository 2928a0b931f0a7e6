"""PathTiming, the trajectory manager's clock along the taught points: constant feed speed,
and the accelerated stops at a job's pass reversals."""
import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from drake_grind.systems.trajectory_manager import PathTiming

V, A, T0 = 0.09, 0.5, 1.0  # m/s, m/s^2, s


def _line(xs):
    return [RigidTransform([x, 0.0, 0.0]) for x in xs]


def _x(timing, ts):
    return np.array([timing.pose(t).translation()[0] for t in ts])


def test_constant_speed_passes_each_point_at_its_arc_length_over_the_speed():
    poses = [RigidTransform([0, 0, 0]), RigidTransform([0.03, 0.04, 0]),
             RigidTransform(RotationMatrix.MakeZRotation(0.4), [0.03, 0.10, 0])]
    timing = PathTiming(poses, V, T0)
    np.testing.assert_allclose(timing.breaks, T0 + np.array([0.0, 0.05, 0.11]) / V,
                               rtol=0, atol=1e-12)
    t = T0 + 0.025 / V  # half-way along the first segment
    np.testing.assert_allclose(timing.pose(t).translation(), [0.015, 0.02, 0], atol=1e-12)
    assert timing.locate(t) == (0, pytest.approx(0.5, abs=1e-12))
    assert timing.progress(t) == pytest.approx(0.025 / 0.11, abs=1e-12)
    # the orientation slerps: half the 0.4 rad turn half-way along the second segment
    t2 = T0 + 0.08 / V
    R = timing.pose(t2).rotation()
    assert R.ToAngleAxis().angle() == pytest.approx(0.2, abs=1e-12)
    # the dwell before and the hold after
    np.testing.assert_allclose(timing.pose(0.0).translation(), [0, 0, 0], atol=0)
    np.testing.assert_allclose(timing.pose(99.0).translation(), [0.03, 0.10, 0], atol=1e-15)


def test_a_stop_ramps_the_speed_to_zero_and_back_at_the_acceleration():
    # Out 0.2 m and back: the TCP stops at point 2 (x = 0.2 m).
    timing = PathTiming(_line([0.0, 0.1, 0.2, 0.1, 0.0]), V, T0, stops=[2], acceleration=A)
    ramp_t, ramp_s = V / A, V * V / (2 * A)  # 0.18 s and 8.1 mm each side
    t_stop = timing.breaks[2]
    # The stop comes v / 2a late (the deceleration ramp is slower than cruising) and the
    # path ends v / a late: the stop's whole extra time.
    assert t_stop == pytest.approx(T0 + 0.2 / V + ramp_t / 2, abs=1e-12)
    assert timing.end_time == pytest.approx(T0 + 0.4 / V + ramp_t, abs=1e-12)
    np.testing.assert_allclose(timing.breaks[[1, 3]],
                               [T0 + 0.1 / V, T0 + 0.3 / V + ramp_t], atol=1e-12)
    dt = 1e-4
    ts = np.arange(T0 + 0.5, timing.end_time - 0.5, dt)
    x = _x(timing, ts)
    v = np.diff(x) / dt
    acc = np.diff(v) / dt
    # The speed is continuous: it never exceeds the feed speed, reaches 0 at the stop and
    # changes at most at the ramp's acceleration (and exactly that on the ramps).
    assert np.abs(v).max() == pytest.approx(V, rel=1e-9)
    assert np.abs(acc).max() == pytest.approx(A, rel=1e-3)
    assert np.abs(np.diff(v)).max() < 1.01 * A * dt
    assert timing.pose(t_stop).translation()[0] == pytest.approx(0.2, abs=1e-15)
    # ramp_t before the stop the TCP is ramp_s short of it, cruising at the feed speed
    assert timing.pose(t_stop - ramp_t).translation()[0] == pytest.approx(0.2 - ramp_s,
                                                                           abs=1e-12)
    k = np.searchsorted(ts, t_stop - ramp_t - 0.01)
    assert v[k] == pytest.approx(V, rel=1e-9)
    # the clock and its inverse
    for t in np.linspace(T0, timing.end_time, 37):
        assert timing.time_at(timing.tau(t)) == pytest.approx(t, abs=1e-9)
    assert timing.progress(t_stop) == pytest.approx(0.5, abs=1e-12)
    assert timing.locate(t_stop - 1e-3)[0] == 1 and timing.locate(t_stop + 1e-3)[0] == 2


def test_without_stops_the_clock_is_the_identity():
    timing = PathTiming(_line([0.0, 0.1, 0.2]), V, T0)
    for t in (0.0, T0, 2.0, 5.0):
        assert timing.tau(t) == t and timing.time_at(t) == t


def test_stops_that_cannot_be_made_are_refused():
    poses = _line([0.0, 0.1, 0.2, 0.1, 0.0])
    with pytest.raises(ValueError, match="turnaround_acceleration must be > 0"):
        PathTiming(poses, V, T0, stops=[2])
    with pytest.raises(ValueError, match="interior taught points"):
        PathTiming(poses, V, T0, stops=[4], acceleration=A)
    # 2 mm between taught points cannot hold two 8.1 mm ramps
    with pytest.raises(ValueError, match="8.1 mm.*raise path.turnaround_acceleration"):
        PathTiming(_line([0.0, 0.002, 0.0]), V, T0, stops=[1], acceleration=A)
