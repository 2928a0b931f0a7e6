"""The job's timed TCP path: blended corners, the speed within the tool's and the arm's
limits, and the check that the F/T sensor's torque range holds.

:func:`plan_timing` is what a job runs: the taught poses of all passes blended
(``path.blend_zone_mm``, ``path.exact_stops``), the pass reversals as stops, the speed
profile within ``path.max_acceleration``, ``path.max_jerk`` and the arm's joint velocity and
acceleration limits (:func:`joint_limits`, from the joint path of one pass), and the
planned tool moment (:func:`tool_moment_estimate`) against the sensor's range: a path that
would saturate the sensor is refused here, with the feed speed at which it would not,
instead of being stopped mid-job by the safety supervisor. :func:`timed_tcp_path` samples the
result (what a robot program or a log export needs).

Why not Drake's ``Toppra``: it gives the time-optimal parameterisation within joint and
frame limits, but a time-optimal profile rides its limits and switches the acceleration in
steps (unbounded jerk), and it needs the joint path as a ``Trajectory`` of every pass. A
robot's look-ahead holds the programmed speed and changes it with bounded jerk; the
plateau profile of :mod:`drake_grind.models.path_timing` does that, and takes the joint
limits as a speed cap per piece of the path.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable

from drake_grind.config import JobScenario
from drake_grind.systems.trajectory_manager import PathTiming

__all__ = ["plan_timing", "joint_limits", "JointLimits", "tool_moment_estimate", "MomentEstimate",
           "timed_tcp_path", "GRAVITY"]

GRAVITY = 9.81  # m/s^2
# Sample spacing of the joint path, m; a blend gets at least 8 samples, a corner's (turning
# by more than 10 degrees) 48: its curvature peaks over a few mm.
_JOINT_STEP = 0.002
_BLEND_SAMPLES, _CORNER_SAMPLES, _CORNER = 8, 48, math.radians(10.0)


def _joint_path(plant, arm_model, path, q_start, step: float = _JOINT_STEP):
    """Joint positions along a blended path: ``(s, q)``, sampled every ``step`` (Newton
    steps on the TCP's pose from the previous sample's configuration)."""
    ctx = plant.CreateDefaultContext()
    tcp, W = arm_model.tcp_frame, plant.world_frame()
    s_all = []
    for pc in path.pieces:
        least = 1
        if pc.kind == "blend":
            least = (_CORNER_SAMPLES if path.turning_angle[pc.corner] > _CORNER
                     else _BLEND_SAMPLES)
        n = max(int(math.ceil((pc.s1 - pc.s0) / step)), least)
        s_all.append(np.linspace(pc.s0, pc.s1, n + 1)[:-1])
    s = np.concatenate(s_all + [[path.length]])
    q = np.array(q_start, dtype=float)
    qs = np.empty((s.size, q.size))
    for k, sk in enumerate(s):
        X = path.pose(float(sk))
        for _ in range(4):
            plant.SetPositions(ctx, q)
            X_now = plant.CalcRelativeTransform(ctx, W, tcp)
            R_err = X.rotation() @ X_now.rotation().inverse()
            aa = R_err.ToAngleAxis()
            err = np.concatenate([aa.axis() * aa.angle(), X.translation() - X_now.translation()])
            if np.linalg.norm(err) < 1e-10:
                break
            J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kQDot, tcp,
                                                  np.zeros(3), W, W)
            q = q + np.linalg.lstsq(J, err, rcond=None)[0]
        qs[k] = q
    return s, qs


class JointLimits(NamedTuple):
    """What the arm's joint limits allow along a path (see :func:`joint_limits`)."""

    caps: np.ndarray  # a speed cap per piece of the path, m/s
    max_acceleration: float  # the largest tool acceleration along the straight pieces, m/s^2


def joint_limits(plant, arm_model, path, q_start, qd_max, qdd_max,
                 feed_speed: float) -> JointLimits:
    """The speed caps and the acceleration limit the arm's joint limits set along ``path``.

    Along the joint path ``q(s)`` the joint speed is ``q'(s) v`` and the joint acceleration
    ``q'(s) a + q''(s) v^2`` (``q'``, ``q''`` by finite differences of the sampled joint
    path: every 2 mm, 48 samples in a corner's blend). The cap of a piece is the least
    over its samples and joints of ``qd_max / |q'|`` and ``sqrt(qdd_max / |q''|)`` (a
    blend runs at constant speed, ``a = 0``). The speed changes on the straight pieces, at
    most at the feed speed: there ``a <= (qdd_max - |q''| v_feed^2) / |q'|``, whose least
    value is the acceleration limit.

    Parameters
    ----------
    plant, arm_model
        The cell's plant (finalised) and its arm handles.
    path : BlendedPath
        One pass (the reversed passes have the same limits).
    q_start : array_like
        Joint positions near the path's first pose, rad.
    qd_max, qdd_max : array_like (6,)
        Joint velocity (rad/s) and acceleration (rad/s^2) limits.
    feed_speed : float
        The programmed speed, m/s.
    """
    s, q = _joint_path(plant, arm_model, path, q_start)
    # a sample repeated where two pieces meet (a zero-length step) has no derivative: one
    # of each (it made NaN caps on Hilbert and slicer paths, which np.minimum kept)
    keep = np.concatenate([[True], np.diff(s) > 0.0])
    s, q = s[keep], q[keep]
    qd_max = np.asarray(qd_max, dtype=float)
    qdd_max = np.asarray(qdd_max, dtype=float)
    dq = np.abs(np.gradient(q, s, axis=0, edge_order=1))
    # q'' by the three-point second difference on the uneven samples (a gradient of the
    # gradient spreads over four samples and flattens a blend's peak)
    h0, h1 = np.diff(s)[:-1, None], np.diff(s)[1:, None]
    inner = 2.0 * (h0 * q[2:] - (h0 + h1) * q[1:-1] + h1 * q[:-2]) / (h0 * h1 * (h0 + h1))
    ddq = np.abs(np.vstack([inner[:1], inner, inner[-1:]]))
    with np.errstate(divide="ignore", invalid="ignore"):
        v_speed = np.min(qd_max / dq, axis=1)
        v_acc = np.min(np.sqrt(qdd_max / ddq), axis=1)
        a_line = np.min((qdd_max - ddq * feed_speed**2) / dq, axis=1)
    piece = path.piece_index(np.minimum(s, path.length * (1 - 1e-15)))
    caps = np.full(len(path.pieces), np.inf)
    np.minimum.at(caps, piece, np.minimum(v_speed, v_acc))
    # The straight pieces' samples whose differences do not reach into a blend.
    same = np.zeros(piece.size, bool)
    same[2:-2] = ((piece[2:-2] == piece[:-4]) & (piece[2:-2] == piece[1:-3])
                  & (piece[2:-2] == piece[3:-1]) & (piece[2:-2] == piece[4:]))
    on_line = same & np.array([path.pieces[k].kind == "line" for k in piece])
    a_max = float(np.min(a_line[on_line], initial=np.inf))
    return JointLimits(caps, max(a_max, 0.0))


class MomentEstimate(NamedTuple):
    """The planned peak torque on the F/T sensor (see :func:`tool_moment_estimate`)."""

    peak_Nm: float  # the estimate, N m
    inertial_Nm: float  # the tool's inertia at the planned peak acceleration, N m
    static_Nm: float  # the tool's weight and the grinding friction, N m
    peak_acceleration: float  # the planned peak TCP acceleration, m/s^2


def planned_peak_acceleration(timing: PathTiming) -> float:
    """The largest TCP acceleration of the timed path, tangential or centripetal, m/s^2
    (:meth:`~drake_grind.models.path_timing.SpeedProfile.peak_acceleration`)."""
    return timing.profile.peak_acceleration()


def tool_moment_estimate(peak_acceleration: float, tool_mass: float, tool_com_S, *,
                         tcp_offset: float, mu: float, f_d: float) -> MomentEstimate:
    """The largest torque the sensor will read, on any axis, N m (conservative: the terms'
    worst alignments added).

    With the tool axis near the vertical and the centre of mass ``c = (c_x, c_y, c_z)`` in the
    sensor frame S: the weight gives ``m g |c_xy|``; an acceleration ``a`` across the axis
    gives ``m |c_z| a``; the grinding friction ``mu F_d`` at the TCP, ``tcp_offset`` along
    the axis, gives ``tcp_offset mu F_d`` (the normal force acts along the axis: no
    moment). The paper's Table 2 tool: 3.5 kg with its centre of mass (23.8, 0, 86.8) mm, so
    0.82 N m of weight, 0.30 N m per m/s^2, and 1.06 N m of friction at 16 N, mu 0.3.
    """
    c = np.asarray(tool_com_S, dtype=float)
    static = tool_mass * GRAVITY * float(np.hypot(c[0], c[1])) + tcp_offset * mu * f_d
    inertial = tool_mass * abs(float(c[2])) * peak_acceleration
    return MomentEstimate(static + inertial, inertial, static, float(peak_acceleration))


def _make_timing(scenario: JobScenario, plan, joints, feed_speed: float,
                 blended=None) -> PathTiming:
    from drake_grind.job.grinding_job import motion_start_time

    pc = scenario.path
    a_max, caps = pc.max_acceleration, None
    if joints is not None:
        a_max, caps = min(a_max, joints.max_acceleration), joints.caps
    return PathTiming(plan.X_WT_all, feed_speed, motion_start_time(scenario),
                      zone=1e-3 * pc.blend_zone_mm, exact=plan.exact_stops,
                      stops=plan.pass_reversals, max_acceleration=a_max,
                      max_jerk=pc.max_jerk, caps=caps, blended=blended)


def _pass_joint_limits(scenario, plan, plant, arm_model, q_start) -> JointLimits | None:
    """The joint limits of one pass, its caps repeated over all passes' pieces (the
    reversed passes run the same pieces backwards)."""
    if plant is None:
        return None
    from drake_grind.models.blending import BlendedPath

    pc = scenario.path
    n_pass = plan.path.n_points
    one = BlendedPath(plan.X_WT_all[:n_pass], 1e-3 * pc.blend_zone_mm,
                      exact=[i for i in plan.exact_stops if i < n_pass - 1])
    qd = pc.joint_speed_fraction * np.asarray(plant.GetVelocityUpperLimits())[:6]
    qdd = np.radians(pc.joint_acceleration_limits_deg)
    one_pass = joint_limits(plant, arm_model, one, q_start, qd, qdd, pc.feed_speed)
    full = BlendedPath(plan.X_WT_all, 1e-3 * pc.blend_zone_mm, exact=plan.exact_stops)
    # Map each piece of all passes to the piece of pass 1 holding its middle point.
    mid_one = one.position(np.array([0.5 * (p.s0 + p.s1) for p in one.pieces]))
    mid_all = full.position(np.array([0.5 * (p.s0 + p.s1) for p in full.pieces]))
    nearest = [int(np.argmin(np.linalg.norm(mid_one - m, axis=1))) for m in mid_all]
    return JointLimits(one_pass.caps[nearest], one_pass.max_acceleration)


def plan_timing(scenario: JobScenario, plan, plant=None, arm_model=None,
                q_start=None) -> PathTiming:
    """The timed TCP path of a job, refused if the sensor's torque range would not hold.

    Parameters
    ----------
    scenario : JobScenario
    plan : JobPlan
        :func:`drake_grind.job.planning.plan_job`'s.
    plant, arm_model, q_start : optional
        The cell's plant, arm handles and a configuration near the first taught pose: with
        them the arm's joint limits cap the speed and the acceleration (:func:`joint_limits`)
        and the tool's
        mass and centre of mass come from the plant; without, only the tool's limits do and
        the tool is the paper's.

    Raises
    ------
    ValueError
        If the planned peak torque (:func:`tool_moment_estimate`) reaches the F/T sensor's
        ``sensor.torque_range_Nm``: one line naming ``path.feed_speed`` and the largest
        feed speed at which the estimate stays within the range (or the acceleration limit
        to lower, when no feed speed would do).
    """
    joints = _pass_joint_limits(scenario, plan, plant, arm_model, q_start)
    if joints is not None and joints.max_acceleration <= 0.0:
        raise ValueError(
            f"path.joint_acceleration_limits_deg {scenario.path.joint_acceleration_limits_deg} "
            f"deg/s^2 do not allow path.feed_speed = {scenario.path.feed_speed:g} m/s along "
            "the straight segments of this path; raise them or lower the feed speed")
    mass, com = _tool(arm_model)
    rng = scenario.sensor.torque_range_Nm

    def estimate(timing):
        return tool_moment_estimate(planned_peak_acceleration(timing), mass, com,
                                    tcp_offset=_TCP_OFFSET if arm_model is None
                                    else float(arm_model.X_ST.translation()[2]),
                                    mu=scenario.workpiece.mu, f_d=scenario.controller.f_d)

    v = scenario.path.feed_speed
    timing = _make_timing(scenario, plan, joints, v)
    est = estimate(timing)
    timing.moment_estimate = est
    timing.joint_limits = joints
    if est.peak_Nm < rng:
        return timing
    if est.static_Nm >= rng:
        raise ValueError(
            f"sensor.torque_range_Nm = {rng:g} N m is below the tool's weight and grinding "
            f"friction alone ({est.static_Nm:.2f} N m): no path.feed_speed holds it")
    lo, hi = 0.0, v  # bisection on the feed speed: the estimate grows with it
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if mid <= 0.0:
            break
        if estimate(_make_timing(scenario, plan, joints, mid, timing.path)).peak_Nm < rng:
            lo = mid
        else:
            hi = mid
    lo = math.floor(1e3 * lo) / 1e3  # stated in mm/s, and checked: the estimate is not
    while lo >= 1e-3 and estimate(_make_timing(scenario, plan, joints, lo,
                                                timing.path)).peak_Nm >= rng:
        lo -= 1e-3  # strictly monotonic in the feed (a short piece's plateau)
    if lo < 1e-3:
        a_ok = (rng - est.static_Nm) / (mass * abs(float(com[2])))
        raise ValueError(
            f"path.max_acceleration = {scenario.path.max_acceleration:g} m/s^2 would take the "
            f"F/T sensor to {est.peak_Nm:.1f} N m of its {rng:g} N m range at any "
            f"path.feed_speed; lower it to {0.95 * a_ok:.2f} m/s^2 or less")
    raise ValueError(
        f"path.feed_speed = {v:g} m/s would take the F/T sensor to {est.peak_Nm:.1f} N m of "
        f"its {rng:g} N m range (tool inertia at {est.peak_acceleration:.1f} m/s^2 planned); "
        f"feasible: path.feed_speed <= {lo:.3f} m/s "
        f"(or lower path.max_acceleration / path.max_jerk)")


# The paper's tool (Table 2: 3.5 kg) with the centre of mass of urdf/tool/grinder.urdf, for a
# plan without a plant; the TCP 0.22 m from the measuring face (robot_models.TCP_OFFSET).
_TOOL_MASS, _TOOL_COM_S, _TCP_OFFSET = 3.5, (0.0238, 0.0, 0.0868), 0.22


def _tool(arm_model):
    if arm_model is None:
        return _TOOL_MASS, np.array(_TOOL_COM_S)
    return float(arm_model.tool_mass), np.asarray(arm_model.tool_com_S, dtype=float)


def timed_tcp_path(timing: PathTiming, period: float = 0.004):
    """The timed TCP path sampled every ``period`` from the start of the motion to its end.

    Returns
    -------
    t : ndarray (N,)
        Times, s.
    X_WT : list of RigidTransform
        The TCP's pose at each time.
    speed : ndarray (N,)
        Speed along the path, m/s.
    """
    t = np.arange(timing.start_time, timing.end_time + 0.5 * period, period)
    s = timing.s_at(t)
    X = [RigidTransform(timing.path.rotation(float(sk)), p)
         for sk, p in zip(s, timing.path.position(s), strict=True)]
    return t, X, timing.profile.speed(t)
