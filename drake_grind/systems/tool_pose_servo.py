"""The reduced engine's robot: the TCP goes where the robot interface sends it, no arm.

Frames (monogram notation): W world, S the F/T sensor's measuring frame (the tool body's
frame), T the TCP. A wrench is ``[F; tau]``; Drake's ``SpatialForce`` is ``[tau; F]``.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem

from drake_grind.models.gravity import ToolGravityModel
from drake_grind.systems._common import zero_spatial_acceleration, zero_spatial_velocity
from drake_grind.systems.robot_interface import limit_correction_step

__all__ = ["ToolPoseServo"]


class ToolPoseServo(LeafSystem):
    """The robot interface and the arm of the reduced job engine: an ideal TCP servo.

    .. pydrake_system::

        name: ToolPoseServo
        input_ports:
        - X_WT_nominal
        - correction_T
        - applied_spatial_force
        output_ports:
        - body_poses
        - body_spatial_velocities
        - body_spatial_accelerations
        - reaction_forces
        - correction_applied
        - limited_cycles

    Every ``period`` (the robot interface's cycle), with ``d`` the requested correction
    in the nominal tool frame, the correction is limited as
    :class:`~drake_grind.systems.robot_interface.RobotInterface` limits it
    (:func:`~drake_grind.systems.robot_interface.limit_correction_step`), and the target
    ``X_k = X_WT_nominal(t_k) * translation(d_k)`` is set. Between updates the TCP ramps
    from the previous target to this one over the cycle, as the arm's interpolated
    set-point does, and is exactly there (no joint dynamics, no DiffIK, no compliance)::

        s      = clip((t - t_k) / T, 0, 1)
        p_WT   = p_{k-1} + s (p_k - p_{k-1}),   R_WT = exp(s log(R_k R_{k-1}^T)) R_{k-1}
        v, w   = (p_k - p_{k-1}) / T, log(R_k R_{k-1}^T) / T   (held until t_{k+1})

    The tool body's pose ``X_WS = X_WT X_ST^-1`` and spatial velocity are published in
    lists as long as the plant's (``num_bodies``), as its ``body_poses`` and
    ``body_spatial_velocities`` are (the other entries identity and zero);
    ``body_spatial_accelerations`` is zero (the tool's inertial load is left out).
    ``reaction_forces`` (``num_joints`` long) holds at ``measuring_joint_index`` the
    reaction ``F_CJc_Jc`` that holds the tool against its weight and the contact force
    applied to it (``applied_spatial_force``, on the tool body), at S in S::

        -F_CJc_Jc = W_G(R_WS) + [F_S; p_SBq x F_S],   F_S = R_WS^T F_Bq_W

    (``W_G`` the tool's weight, :meth:`ToolGravityModel.gravity_wrench_S`, no bias).

    State, one discrete group: ``[p_{k-1} (3), p_k (3), R_{k-1} (9, row-major), the axis (3)
    and angle (1) of R_k R_{k-1}^T, t_k, d (3), u (3), limited_cycles]``;
    ``correction_applied`` is ``d`` and ``limited_cycles`` counts the cycles a limit bound.
    At t = 0 both targets are ``X_WT0 * translation(initial_correction)`` and the TCP is at
    rest there.

    The outputs of a step share one computation of the motion (kept while the time and the
    state are those it was made for) and publish the same list objects, only the tool's
    entry replaced.
    """

    def __init__(self, X_WT0: RigidTransform, X_ST: RigidTransform, *, tool_body_index,
                 measuring_joint_index, num_bodies: int, num_joints: int,
                 gravity: ToolGravityModel, period: float, max_correction_m: float,
                 max_acceleration: float, initial_correction=(0.0, 0.0, 0.0)):
        super().__init__()
        self._body = int(tool_body_index)
        self._joint = int(measuring_joint_index)
        self._n_bodies = int(num_bodies)
        self._n_joints = int(num_joints)
        if not (0 <= self._body < self._n_bodies and 0 <= self._joint < self._n_joints):
            raise ValueError(f"tool body {self._body} / measuring joint {self._joint} outside "
                             f"the plant's {self._n_bodies} bodies / {self._n_joints} joints")
        self._X_TS = X_ST.inverse()
        self._gravity = gravity
        self._period = float(period)
        self._max_step = float(max_correction_m)
        self._a_max = float(max_acceleration)
        d0 = np.asarray(initial_correction, dtype=float)
        X0 = X_WT0 @ RigidTransform(p=d0)
        p0 = list(X0.translation())
        # The published lists (set_value copies them out): one entry each is the tool's.
        self._poses = [RigidTransform()] * self._n_bodies
        self._vels = [zero_spatial_velocity()] * self._n_bodies
        self._accs = [zero_spatial_acceleration()] * self._n_bodies
        self._reactions = [SpatialForce(np.zeros(3), np.zeros(3))] * self._n_joints
        self._last = None  # the last step's _Motion
        self._R_last = (None, None)  # the last R_WS (row-major) and its RotationMatrix
        self._state = self.DeclareDiscreteState(np.array(
            p0 + p0 + list(X0.rotation().matrix().ravel()) + [0.0, 0.0, 1.0, 0.0]
            + [-self._period] + list(d0) + [0.0] * 3 + [0.0]))
        self._nominal_port = self.DeclareAbstractInputPort(
            "X_WT_nominal", AbstractValue.Make(RigidTransform()))
        self._correction_port = self.DeclareVectorInputPort("correction_T", 3)
        self._applied_port = self.DeclareAbstractInputPort(
            "applied_spatial_force", AbstractValue.Make([ExternallyAppliedSpatialForce()]))
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        # The tool's motion at t is computed from the state and the time only (plain floats,
        # in each output: a cache entry would cost a callback more), so that the contact fed
        # from it and fed back as applied force closes no loop.
        dep = {self.xd_ticket(), self.time_ticket()}
        R_TS = X_ST.inverse().rotation().matrix()
        self._R_TS = None if np.array_equal(R_TS, np.eye(3)) else R_TS
        self._p_TS = X_ST.inverse().translation().tolist()
        self._poses_port = self.DeclareAbstractOutputPort(
            "body_poses", lambda: AbstractValue.Make([RigidTransform()] * self._n_bodies),
            self._calc_poses, prerequisites_of_calc=dep)
        self._vel_port = self.DeclareAbstractOutputPort(
            "body_spatial_velocities",
            lambda: AbstractValue.Make([zero_spatial_velocity()] * self._n_bodies),
            self._calc_velocities, prerequisites_of_calc=dep)
        self._acc_port = self.DeclareAbstractOutputPort(
            "body_spatial_accelerations",
            lambda: AbstractValue.Make([zero_spatial_acceleration()] * self._n_bodies),
            self._calc_accelerations, prerequisites_of_calc={self.nothing_ticket()})
        self._reaction_port = self.DeclareAbstractOutputPort(
            "reaction_forces",
            lambda: AbstractValue.Make([SpatialForce(np.zeros(3), np.zeros(3))]
                                       * self._n_joints),
            self._calc_reaction,
            prerequisites_of_calc=dep | {self.input_port_ticket(self._applied_port.get_index())})
        self._correction_out = self.DeclareVectorOutputPort(
            "correction_applied", 3,
            lambda c, o: o.SetFromVector(c.get_discrete_state(self._state).value()[20:23]),
            prerequisites_of_calc={self.xd_ticket()})
        self._limited_port = self.DeclareVectorOutputPort(
            "limited_cycles", 1,
            lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._state).value()[26]),
            prerequisites_of_calc={self.xd_ticket()})

    # Port getters, named as the plant's and the robot interface's.
    def get_X_WT_nominal_input_port(self):
        return self._nominal_port

    def get_correction_T_input_port(self):
        return self._correction_port

    def get_applied_spatial_force_input_port(self):
        return self._applied_port

    def get_body_poses_output_port(self):
        return self._poses_port

    def get_body_spatial_velocities_output_port(self):
        return self._vel_port

    def get_body_spatial_accelerations_output_port(self):
        return self._acc_port

    def get_reaction_forces_output_port(self):
        return self._reaction_port

    def get_correction_applied_output_port(self):
        return self._correction_out

    def get_limited_cycles_output_port(self):
        return self._limited_port

    def _update(self, context, discrete_state):
        s = context.get_discrete_state(self._state).value()
        request = self._correction_port.Eval(context)
        t = context.get_time()
        if not np.isfinite(request).all():
            raise RuntimeError(f"robot interface: the requested correction is not finite at "
                               f"t = {t:.3f} s ({request.tolist()} m)")
        d, u, limited = limit_correction_step(request, s[20:23], s[23:26], self._period,
                                              self._max_step, self._a_max)
        # X_k = X_WT_nominal * translation(d): its position and the nominal's orientation
        # (RigidTransform(p=d) would cost 9 us of overload resolution).
        X_n = self._nominal_port.Eval(context)
        R_a = np.array(_ramp_rotation(s.tolist(), 1.0)).reshape(3, 3)  # the last ramp's end
        R_b = X_n.rotation().matrix()
        aa = RotationMatrix(R_b @ R_a.T).ToAngleAxis()
        new = s.copy()
        new[0:3] = s[3:6]
        new[3:6] = X_n.multiply(d)
        new[6:15] = R_a.ravel()
        new[15:18] = aa.axis()
        new[18] = aa.angle()
        new[19] = t
        new[20:23] = d
        new[23:26] = u
        new[26] = s[26] + limited
        discrete_state.get_mutable_vector(self._state).SetFromVector(new)

    def _motion(self, context) -> _Motion:
        """The tool body's motion at the context's time, computed once a step: every output
        of the step reads this (a pure function of the state and the time, kept while both
        are the same; a cache entry would cost a callback more)."""
        t = context.get_time()
        s = context.get_discrete_state(self._state).value().tolist()
        m = self._last
        if m is not None and m.t == t and m.state == s:
            return m
        frac = (t - s[19]) / self._period
        frac = 0.0 if frac < 0.0 else 1.0 if frac > 1.0 else frac
        p = [s[i] + frac * (s[3 + i] - s[i]) for i in range(3)]
        R = _ramp_rotation(s, frac)  # R_WT, row-major
        q0, q1, q2 = self._p_TS
        # r = R_WT p_TS: S's origin from the TCP, in W.
        r0 = R[0] * q0 + R[1] * q1 + R[2] * q2
        r1 = R[3] * q0 + R[4] * q1 + R[5] * q2
        r2 = R[6] * q0 + R[7] * q1 + R[8] * q2
        p_WS = np.array([p[0] + R[0] * q0 + R[1] * q1 + R[2] * q2,
                         p[1] + R[3] * q0 + R[4] * q1 + R[5] * q2,
                         p[2] + R[6] * q0 + R[7] * q1 + R[8] * q2])
        m = self._last = _Motion(t, s, self._R_WS(R), p_WS, (r0, r1, r2))
        return m

    def _R_WS(self, R: list) -> list:
        if self._R_TS is None:
            return R
        return (np.array(R).reshape(3, 3) @ self._R_TS).ravel().tolist()

    def _calc_poses(self, context, output):
        m = self._motion(context)
        if m.X_WS is None:
            # The orientation holds over a cycle without rotation: its RotationMatrix
            # (5 us to make) is made once.
            if self._R_last[0] != m.R_WS:
                self._R_last = (m.R_WS, RotationMatrix(np.array(m.R_WS).reshape(3, 3)))
            m.X_WS = RigidTransform(self._R_last[1], m.p_WS)
        self._poses[self._body] = m.X_WS
        output.set_value(self._poses)

    def _calc_velocities(self, context, output):
        m = self._motion(context)
        s, T = m.state, self._period
        # The ramp's rate holds until the next update (at its end too, as the arm's
        # set-point velocity does): events at t_k read it before the update.
        v0, v1, v2 = [(s[3 + i] - s[i]) / T for i in range(3)]
        g = s[18] / T
        w0, w1, w2 = s[15] * g, s[16] * g, s[17] * g
        # The tool body's origin S moves with v_T + w x r, r = R_WT p_TS (rigid body).
        r0, r1, r2 = m.r
        self._vels[self._body] = SpatialVelocity(
            np.array([w0, w1, w2]),
            np.array([v0 + w1 * r2 - w2 * r1, v1 + w2 * r0 - w0 * r2, v2 + w0 * r1 - w1 * r0]))
        output.set_value(self._vels)

    def _calc_accelerations(self, context, output):
        output.set_value(self._accs)

    def _calc_reaction(self, context, output):
        R = self._motion(context).R_WS  # row-major
        w = self._gravity.gravity_wrench_S([R[0:3], R[3:6], R[6:9]]).tolist()
        for f in self._applied_port.Eval(context):
            if int(f.body_index) != self._body:
                continue
            F0, F1, F2 = f.F_Bq_W.translational().tolist()
            t0, t1, t2 = f.F_Bq_W.rotational().tolist()
            # R_WS^T times the force and the torque: S's axes are the columns of R_WS
            F_S = [R[0] * F0 + R[3] * F1 + R[6] * F2, R[1] * F0 + R[4] * F1 + R[7] * F2,
                   R[2] * F0 + R[5] * F1 + R[8] * F2]
            t_S = [R[0] * t0 + R[3] * t1 + R[6] * t2, R[1] * t0 + R[4] * t1 + R[7] * t2,
                   R[2] * t0 + R[5] * t1 + R[8] * t2]
            q0, q1, q2 = f.p_BoBq_B.tolist()
            w = [w[0] + F_S[0], w[1] + F_S[1], w[2] + F_S[2],
                 w[3] + t_S[0] + q1 * F_S[2] - q2 * F_S[1],
                 w[4] + t_S[1] + q2 * F_S[0] - q0 * F_S[2],
                 w[5] + t_S[2] + q0 * F_S[1] - q1 * F_S[0]]
        self._reactions[self._joint] = SpatialForce(np.array([-w[3], -w[4], -w[5]]),
                                                    np.array([-w[0], -w[1], -w[2]]))
        output.set_value(self._reactions)


class _Motion:
    """The tool's motion at one time and state: R_WS (row-major list), p_WS, r = R_WT p_TS,
    and the pose built from them when first asked for."""

    __slots__ = ("t", "state", "R_WS", "p_WS", "r", "X_WS")

    def __init__(self, t, state, R_WS, p_WS, r):
        self.t, self.state, self.R_WS, self.p_WS, self.r = t, state, R_WS, p_WS, r
        self.X_WS = None


def _ramp_rotation(s: list, frac: float) -> list:
    """``exp(frac angle [k]x) R_a`` (Rodrigues, plain floats, row-major), the ramp's
    orientation at ``frac``; ``s`` the state as a list."""
    R_a = s[6:15]
    theta = frac * s[18]
    if theta == 0.0:
        return R_a
    k0, k1, k2 = s[15], s[16], s[17]
    c, sn = math.cos(theta), math.sin(theta)
    C = 1.0 - c
    E = [c + C * k0 * k0, C * k0 * k1 - sn * k2, C * k0 * k2 + sn * k1,
         C * k1 * k0 + sn * k2, c + C * k1 * k1, C * k1 * k2 - sn * k0,
         C * k2 * k0 - sn * k1, C * k2 * k1 + sn * k0, c + C * k2 * k2]
    return [E[3 * i] * R_a[j] + E[3 * i + 1] * R_a[3 + j] + E[3 * i + 2] * R_a[6 + j]
            for i in range(3) for j in range(3)]
