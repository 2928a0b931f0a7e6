"""The robot's Cartesian interface (a KUKA RSI-like cycle): TCP target -> differential IK
-> joint servo set-point, with the correction's speed and acceleration limited."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DifferentialInverseKinematicsStatus,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

__all__ = ["RobotInterface", "CLOSED_FORM_MAX_CONDITION", "closed_form_joint_velocities",
           "limit_correction_step"]

#: Largest condition number ``sigma_max / sigma_min`` of the 6 x 6 Jacobian for which the
#: interface takes the closed-form step ``J^-1 V``. The solve then loses at most
#: ~1e3 * 2e-16 relative accuracy, and Drake's DiffIK sees a full-rank J (its LU rank
#: test fails only near 1e15), so there its program is the LP whose optimum, when no
#: limit is active, is that same step. The blade-patch job (one pass) sees 5.3 to 5.9;
#: the wrist singularity (A5 = 0) is far above.
CLOSED_FORM_MAX_CONDITION = 1.0e3


def closed_form_joint_velocities(J, V, q, dt, position_limits, velocity_limits,
                                 max_condition: float = CLOSED_FORM_MAX_CONDITION):
    """The differential-IK step in closed form, or ``None`` where only the QP will do.

    Drake's ``DoDifferentialInverseKinematics`` (square, full-rank ``J``, no joint
    centering) solves ``max alpha`` s.t. ``J v = alpha V``, ``0 <= alpha <= 1``, the
    velocity limits and ``q + dt v`` within the position limits. When
    ``v = J^-1 V`` satisfies the limits, ``alpha = 1`` is attained and that ``v`` is
    the program's unique solution: this function returns it. It returns ``None``
    (the caller solves the program) when ``J`` is not square, when its condition number
    exceeds ``max_condition`` (near a singularity) or is not finite, or when ``v``
    breaks a velocity limit or ``q + dt v`` a position limit.

    Parameters
    ----------
    J : ndarray, shape (6, n)
        Spatial-velocity Jacobian of the TCP (angular rows first), 1/s and m.
    V : ndarray, shape (6,)
        Desired spatial velocity ``[w; v]``, rad/s and m/s.
    q : ndarray, shape (n,)
        Current joint positions, rad.
    dt : float
        Step, s.
    position_limits, velocity_limits : (sequence, sequence)
        Lower and upper joint position (rad) and velocity (rad/s) limits (lists of
        floats are the fastest).
    max_condition : float
        Largest accepted ``sigma_max / sigma_min`` of ``J``.

    Returns
    -------
    ndarray, shape (n,), or None
        Joint velocities, rad/s.
    """
    if J.shape[0] != J.shape[1]:
        return None
    try:
        sv = np.linalg.svd(J, compute_uv=False)
        if not (sv[-1] > 0.0 and sv[0] <= max_condition * sv[-1]):  # False for NaN too
            return None
        v = np.linalg.solve(J, V)
    except np.linalg.LinAlgError:  # a non-finite J
        return None
    q_next = q + dt * v
    # Element by element on floats (four np.all calls cost more than the loop).
    for vi, lo, hi in zip(v.tolist(), *velocity_limits, strict=True):
        if not lo <= vi <= hi:  # False for NaN too
            return None
    for qi, lo, hi in zip(q_next.tolist(), *position_limits, strict=True):
        if not lo <= qi <= hi:
            return None
    return v


class RobotInterface(LeafSystem):
    """The robot's Cartesian interface: TCP target -> differential IK -> joint command.

    .. pydrake_system::

        name: RobotInterface
        input_ports:
        - X_WT_nominal
        - correction_T
        output_ports:
        - desired_state
        - actuation_feedforward
        - correction_applied
        - limited_cycles

    Every ``interface_period`` (a KUKA RSI cycle is 4 ms), with ``d`` the
    requested correction (in the nominal tool frame) and ``d_prev`` the last
    one applied::

        u        = (d - d_prev) / dt, limited to |u| <= max_correction / dt, to the
                   stopping speed sqrt(2 a_max |d - d_prev|), and to
                   |u - u_prev| <= a_max dt                       (limited cycles counted)
        d_prev  <- d_prev + dt u
        X_target = X_WT_nominal * translation(d_prev)
        V        = [log(R_target R_cmd^T) / dt ; (p_target - p_cmd) / dt]
        v_next   = J(q_cmd)^-1 V   if cond J <= CLOSED_FORM_MAX_CONDITION and v_next
                                   and q_cmd + dt v_next are within the joint limits,
                 = DoDifferentialInverseKinematics(q_cmd, V, J(q_cmd))  otherwise
        q_cmd    <- q_cmd + dt v_next

    (the two agree where both apply: see :func:`closed_form_joint_velocities`; with
    ``closed_form=False`` the program is solved on every cycle).

    Output ``desired_state = [q_cmd - (1 - s) dt v_next, v_next]``, ``s`` the
    fraction of the current cycle elapsed (the set-point ramps from the previous
    command to the new one, as a robot's interpolator does), drives the plant's
    joint PD servos; ``actuation_feedforward = -tau_g(q_cmd)`` holds the payload's weight
    (as a KUKA controller does from the tool's load data), so that the servos
    track without a weight-induced offset. If DiffIK finds no solution, or the
    commanded TCP lags its target by more than ``tracking_error_limit`` (an unreachable target or a
    singularity), the update raises ``RuntimeError`` saying where and why.

    State, in discrete groups: ``command`` ``[q_cmd (n), v_next (n), t_update (1)]``,
    ``correction`` ``d_prev`` (3), ``limited_cycles`` (1), ``feedforward`` ``u_ff`` (n) and
    ``rate`` ``u_prev`` (3); ``correction_applied``, ``limited_cycles`` and
    ``actuation_feedforward`` publish their groups without a Python callback
    (``DeclareStateOutputPort``). ``d_prev`` starts at ``initial_correction`` (where the
    tool is, relative to the nominal pose, at t = 0), so the first target is there.
    A non-finite correction raises ``RuntimeError``. A
    private plant Context is used as scratch space for kinematics only (it
    holds nothing between updates).
    """

    def __init__(self, plant, arm_instance, tcp_frame, q0, *, period: float,
                 max_correction_m: float, max_acceleration: float,
                 tracking_error_limit_m: float, initial_correction=(0.0, 0.0, 0.0),
                 closed_form: bool = True):
        super().__init__()
        self._closed_form = bool(closed_form)
        self._plant = plant
        self._arm = arm_instance
        self._frame = tcp_frame
        self._scratch = plant.CreateDefaultContext()
        self._period = float(period)
        self._max_step = float(max_correction_m)
        self._a_max = float(max_acceleration)
        self._limit = float(tracking_error_limit_m)
        n = plant.num_positions(arm_instance)
        if plant.num_positions() != n:
            raise ValueError("RobotInterface expects the arm to own every position of the plant")
        self._n = n
        params = DifferentialInverseKinematicsParameters(n, n)
        params.set_time_step(self._period)
        params.set_joint_position_limits((plant.GetPositionLowerLimits(),
                                          plant.GetPositionUpperLimits()))
        params.set_joint_velocity_limits((plant.GetVelocityLowerLimits(),
                                          plant.GetVelocityUpperLimits()))
        params.set_joint_centering_gain(np.zeros((n, n)))
        self._params = params
        self._position_limits = (plant.GetPositionLowerLimits().tolist(),
                                 plant.GetPositionUpperLimits().tolist())
        self._velocity_limits = (plant.GetVelocityLowerLimits().tolist(),
                                 plant.GetVelocityUpperLimits().tolist())
        self._world = plant.world_frame()
        self._zero3 = np.zeros(3)
        self._zero_v = np.zeros(n)
        q0 = np.asarray(q0, dtype=float)
        plant.SetPositions(self._scratch, q0)
        u_ff0 = -plant.CalcGravityGeneralizedForces(self._scratch)
        self._command = self.DeclareDiscreteState(np.concatenate([q0, np.zeros(n), [-period]]))
        self._correction = self.DeclareDiscreteState(
            np.asarray(initial_correction, dtype=float))
        self._limited = self.DeclareDiscreteState(1)
        self._feedforward = self.DeclareDiscreteState(u_ff0)
        self._rate = self.DeclareDiscreteState(3)
        self._nominal_port = self.DeclareAbstractInputPort(
            "X_WT_nominal", AbstractValue.Make(RigidTransform()))
        self._correction_port = self.DeclareVectorInputPort("correction_T", 3)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        self._desired_port = self.DeclareVectorOutputPort(
            "desired_state", 2 * n, self._calc_desired_state,
            prerequisites_of_calc={self.discrete_state_ticket(self._command),
                                   self.time_ticket()})
        self._tcp_port = self.DeclareStateOutputPort("correction_applied", self._correction)
        self._limited_port = self.DeclareStateOutputPort("limited_cycles", self._limited)
        self._ff_port = self.DeclareStateOutputPort("actuation_feedforward", self._feedforward)

    def get_X_WT_nominal_input_port(self):
        return self._nominal_port

    def get_correction_T_input_port(self):
        return self._correction_port

    def get_desired_state_output_port(self):
        return self._desired_port

    def get_correction_applied_output_port(self):
        return self._tcp_port

    def get_actuation_feedforward_output_port(self):
        return self._ff_port

    def get_limited_cycles_output_port(self):
        return self._limited_port

    def _calc_desired_state(self, context, output):
        # Interpolate within the cycle, as the robot's own interpolator does: the
        # set-point ramps from the previous command to the new one over the cycle.
        # Plain floats: this runs at every plant step (tiny numpy calls would dominate).
        n = self._n
        s = context.get_discrete_state(self._command).value().tolist()
        # Elapsed fraction since the last update (stored in the state), so that at an
        # update instant the plant sees the end of the old ramp, not its start.
        frac = (context.get_time() - s[2 * n]) / self._period
        frac = 0.0 if frac < 0.0 else 1.0 if frac > 1.0 else frac
        c = (1.0 - frac) * self._period
        v = s[n:2 * n]
        output.get_mutable_value()[:] = [qi - c * vi for qi, vi in zip(s[:n], v, strict=True)] + v

    def _update(self, context, discrete_state):
        n = self._n
        q = context.get_discrete_state(self._command).value()[:n]
        d_prev = context.get_discrete_state(self._correction).value()
        limited = context.get_discrete_state(self._limited).GetAtIndex(0)
        u_prev = context.get_discrete_state(self._rate).value()
        X_nom = self._nominal_port.Eval(context)
        request = self._correction_port.Eval(context)
        if not np.isfinite(request).all():
            raise RuntimeError(f"robot interface: the requested correction is not finite at "
                               f"t = {context.get_time():.3f} s ({request.tolist()} m)")
        d, u, was_limited = self._limit_motion(request, d_prev, u_prev)
        limited += was_limited
        X_des = X_nom @ RigidTransform(p=d)
        p_des = X_des.translation()
        plant, ctx, world = self._plant, self._scratch, self._world
        plant.SetPositions(ctx, q)
        X_cmd = plant.CalcRelativeTransform(ctx, world, self._frame)
        R_err = X_des.rotation() @ X_cmd.rotation().inverse()
        aa = R_err.ToAngleAxis()
        w = aa.axis() * aa.angle() / self._period
        v = (p_des - X_cmd.translation()) / self._period
        J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, self._frame,
                                              self._zero3, world, world)
        V = np.concatenate([w, v])
        t = context.get_time()
        v_next = (closed_form_joint_velocities(J, V, q, self._period, self._position_limits,
                                               self._velocity_limits)
                  if self._closed_form else None)
        if v_next is None:  # near a singularity or a limit: the QP
            result = DoDifferentialInverseKinematics(q, self._zero_v, V, J, self._params)
            if result.status == DifferentialInverseKinematicsStatus.kNoSolutionFound:
                sv = np.linalg.svd(J, compute_uv=False)
                raise RuntimeError(
                    f"robot interface: no joint motion reaches the TCP target at t = {t:.3f} s "
                    f"(target p = {np.round(p_des, 4).tolist()} m; smallest singular value of "
                    f"the Jacobian {sv[-1]:.2e}): the target is out of reach or at a singularity")
            v_next = np.asarray(result.joint_velocities).ravel()
        q_next = q + self._period * v_next
        plant.SetPositions(ctx, q_next)
        p_cmd = plant.CalcRelativeTransform(ctx, world, self._frame).translation()
        lag = float(np.linalg.norm(p_des - p_cmd))
        if lag > self._limit:
            lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
            margin = np.minimum(q_next - lo, hi - q_next)
            j = int(np.argmin(margin))
            raise RuntimeError(
                f"robot interface: the TCP cannot follow its target at t = {t:.3f} s "
                f"(lag {1e3 * lag:.1f} mm > {1e3 * self._limit:.1f} mm; target p = "
                f"{np.round(p_des, 4).tolist()} m; joint {j + 1} is {np.degrees(margin[j]):.1f} "
                f"deg from its limit): the target is out of reach or at a singularity")
        u_ff = -plant.CalcGravityGeneralizedForces(ctx)  # ctx holds q_next
        write = discrete_state.get_mutable_value  # a group's values, as a numpy view
        command = write(self._command)
        command[:n] = q_next
        command[n:2 * n] = v_next
        command[2 * n] = t
        write(self._correction)[:] = d
        write(self._limited)[0] = limited
        write(self._feedforward)[:] = u_ff
        write(self._rate)[:] = u

    def _limit_motion(self, p_goal, p_prev, v_prev):
        """Next applied correction under the interface's speed and acceleration limits."""
        return limit_correction_step(p_goal, p_prev, v_prev, self._period, self._max_step,
                                     self._a_max)


def limit_correction_step(p_goal, p_prev, v_prev, dt: float, max_step: float,
                          a_max: float):
    """One cycle of a robot interface's correction limits (the law of :class:`RobotInterface`).

    Parameters
    ----------
    p_goal, p_prev, v_prev : ndarray (3,)
        Requested correction, the one applied last cycle (m) and its rate (m/s).
    dt : float
        The interface cycle, s.
    max_step : float
        Largest correction step a cycle, m.
    a_max : float
        Largest change of the correction's rate, m/s^2.

    Returns
    -------
    (ndarray (3,), ndarray (3,), float)
        The correction applied this cycle (m), its rate (m/s) and 1.0 if a limit bound it.
    """
    step = p_goal - p_prev
    with np.errstate(over="ignore"):  # a corrupt goal (say 1e200 m): handled below
        dist = math.sqrt(float(step @ step))
    if math.isinf(dist) and np.isfinite(step).all():
        # the square overflowed, the step did not: its norm without the overflow, so
        # that the interface moves towards it at its speed limit (as for any far goal)
        dist = math.hypot(*step.tolist())
    v_want = step / dt
    speed_cap = min(max_step / dt, math.sqrt(2.0 * a_max * dist))
    limited = 0.0
    if dist / dt > speed_cap:
        v_want = step * (speed_cap / dist)
        limited = 1.0
    dv = v_want - v_prev
    dv_norm = math.sqrt(float(dv @ dv))
    if dv_norm > a_max * dt:
        v_want = v_prev + dv * (a_max * dt / dv_norm)
        limited = 1.0
    return p_prev + dt * v_want, v_want, limited
