"""Gravity (and inertia) compensation of the wrist F/T reading (paper Section 4.1).

The model and its conventions are :mod:`drake_grind.models.gravity`; this is the Drake
system that applies it at the sensor's rate.
"""

from __future__ import annotations

import math

from pydrake.symbolic import (
    Expression,
    MakeVectorVariable,
    cos,
    if_then_else,
    logical_and,
    sin,
)
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer, Multiplexer, SymbolicVectorSystem

from drake_grind.models.gravity import (
    STANDARD_GRAVITY,
    ToolGravityModel,
    gravity_direction_from_abc,
)

__all__ = ["GravityCompensator", "GravityCompensatorPython", "compensation_law"]


class GravityCompensatorPython(LeafSystem):
    """:class:`GravityCompensator`'s law in plain Python: the reference its C++ form is
    tested against. It raises on a non-finite sensor angle or acceleration.

    .. pydrake_system::

        name: GravityCompensatorPython
        input_ports:
        - wrench_measured
        - sensor_abc
        - tool_acceleration_S (with inertia)
        output_ports:
        - wrench_compensated
        - normal_force
        - sensor_zero

    The law, ports and conventions are :class:`GravityCompensator`'s. The compensation
    is the calc of ``wrench_compensated`` (cached by Drake) and ``normal_force`` reads
    that cached value: two Python callbacks a sample. A non-finite wrench sample passes
    through as NaN; a non-finite sensor angle or acceleration raises ``ValueError``
    naming the port and time.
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


def compensation_law(model: ToolGravityModel | None, w, abc, accel=None) -> list:
    """:class:`GravityCompensator`'s outputs as symbolic expressions.

    Parameters
    ----------
    model : ToolGravityModel or None
        What is removed (``None``: the reading passes uncompensated).
    w : sequence of Expression
        ``wrench_measured`` (6; N, N m).
    abc : sequence of Expression
        ``sensor_abc`` (3; rad).
    accel : sequence of Expression, optional
        ``tool_acceleration_S`` (3; m/s^2), with inertia compensation.

    Returns
    -------
    list of Expression
        ``[wrench_compensated (6), normal_force, sensor_zero]``, the formulas of
        :class:`GravityCompensator` (the model's own :meth:`ToolGravityModel.compensate_direction`
        applied to expressions).
    """
    if model is None:
        we, zero = list(w), 0.0
    else:
        _, b, c = abc
        cb = cos(b)
        g = (sin(b), -cb * sin(c), -cb * cos(c))  # gravity_direction_from_abc
        if accel is not None:
            g = tuple(g[i] - accel[i] / STANDARD_GRAVITY for i in range(3))
        we = model.compensate_direction(list(w), g)
        zero = 0.0
        if model.weight > 0.0:
            stuck = w[0] == 0.0
            for i in range(1, 6):
                stuck = logical_and(stuck, w[i] == 0.0)
            zero = if_then_else(stuck, 1.0, 0.0)
    out = list(we) + [-we[2], zero]
    return [e if isinstance(e, Expression) else Expression(e) for e in out]


class GravityCompensator(Diagram):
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
    workpiece). Inertia of the tool is neglected (static model, as in the paper).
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

    No Python callback: a Diagram of a Multiplexer, a ``SymbolicVectorSystem`` ``law``
    (:func:`compensation_law`; its one output is cached, so the compensation runs once
    per input change for all three outputs) and a Demultiplexer. A non-finite wrench
    sample (a sensor's NaN) passes through as NaN, for the safety supervisor to hold on
    it; so does a non-finite sensor angle or acceleration (the robot's own signals; the
    Python reference :class:`GravityCompensatorPython` raises on those instead).
    """

    def __init__(self, model: ToolGravityModel | None, *, inertia: bool = False):
        super().__init__()
        GravityCompensatorPython(model, inertia=inertia)  # the same checks of the arguments
        self._model = model
        self._inertia = bool(inertia)
        sizes = [6, 3] + ([3] if self._inertia else [])
        u = MakeVectorVariable(sum(sizes), "u")
        builder = DiagramBuilder()
        mux = builder.AddNamedSystem("inputs", Multiplexer(sizes))
        law = builder.AddNamedSystem("law", SymbolicVectorSystem(
            input=u, output=compensation_law(model, u[:6], u[6:9],
                                             u[9:12] if self._inertia else None)))
        split = builder.AddNamedSystem("outputs", Demultiplexer([6, 1, 1]))
        for k, name in enumerate(["wrench_measured", "sensor_abc", "tool_acceleration_S"]
                                 [:len(sizes)]):
            builder.ExportInput(mux.get_input_port(k), name)
        builder.Connect(mux.get_output_port(0), law.get_input_port())
        builder.Connect(law.get_output_port(), split.get_input_port())
        for k, name in enumerate(["wrench_compensated", "normal_force", "sensor_zero"]):
            builder.ExportOutput(split.get_output_port(k), name)
        builder.BuildInto(self)

    # Port getters (Drake style: never reach a port by index).
    def get_wrench_measured_input_port(self):
        return self.GetInputPort("wrench_measured")

    def get_sensor_abc_input_port(self):
        return self.GetInputPort("sensor_abc")

    def get_tool_acceleration_S_input_port(self):
        """Only with ``inertia=True``: the tool's centre-of-mass acceleration in S, m/s^2."""
        return self.GetInputPort("tool_acceleration_S")

    def get_wrench_compensated_output_port(self):
        return self.GetOutputPort("wrench_compensated")

    def get_normal_force_output_port(self):
        return self.GetOutputPort("normal_force")

    def get_sensor_zero_output_port(self):
        """1 while the raw wrench is exactly zero on every channel with a tool on the
        sensor (``G > 0``), else 0."""
        return self.GetOutputPort("sensor_zero")

    @property
    def model(self) -> ToolGravityModel | None:
        return self._model
