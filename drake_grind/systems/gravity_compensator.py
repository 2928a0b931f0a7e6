"""Gravity (and inertia) compensation of the wrist F/T reading (paper Section 4.1).

The model and its conventions are :mod:`drake_grind.models.gravity`; this is the Drake
system that applies it at the sensor's rate.
"""

from __future__ import annotations

import math

from pydrake.systems.framework import LeafSystem

from drake_grind.models.gravity import (
    STANDARD_GRAVITY,
    ToolGravityModel,
    gravity_direction_from_abc,
)

__all__ = ["GravityCompensator"]


class GravityCompensator(LeafSystem):
    """Removes the tool's weight and the sensor bias from a raw F/T reading.

    .. pydrake_system::

        name: GravityCompensator
        input_ports:
        - wrench_measured
        - sensor_abc
        - tool_acceleration_S (with inertia)
        output_ports:
        - wrench_compensated
        - normal_force
        - sensor_zero

    Stateless, direct feedthrough, evaluated whenever an output is asked for
    (at the sensor's rate when fed by a sampled sensor)::

        g_S   = [sin B, -cos B sin C, -cos B cos C]        (gravity direction in S)
        W_G   = [G g_S, c x (G g_S)]
        W_e   = W_m - W_G - [b_F, b_T]                    (wrench_compensated, 6)
        f_n   = -W_e[2]                                    (normal_force, 1)

    ``wrench_measured`` is ``[Fx, Fy, Fz, Tx, Ty, Tz]`` in the sensor frame S
    (N, N m; the wrench the tool exerts on the sensor); ``sensor_abc`` is the
    robot's KUKA ``(A, B, C)``, rad, with ``R_BS = Rz(A) Ry(B) Rx(C)``.
    ``wrench_compensated`` is the wrench the workpiece exerts on the tool, in S;
    ``normal_force`` is compression positive (the tool axis +z points into the
    workpiece). The compensation is the calc of ``wrench_compensated`` (cached by
    Drake) and ``normal_force`` reads that cached value, so it runs once per input
    change, in two Python callbacks. Inertia of the tool is neglected (static model,
    as in the paper). A non-finite wrench sample (a sensor's NaN) passes through as NaN,
    for the safety supervisor to hold on it; a non-finite sensor angle or acceleration
    (the robot's own signals) raises ``ValueError`` naming the port and time.
    With ``model=None`` the reading passes through uncompensated (to show what
    compensation buys).

    ``sensor_zero`` is 1 while the raw wrench is exactly zero on every channel and the
    model carries a tool (``G > 0``), else 0: a sensor carrying the tool's weight cannot
    read that (a dead amplifier or a zeroed data stream can), and after compensation such
    a reading is minus the tool's weight, which moves with the pose; the safety
    supervisor holds on it and stops with ``sensor stuck (reads zero)``.

    With ``inertia=True`` (beyond the paper) an input ``tool_acceleration_S``
    (the tool's acceleration in S, m/s^2, gravity not included, e.g. from the
    accelerometer of a sensor with a built-in IMU) is declared and the tool's
    inertial force ``-m a`` and its moment ``c x (-m a)`` are removed too, with
    ``m = G / g0``: ``g_S`` above becomes ``g_S - a / g0``. Neglected: the
    difference between the acceleration at the sensor and at the centre of mass
    (``alpha x c + omega x (omega x c)``) and the rotational inertia
    (``I alpha + omega x I omega``), both small at grinding speeds.
    """

    def __init__(self, model: ToolGravityModel | None, *, inertia: bool = False):
        super().__init__()
        if model is not None and not isinstance(model, ToolGravityModel):
            raise ValueError("model must be a ToolGravityModel or None (no compensation), "
                             f"got {type(model).__name__}")
        self._model = model
        self._wrench_port = self.DeclareVectorInputPort("wrench_measured", 6)
        self._abc_port = self.DeclareVectorInputPort("sensor_abc", 3)
        self._inertia = bool(inertia)
        tickets = {self._wrench_port.ticket(), self._abc_port.ticket()}
        if self._inertia:
            self._accel_port = self.DeclareVectorInputPort("tool_acceleration_S", 3)
            tickets.add(self._accel_port.ticket())
        # The compensation runs in the wrench output's own calc (a Drake output port is
        # cached); normal_force reads that cached value. Two Python callbacks a sample.
        self._wrench_out = self.DeclareVectorOutputPort(
            "wrench_compensated", 6, self._calc_wrench, prerequisites_of_calc=tickets)
        self._normal_out = self.DeclareVectorOutputPort(
            "normal_force", 1, self._calc_normal,
            prerequisites_of_calc={self._wrench_out.cache_entry().ticket()})
        loaded = model is not None and model.weight > 0.0
        self._zero_out = self.DeclareVectorOutputPort(
            "sensor_zero", 1,
            (lambda c, o: o.SetAtIndex(0, float(not any(self._wrench_port.Eval(c).tolist()))))
            if loaded else (lambda c, o: o.SetAtIndex(0, 0.0)),
            prerequisites_of_calc={self._wrench_port.ticket()})

    # Port getters (Drake style: never reach a port by index).
    def get_wrench_measured_input_port(self):
        return self._wrench_port

    def get_sensor_abc_input_port(self):
        return self._abc_port

    def get_tool_acceleration_S_input_port(self):
        """Only with ``inertia=True``: the tool's centre-of-mass acceleration in S, m/s^2."""
        return self._accel_port

    def get_wrench_compensated_output_port(self):
        return self._wrench_out

    def get_normal_force_output_port(self):
        return self._normal_out

    def get_sensor_zero_output_port(self):
        """1 while the raw wrench is exactly zero on every channel with a tool on the
        sensor (``G > 0``), else 0."""
        return self._zero_out

    @property
    def model(self) -> ToolGravityModel | None:
        return self._model

    @staticmethod
    def _read_input(port, context) -> list[float]:
        vals = port.Eval(context).tolist()
        if not math.isfinite(sum(vals)):  # one test for all (a finite sum may overflow)
            for i, v in enumerate(vals):
                if not math.isfinite(v):
                    raise ValueError(f"input '{port.get_name()}'[{i}] is {v} at "
                                     f"t = {context.get_time():.6f} s; the input must be "
                                     "finite")
        return vals

    def _calc_wrench(self, context, output):
        w = self._wrench_port.Eval(context).tolist()  # NaN passes: the supervisor holds
        a, b, c = self._read_input(self._abc_port, context)
        if self._model is None:
            output.get_mutable_value()[:] = w
            return
        g = gravity_direction_from_abc(a, b, c)
        if self._inertia:
            # The sensor feels the tool's weight minus its inertia, m (g - a): the
            # "apparent gravity" direction is g_dir - a / g0 (what an accelerometer
            # in the sensor reads, with its sign flipped).
            ax, ay, az = self._read_input(self._accel_port, context)
            g = (g[0] - ax / STANDARD_GRAVITY, g[1] - ay / STANDARD_GRAVITY,
                 g[2] - az / STANDARD_GRAVITY)
        output.get_mutable_value()[:] = self._model.compensate_direction(w, g)

    def _calc_normal(self, context, output):
        output.SetAtIndex(0, -self._wrench_out.Eval(context)[2])
