"""job.timing: the planned tool moment against its closed form, the planning's refusal at
its boundary, the arm's joint limits capping the speed."""
import math
import re

import numpy as np
import pytest

from drake_grind.job.planning import plan_job
from drake_grind.job.timing import (
    joint_limits,
    plan_timing,
    planned_peak_acceleration,
    timed_tcp_path,
    tool_moment_estimate,
)
from drake_grind.scenarios import load_scenario

SMALL = ["workpiece.patch_mm=[800, 300, 60, 40]", "compensation.mode=model"]
MASS, COM, H = 3.5, (0.0238, 0.0, 0.0868), 0.22


def test_tool_moment_is_weight_friction_and_inertia():
    est = tool_moment_estimate(2.0, MASS, COM, tcp_offset=H, mu=0.3, f_d=16.0)
    np.testing.assert_allclose(est.static_Nm, 3.5 * 9.81 * 0.0238 + 0.22 * 0.3 * 16.0,
                               rtol=1e-12)                                    # 1.877 N m
    np.testing.assert_allclose(est.inertial_Nm, 3.5 * 0.0868 * 2.0, rtol=1e-12)  # 0.608
    np.testing.assert_allclose(est.peak_Nm, est.static_Nm + est.inertial_Nm, rtol=1e-15)
    # no acceleration: the static moment alone
    np.testing.assert_allclose(tool_moment_estimate(0.0, MASS, COM, tcp_offset=H, mu=0.3,
                                                    f_d=16.0).peak_Nm, est.static_Nm,
                               rtol=1e-15)


def test_planned_acceleration_is_the_limit_on_the_default_path():
    sc = load_scenario("blade-patch", SMALL)
    timing = plan_timing(sc, plan_job(sc))
    # the ramps into and out of the stops reach max_acceleration (2 m/s^2) ...
    np.testing.assert_allclose(planned_peak_acceleration(timing), 2.0, rtol=1e-12)
    # ... and so does the second difference of the timed path's positions
    dt = 1e-3
    tt = np.arange(timing.start_time, timing.end_time + dt, dt)
    acc = np.diff(timing.path.position(timing.s_at(tt)), 2, axis=0) / dt**2
    np.testing.assert_allclose(np.linalg.norm(acc, axis=1).max(), 2.0, rtol=2e-3)
    t, X, v = timed_tcp_path(timing, 0.004)
    np.testing.assert_allclose([t[0], t[-1]], [timing.start_time, timing.end_time],
                               atol=0.004)
    np.testing.assert_allclose(X[-1].translation(), timing.path.points[-1], atol=1e-6)
    assert v.max() <= sc.path.feed_speed * (1 + 1e-12)


def test_a_path_that_would_saturate_is_refused_with_the_feasible_feed_speed():
    # Loose tool limits (40 m/s^2, 5000 m/s^3) let the corners' centripetal acceleration
    # grow with the feed; the sensor's range is then reached near 0.3 m/s.
    base = SMALL + ["path.max_acceleration=40", "path.max_jerk=5000"]
    sc = load_scenario("blade-patch", base + ["path.feed_speed=0.6"])
    with pytest.raises(ValueError, match=r"path.feed_speed = 0.6 m/s would take the F/T "
                                         r"sensor to .* of its 10 N m range") as err:
        plan_timing(sc, plan_job(sc))
    feasible = float(re.search(r"path.feed_speed <= ([0-9.]+) m/s", str(err.value)).group(1))
    assert 0.05 < feasible < 0.6
    # At the stated speed the plan passes, its moment just below the range; 2 mm/s above,
    # it is refused.
    sc = load_scenario("blade-patch", base + [f"path.feed_speed={feasible}"])
    est = plan_timing(sc, plan_job(sc)).moment_estimate
    assert 9.5 < est.peak_Nm < 10.0
    sc = load_scenario("blade-patch", base + [f"path.feed_speed={feasible + 0.002}"])
    with pytest.raises(ValueError, match="path.feed_speed"):
        plan_timing(sc, plan_job(sc))


def test_an_acceleration_no_feed_speed_can_hold_names_the_acceleration():
    # A 2 N m sensor leaves 0.12 N m over the static 1.88 N m: 0.41 m/s^2 of inertia. The
    # ramps into the stops reach sqrt(v j) (5000 m/s^3) above 0.03 mm/s: no feed holds it.
    sc = load_scenario("blade-patch", SMALL + ["path.max_acceleration=30",
                                              "path.max_jerk=5000", "path.feed_speed=0.2",
                                              "sensor.torque_range_Nm=2"])
    a_ok = (2.0 - (3.5 * 9.81 * 0.0238 + 0.22 * 0.3 * 16.0)) / (3.5 * 0.0868)
    with pytest.raises(ValueError, match=rf"path.max_acceleration = 30 m/s\^2 .* lower it to "
                                         rf"{0.95 * a_ok:.2f} m/s\^2"):
        plan_timing(sc, plan_job(sc))


@pytest.fixture(scope="module")
def cell():
    from pydrake.systems.framework import DiagramBuilder

    from drake_grind.cell.grinding_cell import solve_start_configuration
    from drake_grind.cell.robot_models import add_arm_plant

    sc = load_scenario("blade-patch", SMALL)
    plan = plan_job(sc)
    plant, _, arm = add_arm_plant(DiagramBuilder(), sc)
    plant.Finalize()
    q0 = solve_start_configuration(plant, arm, plan.X_WT_all[0])
    return plant, arm, plan, q0


def test_joint_limits_bound_the_joint_speed_and_acceleration(cell):
    from drake_grind.job.timing import _joint_path  # noqa: PLC2701 (same folder)
    from drake_grind.models.blending import BlendedPath
    from drake_grind.models.path_timing import SpeedProfile

    plant, arm, plan, q0 = cell
    path = BlendedPath(plan.X_WT_all, 0.01)
    qd_max = np.full(6, 0.05)              # rad/s: tight enough to bind at 0.09 m/s
    qdd_max = np.full(6, 100.0)            # rad/s^2: never binds
    caps = joint_limits(plant, arm, path, q0, qd_max, qdd_max, 0.09).caps
    assert caps.min() < 0.09
    prof = SpeedProfile(path, 0.09, 2.0, 50.0, caps=caps)
    bound = [k for k in range(len(caps)) if prof.cap_reason[k] == "joints"]
    assert bound
    # On the joint path, the joint speeds at the planned plateau stay within qd_max.
    s, q = _joint_path(plant, arm, path, q0)
    dq = np.gradient(q, s, axis=0)
    w = prof.plateau[path.piece_index(np.minimum(s, path.length * (1 - 1e-15)))]
    assert np.abs(dq * w[:, None]).max() <= 0.05 * (1 + 1e-9)
    # The joint accelerations: with 2.5 rad/s^2 the blends' q'' v^2 binds at 0.2 m/s (q'' up
    # to ~400 rad/m^2 in a 90-degree blend), and the ramps' q' a sets the acceleration.
    lim = joint_limits(plant, arm, path, q0, np.full(6, 10.0), np.full(6, 2.5), 0.2)
    prof = SpeedProfile(path, 0.2, min(2.0, lim.max_acceleration), 50.0, caps=lim.caps)
    assert lim.max_acceleration < 2.0 and min(lim.caps) < 0.2
    # q'' = q'(s) s'' + q''(s) s'^2 where the joint path's samples are passed (q', q'' by
    # three-point differences of the samples, as the limits take them).
    h0, h1 = np.diff(s)[:-1], np.diff(s)[1:]
    d2 = 2.0 * (h0[:, None] * q[2:] - (h0 + h1)[:, None] * q[1:-1] + h1[:, None] * q[:-2]) \
        / (h0 * h1 * (h0 + h1))[:, None]
    d1 = np.gradient(q, s, axis=0)[1:-1]
    t_k = prof.time_at(s[1:-1])
    qdd = (d1 * prof.acceleration(t_k)[:, None]
           + d2 * prof.speed(t_k)[:, None] ** 2)
    assert np.abs(qdd).max() <= 2.5 * (1 + 1e-6)
    # the unconstrained limits do not bind: the programmed speed everywhere
    free = joint_limits(plant, arm, path, q0, np.full(6, 2.7), np.full(6, 35.0), 0.09)
    assert free.caps.min() > 0.09 and math.isfinite(free.caps.min())
    assert free.max_acceleration > 2.0


def test_exact_stops_of_a_pass_are_at_rest_in_every_pass():
    sc = load_scenario("blade-patch", SMALL + ["passes=2", "path.exact_stops=[3]"])
    plan = plan_job(sc)
    n = plan.path.n_points
    assert plan.exact_stops == [3, 2 * (n - 1) - 3]       # pass 2 runs the pass backwards
    timing = plan_timing(sc, plan)
    for i in plan.exact_stops + plan.pass_reversals:
        np.testing.assert_allclose(timing.profile.speed(np.array([timing.breaks[i]])), 0.0,
                                   atol=1e-9)
        np.testing.assert_allclose(timing.pose(timing.breaks[i]).translation(),
                                   plan.X_WT_all[i].translation(), atol=1e-9)
    sc = load_scenario("blade-patch", SMALL + [f"path.exact_stops=[{n - 1}]"])
    with pytest.raises(ValueError, match=rf"path.exact_stops: taught point {n - 1} is not an "
                                         rf"interior point of the pass \(1 to {n - 2}\)"):
        plan_job(sc)
