"""Drake systems of the grinding cell: F/T sensor, 3-D contact, tool-axis target, robot interface.

Frames (monogram notation): W world (= robot base B), S the F/T sensor's
measuring frame (the child frame of the measuring weld, on the tool body; +z
along the tool axis, pointing into the workpiece), T the TCP on the wheel face.
A wrench is ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (force first, as F/T sensors report).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsParameters,
    DifferentialInverseKinematicsStatus,
    DoDifferentialInverseKinematics,
)
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_grind.config import FTSensorConfig, SurfaceConfig, SweepConfig

__all__ = [
    "measure_tool",
    "FTSensor",
    "EnvironmentSpring3D",
    "SurfaceGeometry",
    "ToolAxisTarget",
    "RobotInterface",
    "kuka_abc_from_rotation",
]


def kuka_abc_from_rotation(R: RotationMatrix) -> tuple[float, float, float]:
    """KUKA ``(A, B, C)`` of ``R = Rz(A) Ry(B) Rx(C)`` in radians (Drake's yaw, pitch, roll)."""
    rpy = RollPitchYaw(R)
    return rpy.yaw_angle(), rpy.pitch_angle(), rpy.roll_angle()


def _schedule(t: float, base: float, steps) -> float:
    value = base
    for s in steps:
        if t >= s.time:
            value = s.value
    return value


class FTSensor(LeafSystem):
    """A 6-axis force/torque sensor at the measuring weld.

    .. pydrake_system::

        name: FTSensor
        input_ports:
        - reaction_forces
        - noise
        - body_poses (with imu)
        - body_spatial_velocities (with imu)
        - body_spatial_accelerations (with imu)
        output_ports:
        - wrench_measured
        - wrench_true
        - saturated
        - acceleration_S (with imu)

    ``wrench_true`` is the wrench the tool exerts on the sensor, ``-F_CJc_Jc``
    of the plant's reaction force at the measuring joint (child = tool body,
    ``Jc`` = S), as ``[f_S; tau_S]``, no instrument effects. Every
    ``1 / rate_hz`` seconds (and at initialisation) the instrument samples it::

        raw  = true + bias + std * noise         (noise: standard normal input)
        y    = y + alpha (raw - y)                (low-pass, alpha = 1 - exp(-2 pi f_c / rate))
        y_q  = resolution * round(y / resolution) (quantisation)
        out  = clip(y_q, -range, +range)          (saturation; flag set while clipped)

    State: ``[out (6), y (6), saturated (1), a_S (3)]``. ``wrench_measured`` and
    ``saturated`` are functions of the state (held between samples).

    With ``imu_body_index`` (the tool body, whose frame is S) the sensor also
    samples, at the same instants, the acceleration of the point ``imu_point_S``
    (the tool's centre of mass) expressed in S, gravity not included
    (``acceleration_S``, m/s^2): an F/T sensor's built-in IMU, its reading
    carried to that point by rigid-body kinematics
    (``a_P = a_So + alpha x r + omega x (omega x r)``). It serves inertia
    compensation.
    """

    def __init__(self, config: FTSensorConfig, measuring_joint_index, imu_body_index=None,
                 imu_point_S=(0.0, 0.0, 0.0)):
        super().__init__()
        config.validate()
        self._config = config
        self._joint = int(measuring_joint_index)
        T = 1.0 / config.rate_hz
        self._alpha = (1.0 - math.exp(-2.0 * math.pi * config.lowpass_hz * T)
                       if config.lowpass_hz > 0 else 1.0)
        self._bias = np.array(list(config.force_bias_N) + list(config.torque_bias_Nm))
        self._std = np.array([config.force_noise_std_N] * 3 + [config.torque_noise_std_Nm] * 3)
        self._res = np.array([config.force_resolution_N] * 3 + [config.torque_resolution_Nm] * 3)
        self._range = np.array([config.force_range_N] * 3 + [config.torque_range_Nm] * 3)
        self._reaction_port = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()]))
        self._noise_port = self.DeclareVectorInputPort("noise", 6)
        self._imu = None if imu_body_index is None else int(imu_body_index)
        if self._imu is not None:
            self._imu_point_S = np.asarray(imu_point_S, dtype=float)
            self._poses_port = self.DeclareAbstractInputPort(
                "body_poses", AbstractValue.Make([RigidTransform()]))
            self._vel_port = self.DeclareAbstractInputPort(
                "body_spatial_velocities", AbstractValue.Make([_zero_spatial_velocity()]))
            self._acc_port = self.DeclareAbstractInputPort(
                "body_spatial_accelerations",
                AbstractValue.Make([_zero_spatial_acceleration()]))
        self._state = self.DeclareDiscreteState(16)
        self.DeclarePeriodicDiscreteUpdateEvent(T, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        xd = {self.xd_ticket()}
        self._measured_port = self.DeclareVectorOutputPort(
            "wrench_measured", 6, self._calc_measured, prerequisites_of_calc=xd)
        self._true_port = self.DeclareVectorOutputPort("wrench_true", 6, self._calc_true)
        self._saturated_port = self.DeclareVectorOutputPort(
            "saturated", 1, self._calc_saturated, prerequisites_of_calc=xd)
        if self._imu is not None:
            self._accel_out = self.DeclareVectorOutputPort(
                "acceleration_S", 3,
                lambda c, o: o.SetFromVector(c.get_discrete_state(self._state).value()[13:16]),
                prerequisites_of_calc=xd)

    def get_reaction_forces_input_port(self):
        return self._reaction_port

    def get_noise_input_port(self):
        return self._noise_port

    def get_wrench_measured_output_port(self):
        return self._measured_port

    def get_wrench_true_output_port(self):
        return self._true_port

    def get_saturated_output_port(self):
        return self._saturated_port

    def get_body_poses_input_port(self):
        return self._poses_port

    def get_body_spatial_velocities_input_port(self):
        return self._vel_port

    def get_body_spatial_accelerations_input_port(self):
        return self._acc_port

    def get_acceleration_S_output_port(self):
        return self._accel_out

    @property
    def config(self) -> FTSensorConfig:
        return self._config

    def _true_wrench(self, context) -> np.ndarray:
        F = self._reaction_port.Eval(context)[self._joint]  # on the tool, at S, in S
        f = F.translational()
        tau = F.rotational()
        return np.array([-f[0], -f[1], -f[2], -tau[0], -tau[1], -tau[2]])

    def _update(self, context, discrete_state):
        true = self._true_wrench(context)
        raw = true + self._bias
        if self._std.any():
            raw = raw + self._std * self._noise_port.Eval(context)
        y_prev = context.get_discrete_state(self._state).value()[6:12]
        y = y_prev + self._alpha * (raw - y_prev) if self._alpha < 1.0 else raw
        q = y
        if self._res.any():
            res = np.where(self._res > 0, self._res, 1.0)
            q = np.where(self._res > 0, np.round(y / res) * res, y)
        out = np.clip(q, -self._range, self._range)
        saturated = float(np.any(np.abs(q) > self._range))
        if self._imu is not None:
            R = self._poses_port.Eval(context)[self._imu].rotation().matrix()
            A = self._acc_port.Eval(context)[self._imu]
            w = self._vel_port.Eval(context)[self._imu].rotational()
            r = R @ self._imu_point_S
            a_W = A.translational() + _cross(A.rotational(), r) + _cross(w, _cross(w, r))
            a_S = R.T @ a_W
        else:
            a_S = (0.0, 0.0, 0.0)
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            np.concatenate([out, y, [saturated], a_S]))

    def _calc_measured(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state).value()[:6])

    def _calc_true(self, context, output):
        output.SetFromVector(self._true_wrench(context))

    def _calc_saturated(self, context, output):
        output.SetAtIndex(0, context.get_discrete_state(self._state).value()[12])


class SurfaceGeometry:
    """Where the workpiece surface is, and the penetration of points into it.

    The surface is placed along the nominal start axis ``z0`` (unit, pointing
    into the workpiece) from the TCP's start point ``p0``: the plate's plane
    passes through ``p0 + x_e z0`` with outward normal ``-z0``; the concave
    cylinder's axis runs along ``x0`` through ``p0 - (R - x_e) z0``, the tool
    inside it. A change of ``x_e`` translates the surface along ``z0``.
    """

    def __init__(self, config: SurfaceConfig, p0, x0, z0):
        self.kind = config.kind
        self.R = config.radius
        self.p0 = np.asarray(p0, dtype=float)
        self.x0 = np.asarray(x0, dtype=float)
        self.z0 = np.asarray(z0, dtype=float)
        self.x_e0 = config.x_e

    def penetration(self, points: np.ndarray, x_e: float):
        """Penetration depth (m, > 0 inside) and outward unit normal of each point (N x 3).

        For the plate the normals are all ``-z0`` and a (3,) array is returned.
        """
        if self.kind == "plate":
            depth = points @ self.z0 - (self.p0 @ self.z0 + x_e)
            return depth, -self.z0
        c = self.p0 - (self.R - x_e) * self.z0
        rel = points - c
        perp = rel - np.outer(rel @ self.x0, self.x0)
        r = np.sqrt(np.einsum("ij,ij->i", perp, perp))
        depth = r - self.R
        normals = -perp / np.maximum(r, 1e-12)[:, None]
        return depth, normals

    def surface_point(self, x_e: float, angle: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """A point on the surface and its outward normal, at ``angle`` (rad) around the
        cylinder axis from the start (plate: the point below the start)."""
        if self.kind == "plate":
            return self.p0 + x_e * self.z0, -self.z0
        c = self.p0 - (self.R - x_e) * self.z0
        radial = _rotate(self.z0, self.x0, angle)
        return c + self.R * radial, -radial


def _cross(a, b) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross costs ~15 us a call; this ~1 us)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues rotation of v about the unit axis."""
    c, s = math.cos(angle), math.sin(angle)
    return v * c + _cross(axis, v) * s + axis * (axis @ v) * (1 - c)


class EnvironmentSpring3D(LeafSystem):
    """Contact of the bowl wheel's face with the workpiece surface, applied to the tool body.

    .. pydrake_system::

        name: EnvironmentSpring3D
        input_ports:
        - body_poses
        - body_spatial_velocities
        output_ports:
        - applied_spatial_force
        - contact_force_W
        - contact_force_S
        - normal_force
        - surface

    ``rim_points`` points on the wheel's outer rim and its centre are tested
    against the surface (:class:`SurfaceGeometry`, scheduled ``x_e(t)``).
    With ``d`` the deepest penetration::

        f_n = max(k_e(t) d + b_e d', 0)                if d > 0, else 0
        F   = f_n n - mu f_n v_t / max(|v_t|, eps)     (on the tool, world frame)

    applied at the penetration-weighted centroid of the penetrating points,
    ``n`` the surface's outward normal there and ``v_t`` the tangential
    velocity of that point. ``contact_force_S`` is ``F`` expressed in the
    tool (sensor) frame S, for comparison with the compensated sensor;
    ``surface`` is ``[k_e(t), x_e(t)]``. One cache entry serves all outputs.
    """

    def __init__(self, config: SurfaceConfig, geometry: SurfaceGeometry, tool_body_index,
                 X_ST: RigidTransform, wheel_outer_radius: float):
        super().__init__()
        config.validate()
        self._config = config
        self._geometry = geometry
        self._body = tool_body_index
        self._X_ST = X_ST
        n = config.rim_points
        th = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
        rim_T = np.column_stack([wheel_outer_radius * np.cos(th),
                                 wheel_outer_radius * np.sin(th), np.zeros(n)])
        pts_T = np.vstack([[0.0, 0.0, 0.0], rim_T])
        self._pts_S = (X_ST.rotation().matrix() @ pts_T.T).T + X_ST.translation()
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self._vel_port = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([_zero_spatial_velocity()]))
        self._cache = self.DeclareCacheEntry(
            "contact", ValueProducer(allocate=AbstractValue.Make(_NO_CONTACT).Clone,
                                     calc=self._calc_contact),
            prerequisites_of_calc={self.all_input_ports_ticket(), self.time_ticket()})
        self._force_port = self.DeclareAbstractOutputPort(
            "applied_spatial_force", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_applied, prerequisites_of_calc={self._cache.ticket()})
        dep = {self._cache.ticket()}
        self._fw_port = self.DeclareVectorOutputPort(
            "contact_force_W", 3, lambda c, o: o.SetFromVector(self._contact(c)["F_W"]),
            prerequisites_of_calc=dep)
        self._fs_port = self.DeclareVectorOutputPort(
            "contact_force_S", 3, lambda c, o: o.SetFromVector(self._contact(c)["F_S"]),
            prerequisites_of_calc=dep)
        self._fn_port = self.DeclareVectorOutputPort(
            "normal_force", 1, lambda c, o: o.SetAtIndex(0, self._contact(c)["f_n"]),
            prerequisites_of_calc=dep)
        self._surface_port = self.DeclareVectorOutputPort(
            "surface", 2, self._calc_surface, prerequisites_of_calc={self.time_ticket()})

    def get_body_poses_input_port(self):
        return self._poses_port

    def get_body_spatial_velocities_input_port(self):
        return self._vel_port

    def get_applied_spatial_force_output_port(self):
        return self._force_port

    def get_contact_force_W_output_port(self):
        return self._fw_port

    def get_contact_force_S_output_port(self):
        return self._fs_port

    def get_normal_force_output_port(self):
        return self._fn_port

    def get_surface_output_port(self):
        return self._surface_port

    def _scheduled(self, t):
        cfg = self._config
        return _schedule(t, cfg.k_e, cfg.k_e_steps), _schedule(t, cfg.x_e, cfg.x_e_steps)

    def _contact(self, context) -> dict:
        return self._cache.Eval(context)

    def _penetration(self, context, pts_W, x_e):
        """Depth and outward normals of the wheel's test points (subclasses may override)."""
        return self._geometry.penetration(pts_W, x_e)

    def _calc_contact(self, context, abstract_value):
        k_e, x_e = self._scheduled(context.get_time())
        X_WS = self._poses_port.Eval(context)[int(self._body)]
        R_WS = X_WS.rotation().matrix()
        p_WS = X_WS.translation()
        pts_W = self._pts_S @ R_WS.T + p_WS
        depth, normals = self._penetration(context, pts_W, x_e)
        d = float(depth.max())
        if d <= 0.0:
            abstract_value.set_value(_NO_CONTACT)
            return
        w = np.maximum(depth, 0.0)
        w_sum = float(w.sum())
        p_c = (w @ pts_W) / w_sum
        if normals.ndim == 1:
            n = normals
        else:
            n = (w @ normals) / w_sum
            n = n / math.sqrt(float(n @ n))
        V = self._vel_port.Eval(context)[int(self._body)]
        v_c = V.translational() + _cross(V.rotational(), p_c - p_WS)
        v_n = float(v_c @ n)  # > 0: moving out of the surface
        cfg = self._config
        f_n = max(k_e * d - cfg.b_e * v_n, 0.0)
        F = f_n * n
        if cfg.mu > 0.0 and f_n > 0.0:
            v_t = v_c - v_n * n
            speed = math.sqrt(float(v_t @ v_t))
            F = F - cfg.mu * f_n * v_t / max(speed, cfg.sliding_speed_eps)
        abstract_value.set_value({
            "f_n": f_n, "F_W": F, "F_S": R_WS.T @ F, "p_BoBq_B": R_WS.T @ (p_c - p_WS),
            "depth": d})

    def _calc_applied(self, context, output):
        c = self._contact(context)
        if c["f_n"] <= 0.0:
            output.set_value([])
            return
        f = ExternallyAppliedSpatialForce()
        f.body_index = self._body
        f.p_BoBq_B = c["p_BoBq_B"]
        f.F_Bq_W = SpatialForce(np.zeros(3), c["F_W"])
        output.set_value([f])

    def _calc_surface(self, context, output):
        k_e, x_e = self._scheduled(context.get_time())
        output.SetFromVector([k_e, x_e])


_NO_CONTACT = {"f_n": 0.0, "F_W": np.zeros(3), "F_S": np.zeros(3), "p_BoBq_B": np.zeros(3),
               "depth": 0.0}


def _zero_spatial_velocity():
    from pydrake.multibody.math import SpatialVelocity

    return SpatialVelocity(np.zeros(3), np.zeros(3))


def _zero_spatial_acceleration():
    from pydrake.multibody.math import SpatialAcceleration

    return SpatialAcceleration(np.zeros(3), np.zeros(3))


class ToolAxisTarget(LeafSystem):
    """The nominal TCP pose, the controller's offset along the tool axis, and what the
    robot controller reports (tool-axis position, sensor A/B/C).

    .. pydrake_system::

        name: ToolAxisTarget
        input_ports:
        - body_poses
        - position_command
        output_ports:
        - X_WT_nominal
        - correction_T
        - normal_position
        - sensor_abc

    With the nominal pose ``X_WTn(t)`` (the start pose, swept about the
    cylinder axis when a sweep is enabled; the robot's programmed path) and
    ``z_n`` its tool axis::

        correction_T = [0, 0, x_c]                        (x_c: position_command, m)
        x            = (p_WT - p_WTn(t)) . z_n            (normal_position, m)
        (A, B, C)    = KUKA angles of R_WS                (sensor_abc, rad)

    The robot interface moves the TCP to ``X_WTn(t)`` offset by the
    correction, expressed in the nominal tool frame (as an RSI correction is).

    where ``p_WT`` and ``R_WS`` come from the measured body poses (the robot's
    encoders). Stateless.
    """

    def __init__(self, X_WT0: RigidTransform, X_ST: RigidTransform, tool_body_index,
                 sweep: SweepConfig | None = None, sweep_axis_point=None, sweep_axis=None):
        super().__init__()
        self._X_WT0 = X_WT0
        self._X_ST = X_ST
        self._body = int(tool_body_index)
        self._sweep = sweep if (sweep is not None and sweep.enabled) else None
        if self._sweep is not None:
            self._axis_point = np.asarray(sweep_axis_point, dtype=float)
            self._axis = np.asarray(sweep_axis, dtype=float)
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self._cmd_port = self.DeclareVectorInputPort("position_command", 1)
        self._measured = self.DeclareCacheEntry(
            "measured", ValueProducer(allocate=AbstractValue.Make((0.0, (0.0, 0.0, 0.0))).Clone,
                                      calc=self._calc_measured),
            prerequisites_of_calc={self.input_port_ticket(self._poses_port.get_index()),
                                   self.time_ticket()})
        self._nominal_port = self.DeclareAbstractOutputPort(
            "X_WT_nominal", lambda: AbstractValue.Make(RigidTransform()), self._calc_nominal,
            prerequisites_of_calc={self.time_ticket()})
        self._correction_port = self.DeclareVectorOutputPort(
            "correction_T", 3,
            lambda c, o: o.SetFromVector([0.0, 0.0, self._cmd_port.Eval(c)[0]]))
        self._x_port = self.DeclareVectorOutputPort(
            "normal_position", 1, lambda c, o: o.SetAtIndex(0, self._measured.Eval(c)[0]),
            prerequisites_of_calc={self._measured.ticket()})
        self._abc_port = self.DeclareVectorOutputPort(
            "sensor_abc", 3, lambda c, o: o.SetFromVector(self._measured.Eval(c)[1]),
            prerequisites_of_calc={self._measured.ticket()})

    def get_body_poses_input_port(self):
        return self._poses_port

    def get_position_command_input_port(self):
        return self._cmd_port

    def get_X_WT_nominal_output_port(self):
        return self._nominal_port

    def get_correction_T_output_port(self):
        return self._correction_port

    def get_normal_position_output_port(self):
        return self._x_port

    def get_sensor_abc_output_port(self):
        return self._abc_port

    def sweep_angle(self, t: float) -> tuple[float, float]:
        """(angle about the sweep axis, roll about the tool axis) at time t, rad.

        0 until ``start_time``, then a cosine profile (zero velocity at both ends)
        to ``angle_deg`` and ``roll_deg`` over ``duration``, then held."""
        s = self._sweep
        if s is None:
            return 0.0, 0.0
        if t <= s.start_time:
            u = 0.0
        elif t >= s.start_time + s.duration:
            u = 1.0
        else:
            u = 0.5 - 0.5 * math.cos(math.pi * (t - s.start_time) / s.duration)
        return math.radians(s.angle_deg) * u, math.radians(s.roll_deg) * u

    def nominal_pose(self, t: float) -> RigidTransform:
        """The nominal TCP pose ``X_WTn(t)``."""
        if self._sweep is None:
            return self._X_WT0
        angle, roll = self.sweep_angle(t)
        R_sweep = RotationMatrix(_axis_angle_matrix(self._axis, angle))
        p = self._axis_point + R_sweep.matrix() @ (self._X_WT0.translation() - self._axis_point)
        R = R_sweep @ self._X_WT0.rotation() @ RotationMatrix.MakeZRotation(roll)
        return RigidTransform(R, p)

    def _calc_nominal(self, context, output):
        output.set_value(self.nominal_pose(context.get_time()))

    def _calc_measured(self, context, abstract_value):
        X_WS = self._poses_port.Eval(context)[self._body]
        abstract_value.set_value(
            measure_tool(X_WS, self._X_ST, self.nominal_pose(context.get_time()))[:2])


def measure_tool(X_WS: RigidTransform, X_ST: RigidTransform, X_WTn: RigidTransform):
    """What the robot controller reports of the tool, from the measured sensor pose.

    Returns ``(x, (A, B, C), p_WT)``: the TCP's offset along the nominal tool axis
    from the nominal pose ``X_WTn`` (m), the sensor frame's KUKA angles (rad)
    and the TCP position (m).
    """
    X_WT = X_WS @ X_ST
    p = X_WT.translation()
    x = float((p - X_WTn.translation()) @ X_WTn.rotation().col(2))
    return x, kuka_abc_from_rotation(X_WS.rotation()), p


def _axis_angle_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    C = 1 - c
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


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
        v_next    = DoDifferentialInverseKinematics(q_cmd, V, J(q_cmd))  (joint limits)
        q_cmd    <- q_cmd + dt v_next

    Output ``desired_state = [q_cmd - (1 - s) dt v_next, v_next]``, ``s`` the
    fraction of the current cycle elapsed (the set-point ramps from the previous
    command to the new one, as a robot's interpolator does), drives the plant's
    joint PD servos; ``actuation_feedforward = -tau_g(q_cmd)`` holds the payload's weight
    (as a KUKA controller does from the tool's load data), so that the servos
    track without a weight-induced offset. If DiffIK finds no solution, or the
    commanded TCP lags its target by more than ``tracking_error_limit`` (an unreachable target or a
    singularity), the update raises ``RuntimeError`` saying where and why.

    State: ``[q_cmd (n), v_next (n), d_prev (3), limited_cycles (1), u_ff (n),
    u_prev (3), t_update (1)]``. A
    private plant Context is used as scratch space for kinematics only (it
    holds nothing between updates).
    """

    def __init__(self, plant, arm_instance, tcp_frame, q0, *, period: float,
                 max_correction_m: float, max_acceleration: float,
                 tracking_error_limit_m: float):
        super().__init__()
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
        q0 = np.asarray(q0, dtype=float)
        plant.SetPositions(self._scratch, q0)
        u_ff0 = -plant.CalcGravityGeneralizedForces(self._scratch)
        self._state = self.DeclareDiscreteState(
            np.concatenate([q0, np.zeros(n), np.zeros(3), [0.0], u_ff0, np.zeros(3), [-period]]))
        self._nominal_port = self.DeclareAbstractInputPort(
            "X_WT_nominal", AbstractValue.Make(RigidTransform()))
        self._correction_port = self.DeclareVectorInputPort("correction_T", 3)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._update)
        xd = {self.xd_ticket()}
        self._desired_port = self.DeclareVectorOutputPort(
            "desired_state", 2 * n, self._calc_desired_state,
            prerequisites_of_calc={self.xd_ticket(), self.time_ticket()})
        self._tcp_port = self.DeclareVectorOutputPort(
            "correction_applied", 3,
            lambda c, o: o.SetFromVector(
                c.get_discrete_state(self._state).value()[2 * n:2 * n + 3]),
            prerequisites_of_calc=xd)
        self._limited_port = self.DeclareVectorOutputPort(
            "limited_cycles", 1,
            lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._state).value()[2 * n + 3]),
            prerequisites_of_calc=xd)
        self._ff_port = self.DeclareVectorOutputPort(
            "actuation_feedforward", n,
            lambda c, o: o.SetFromVector(
                c.get_discrete_state(self._state).value()[2 * n + 4:3 * n + 4]),
            prerequisites_of_calc=xd)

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
        n = self._n
        s = context.get_discrete_state(self._state).value()
        q, v = s[:n], s[n:2 * n]
        # Elapsed fraction since the last update (stored in the state), so that at an
        # update instant the plant sees the end of the old ramp, not its start.
        frac = min(max((context.get_time() - s[3 * n + 7]) / self._period, 0.0), 1.0)
        output.SetFromVector(np.concatenate([q - (1.0 - frac) * self._period * v, v]))

    def _update(self, context, discrete_state):
        n = self._n
        s = context.get_discrete_state(self._state).value()
        q = s[:n]
        d_prev = s[2 * n:2 * n + 3]
        limited = s[2 * n + 3]
        u_prev = s[3 * n + 4:3 * n + 7]
        X_nom = self._nominal_port.Eval(context)
        d, u, was_limited = self._limit_motion(self._correction_port.Eval(context), d_prev,
                                               u_prev)
        limited += was_limited
        X_des = X_nom @ RigidTransform(d)
        p_des = X_des.translation()
        plant, ctx = self._plant, self._scratch
        plant.SetPositions(ctx, q)
        X_cmd = plant.CalcRelativeTransform(ctx, plant.world_frame(), self._frame)
        R_err = X_des.rotation() @ X_cmd.rotation().inverse()
        aa = R_err.ToAngleAxis()
        w = aa.axis() * aa.angle() / self._period
        v = (p_des - X_cmd.translation()) / self._period
        J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kV, self._frame,
                                              np.zeros(3), plant.world_frame(),
                                              plant.world_frame())
        result = DoDifferentialInverseKinematics(q, np.zeros(n), np.concatenate([w, v]), J,
                                                 self._params)
        t = context.get_time()
        if result.status == DifferentialInverseKinematicsStatus.kNoSolutionFound:
            sv = np.linalg.svd(J, compute_uv=False)
            raise RuntimeError(
                f"robot interface: no joint motion reaches the TCP target at t = {t:.3f} s "
                f"(target p = {np.round(p_des, 4).tolist()} m; smallest singular value of "
                f"the Jacobian {sv[-1]:.2e}): the target is out of reach or at a singularity")
        v_next = np.asarray(result.joint_velocities).ravel()
        q_next = q + self._period * v_next
        plant.SetPositions(ctx, q_next)
        p_cmd = plant.CalcRelativeTransform(ctx, plant.world_frame(), self._frame).translation()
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
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            np.concatenate([q_next, v_next, d, [limited], u_ff, u, [t]]))

    def _limit_motion(self, p_goal, p_prev, v_prev):
        """Next applied correction under the interface's speed and acceleration limits."""
        dt = self._period
        step = p_goal - p_prev
        dist = math.sqrt(float(step @ step))
        v_want = step / dt
        speed_cap = min(self._max_step / dt, math.sqrt(2.0 * self._a_max * dist))
        limited = 0.0
        if dist / dt > speed_cap:
            v_want = step * (speed_cap / dist)
            limited = 1.0
        dv = v_want - v_prev
        dv_norm = math.sqrt(float(dv @ dv))
        if dv_norm > self._a_max * dt:
            v_want = v_prev + dv * (self._a_max * dt / dv_norm)
            limited = 1.0
        return p_prev + dt * v_want, v_want, limited
