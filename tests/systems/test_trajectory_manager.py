"""PathTiming, the trajectory manager's clock along the taught points: the blended path at
its speed profile, the dwell before and the hold after, where each taught point is passed,
the pass reversals at rest."""
import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from drake_grind.systems.trajectory_manager import PathTiming, SampledNominal, TrajectoryManager

V, A, J, T0 = 0.09, 2.0, 50.0, 1.0  # m/s, m/s^2, m/s^3, s
RAMP = V / A + A / J  # one S-curve ramp from rest to V, s (V >= A^2 / J)


def _line(xs):
    return [RigidTransform([x, 0.0, 0.0]) for x in xs]


def test_straight_path_passes_each_point_at_its_arc_length_over_the_speed():
    R = RotationMatrix.MakeZRotation
    poses = [RigidTransform([0, 0, 0]), RigidTransform([0.1, 0, 0]),
             RigidTransform(R(0.4), [0.25, 0, 0])]
    timing = PathTiming(poses, V, T0, zone=0.01, max_acceleration=A, max_jerk=J)
    # The ramp out of rest covers V RAMP / 2 in RAMP: a point at s after it is passed at
    # T0 + RAMP + (s - V RAMP / 2) / V = T0 + s / V + RAMP / 2.
    np.testing.assert_allclose(timing.breaks, [T0, T0 + 0.1 / V + RAMP / 2,
                                               T0 + 0.25 / V + RAMP], rtol=0, atol=1e-9)
    assert timing.end_time == pytest.approx(T0 + 0.25 / V + RAMP, abs=1e-9)
    t = T0 + 0.05 / V + RAMP / 2  # half-way along the first segment
    np.testing.assert_allclose(timing.pose(t).translation(), [0.05, 0, 0], atol=1e-9)
    i, frac = timing.locate(t)
    assert i == 0 and frac == pytest.approx(0.5, abs=1e-8)
    assert timing.progress(t) == pytest.approx(0.05 / 0.25, abs=1e-8)
    # the orientation slerps: half the 0.4 rad turn half-way along the second segment
    t2 = T0 + 0.175 / V + RAMP / 2
    assert timing.pose(t2).rotation().ToAngleAxis().angle() == pytest.approx(0.2, abs=1e-8)
    # the dwell before and the hold after
    np.testing.assert_allclose(timing.pose(0.0).translation(), [0, 0, 0], atol=0)
    np.testing.assert_allclose(timing.pose(99.0).translation(), [0.25, 0, 0], atol=1e-15)
    # the array clocks agree with the scalar ones
    ts = np.linspace(0.0, timing.end_time + 1, 101)
    np.testing.assert_allclose(timing.progress_at(ts), [timing.progress(x) for x in ts],
                               atol=1e-12)
    np.testing.assert_array_equal(timing.index_at(ts), [timing.locate(x)[0] for x in ts])


def test_a_corner_is_passed_at_the_middle_of_its_blend():
    poses = [RigidTransform([0, 0, 0]), RigidTransform([0.1, 0, 0]),
             RigidTransform([0.1, 0.1, 0])]
    timing = PathTiming(poses, V, T0, zone=0.01, max_acceleration=A, max_jerk=J)
    p = timing.pose(timing.breaks[1]).translation()
    # 0.375 d sin 45 deg from the corner, on the bisector
    np.testing.assert_allclose(np.linalg.norm(p - [0.1, 0, 0]),
                               0.375 * 0.01 * math.sin(math.pi / 4), rtol=1e-6)
    np.testing.assert_allclose(p[0] - 0.1, -p[1], atol=1e-9)
    assert timing.locate(timing.breaks[1] - 1e-3)[0] == 0
    assert timing.locate(timing.breaks[1] + 1e-3)[0] == 1


def test_a_pass_reversal_is_at_rest():
    # Out 0.2 m and back: the TCP stops at point 2 (x = 0.2 m) and at no other.
    timing = PathTiming(_line([0.0, 0.1, 0.2, 0.1, 0.0]), V, T0, zone=0.01, stops=[2],
                        max_acceleration=A, max_jerk=J)
    assert timing.stops == [0, 2, 4]
    t_stop = timing.breaks[2]
    assert t_stop == pytest.approx(T0 + 0.2 / V + RAMP, abs=1e-9)
    assert timing.end_time == pytest.approx(T0 + 0.4 / V + 2 * RAMP, abs=1e-9)
    np.testing.assert_allclose(timing.profile.speed(np.array([t_stop])), 0.0, atol=1e-9)
    assert timing.pose(t_stop).translation()[0] == pytest.approx(0.2, abs=1e-12)
    assert timing.progress(t_stop) == pytest.approx(0.5, abs=1e-12)
    assert timing.locate(t_stop - 1e-3)[0] == 1 and timing.locate(t_stop + 1e-3)[0] == 2


def _turning_timing():
    R = RotationMatrix.MakeZRotation
    poses = [RigidTransform(R(0.0), [0, 0, 0]), RigidTransform(R(0.3), [0.1, 0, 0]),
             RigidTransform(R(0.6), [0.1, 0.1, 0])]
    return PathTiming(poses, V, T0, zone=0.01, max_acceleration=A, max_jerk=J)


def test_sampled_nominal_is_the_timed_pose_on_the_grid_and_exact_off_it():
    timing = _turning_timing()
    h = 1e-3
    table = SampledNominal(timing, h, block=50)  # several blocks over the path
    ks = range(0, int(timing.end_time / h) + 200)  # the dwell, the path, the hold after
    got = np.array([table.rows(k * h) for k in ks])
    ref = np.array([timing.pose(k * h).GetAsMatrix34() for k in ks])
    np.testing.assert_allclose(got, ref, rtol=0, atol=2e-15)
    assert table.misses == 0
    # at rest before the start and after the end: the first and the last taught pose
    np.testing.assert_allclose(got[0, :, 3], [0, 0, 0], atol=0)
    np.testing.assert_allclose(got[-1, :, 3], [0.1, 0.1, 0], atol=1e-15)
    # off the grid, and back in time: computed exactly, and counted
    t = 2.0 + h / 3
    assert table.rows(t) == timing.pose(t).GetAsMatrix34().tolist()
    assert table.misses == 1
    np.testing.assert_allclose(table.rows(1000 * h), timing.pose(1.0).GetAsMatrix34(),
                               atol=2e-15)
    X = table.pose(2.5)
    np.testing.assert_allclose(X.GetAsMatrix34(), timing.pose(2.5).GetAsMatrix34(),
                               atol=2e-15)


def test_manager_measures_along_the_sampled_nominal():
    timing = _turning_timing()
    X_ST = RigidTransform([0.0, 0.0, 0.2])
    tm = TrajectoryManager(timing, X_ST, 1, period=1e-3, k_nominal=1e4)
    ctx = tm.CreateDefaultContext()
    t = 2.345  # in the first segment, the tool turning about z
    ctx.SetTime(t)
    X_n = timing.pose(t)
    # the sensor placed for a TCP 0.7 mm along the nominal tool axis
    X_WS = X_n @ RigidTransform([0.0, 0.0, 7e-4]) @ X_ST.inverse()
    tm.get_body_poses_input_port().FixValue(ctx, [RigidTransform(), X_WS])
    tm.get_position_command_input_port().FixValue(ctx, [0.0])
    tm.get_force_measured_input_port().FixValue(ctx, [0.0])
    np.testing.assert_allclose(tm.get_normal_position_output_port().Eval(ctx), [7e-4],
                               rtol=0, atol=1e-15)
    np.testing.assert_allclose(tm.get_tcp_position_W_output_port().Eval(ctx),
                               (X_n @ RigidTransform([0.0, 0.0, 7e-4])).translation(),
                               atol=1e-15)
    np.testing.assert_allclose(tm.get_X_WT_nominal_output_port().Eval(ctx).GetAsMatrix34(),
                               X_n.GetAsMatrix34(), atol=2e-15)
