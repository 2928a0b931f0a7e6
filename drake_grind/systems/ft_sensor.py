"""The wrist F/T sensor: the reaction wrench at the measuring weld, as an instrument reads it.

Frames (monogram notation): W world (= robot base B), S the F/T sensor's measuring frame
(the child frame of the measuring weld, on the tool body; +z along the tool axis, into
the workpiece). A wrench is ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (force first, as F/T sensors
report).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex, SpatialInertia
from pydrake.symbolic import Expression, MakeVectorVariable, floor, if_then_else, logical_or
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (
    Adder,
    Demultiplexer,
    Multiplexer,
    SymbolicVectorSystem,
    ZeroOrderHold,
)
from pydrake.systems.sensors import Accelerometer

from drake_grind.config import FTSensorConfig
from drake_grind.models.faults import sensor_fault_state, sensor_faults
from drake_grind.systems._common import zero_spatial_acceleration, zero_spatial_velocity

__all__ = ["FTSensor", "FTSensorPython", "FTSensorReader"]


class FTSensorPython(LeafSystem):
    """The F/T sensor's instrument law in plain Python: the reference and the faulted path.

    :class:`FTSensor` builds this system when faults are scheduled (and the tests hold
    its C++ path to it); the law and the ports are :class:`FTSensor`'s.

    .. pydrake_system::

        name: FTSensorPython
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
        - sample_counter
        - acceleration_S (with imu)

    State, one discrete group each: ``wrench`` (``out``, 6), ``filter`` (``y``, 6),
    ``saturated`` (1), ``sample_counter`` (1) and, with the IMU, ``acceleration_S`` (3);
    the sampled outputs are those groups (``DeclareStateOutputPort``). The update is one
    Python callback a sample on plain floats (``round`` for the quantisation: half to
    even), with the injected faults (``faults``) of :class:`FTSensor`.
    """

    def __init__(self, config: FTSensorConfig, measuring_joint_index, imu_body_index=None,
                 imu_point_S=(0.0, 0.0, 0.0), *, faults=()):
        super().__init__()
        config.validate()
        self._config = config
        self._faults = sensor_faults(faults)
        self._joint = int(measuring_joint_index)
        T = 1.0 / config.rate_hz
        self._alpha = (1.0 - math.exp(-2.0 * math.pi * config.lowpass_hz * T)
                       if config.lowpass_hz > 0 else 1.0)
        # Per-axis constants as lists of floats: the update runs at the sensor's rate and
        # does its arithmetic on plain floats, element by element (tiny numpy calls would
        # dominate its cost), in the order of the formulas above.
        self._bias = [float(v) for v in list(config.force_bias_N) + list(config.torque_bias_Nm)]
        self._std = [float(config.force_noise_std_N)] * 3 + \
            [float(config.torque_noise_std_Nm)] * 3
        self._res = [float(config.force_resolution_N)] * 3 + \
            [float(config.torque_resolution_Nm)] * 3
        self._range = [float(config.force_range_N)] * 3 + [float(config.torque_range_Nm)] * 3
        self._noisy = any(v != 0.0 for v in self._std)
        self._quantised = any(v > 0.0 for v in self._res)
        self._reaction_port = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()]))
        self._noise_port = self.DeclareVectorInputPort("noise", 6)
        self._imu = None if imu_body_index is None else int(imu_body_index)
        if self._imu is not None:
            self._imu_point_S = np.asarray(imu_point_S, dtype=float)
            self._poses_port = self.DeclareAbstractInputPort(
                "body_poses", AbstractValue.Make([RigidTransform()]))
            self._vel_port = self.DeclareAbstractInputPort(
                "body_spatial_velocities", AbstractValue.Make([zero_spatial_velocity()]))
            self._acc_port = self.DeclareAbstractInputPort(
                "body_spatial_accelerations",
                AbstractValue.Make([zero_spatial_acceleration()]))
        # One discrete group per published signal, so that each output is its group.
        self._wrench = self.DeclareDiscreteState(6)
        self._filter = self.DeclareDiscreteState(6)
        self._saturated = self.DeclareDiscreteState(1)
        self._counter = self.DeclareDiscreteState(1)
        self._groups = [self._wrench, self._filter, self._saturated, self._counter]
        if self._imu is not None:
            self._accel = self.DeclareDiscreteState(3)
            self._groups.append(self._accel)
        self.DeclarePeriodicDiscreteUpdateEvent(T, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self._measured_port = self.DeclareStateOutputPort("wrench_measured", self._wrench)
        self._true_port = self.DeclareVectorOutputPort("wrench_true", 6, self._calc_true)
        self._saturated_port = self.DeclareStateOutputPort("saturated", self._saturated)
        self._counter_port = self.DeclareStateOutputPort("sample_counter", self._counter)
        if self._imu is not None:
            self._accel_out = self.DeclareStateOutputPort("acceleration_S", self._accel)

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

    def get_sample_counter_output_port(self):
        return self._counter_port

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

    def _true_wrench(self, context) -> list[float]:
        return _true_wrench(self._reaction_port.Eval(context)[self._joint])

    def _update(self, context, discrete_state):
        fault = (sensor_fault_state(self._faults, context.get_time()) if self._faults
                 else None)
        if fault is not None and (fault.stale or fault.dropout):
            # No new sample: every group holds (the counter stalls); a dropout reads zero.
            for group in self._groups:
                discrete_state.get_mutable_vector(group).SetFrom(
                    context.get_discrete_state(group))
            if fault.dropout:
                discrete_state.get_mutable_vector(self._wrench).SetZero()
            return
        bias = self._bias
        raw = self._true_wrench(context)
        raw = [raw[i] + bias[i] for i in range(6)]
        if self._noisy:
            std = self._std
            noise = self._noise_port.Eval(context).tolist()
            raw = [raw[i] + std[i] * noise[i] for i in range(6)]
        rng = self._range
        if fault is not None:
            raw[2] -= fault.normal_offset_N  # the normal force reading is -F_z
            if fault.noise_std_N > 0.0:
                raw[2] -= fault.noise_std_N * float(self._noise_port.Eval(context)[2])
            if fault.zeros or fault.nan:  # a dead channel: new samples, no information
                raw = [math.nan if fault.nan else 0.0] * 6
            if fault.force_range_N is not None:
                cap = fault.force_range_N
                rng = [r if r <= cap else cap for r in rng[:3]] + rng[3:]
        alpha = self._alpha
        dead = fault is not None and (fault.zeros or fault.nan)
        if alpha < 1.0 and not dead:
            y_prev = context.get_discrete_state(self._filter).value().tolist()
            y = [y_prev[i] + alpha * (raw[i] - y_prev[i]) for i in range(6)]
        else:
            y = raw
        q = _quantise(y, self._res) if self._quantised else y
        out = list(q)
        saturated = 0.0
        for i in range(6):  # clip to +-range, flag while clipped (NaN passes, unflagged)
            r = rng[i]
            if q[i] > r:
                out[i] = r
                saturated = saturated or float(i + 1)
            elif q[i] < -r:
                out[i] = -r
                saturated = saturated or float(i + 1)
        write = discrete_state.get_mutable_value  # a group's values, as a numpy view
        write(self._wrench)[:] = out
        if dead:  # a dead channel leaves the filter's memory as it was
            write(self._filter)[:] = context.get_discrete_state(self._filter).value()
        else:
            write(self._filter)[:] = y
        write(self._saturated)[0] = saturated
        write(self._counter)[0] = context.get_discrete_state().value(self._counter)[0] + 1.0
        if self._imu is not None:
            write(self._accel)[:] = self._imu_acceleration_S(context)

    def _imu_acceleration_S(self, context) -> np.ndarray:
        i = self._imu
        return _imu_acceleration_S(self._poses_port.Eval(context)[i],
                                   self._vel_port.Eval(context)[i],
                                   self._acc_port.Eval(context)[i], self._imu_point_S)

    def _calc_true(self, context, output):
        output.SetFromVector(self._true_wrench(context))


def _quantise(y: list[float], res: list[float]) -> list[float]:
    """``res * round(y / res)`` (half to even, as ``np.round``) where ``res > 0``."""
    out = list(y)
    for i, r in enumerate(res):
        if r > 0.0:
            t = y[i] / r
            # round() is exact and half-to-even; copysign keeps np.round's -0.0; a
            # non-finite value passes through as np.round leaves it.
            out[i] = (math.copysign(round(t), t) if t - t == 0.0 else t) * r
    return out


def _true_wrench(F) -> list[float]:
    """``wrench_true`` from the reaction force ``F_CJc_Jc`` at the measuring joint: on the
    tool, at S, in S (``get_coeffs()`` is ``[torque; force]``)."""
    t0, t1, t2, f0, f1, f2 = F.get_coeffs().tolist()
    return [-f0, -f1, -f2, -t0, -t1, -t2]


def _imu_acceleration_S(X, V, A, point_S) -> np.ndarray:
    """``a_P`` in S from the tool body's pose, spatial velocity and acceleration in W. The
    two 3x3 products stay in numpy (its BLAS rounds them as before); the cross products
    are plain floats."""
    R = X.rotation().matrix()
    al0, al1, al2, a0, a1, a2 = A.get_coeffs().tolist()
    w0, w1, w2 = V.rotational().tolist()
    r0, r1, r2 = (R @ point_S).tolist()
    # alpha x r
    c0, c1, c2 = al1 * r2 - al2 * r1, al2 * r0 - al0 * r2, al0 * r1 - al1 * r0
    # w x (w x r)
    u0, u1, u2 = w1 * r2 - w2 * r1, w2 * r0 - w0 * r2, w0 * r1 - w1 * r0
    e0, e1, e2 = w1 * u2 - w2 * u1, w2 * u0 - w0 * u2, w0 * u1 - w1 * u0
    return R.T @ np.array([a0 + c0 + e0, a1 + c1 + e1, a2 + c2 + e2])


class FTSensorReader(LeafSystem):
    """Reads the measuring joint's reaction force from the plant's list, once per step,
    and takes the sensor's sample at initialisation.

    .. pydrake_system::

        name: FTSensorReader
        input_ports:
        - reaction_forces
        - noise
        - acceleration_S (with imu)
        output_ports:
        - wrench_true
        - initial_sample
        - initial_sample_negated

    ``wrench_true`` (6: N, N m; :class:`FTSensor`) is one Python callback, cached by
    Drake, so the list is read once per step (at the sensor's samples, when nothing
    else asks for it).

    The reader also holds the sample at initialisation, ``s0 = f(u(0), 0)``: the
    instrument law (``initial_law``: its expressions in ``u = [wrench_true;
    acceleration_S; noise]`` from a zero previous sample, :func:`instrument_law`)
    evaluated by a ``SymbolicVectorSystem``, as :class:`FTSensor`'s C++ update evaluates
    it (a NaN passes). Its initialisation event (one Python callback a run, the only
    time ``noise`` and ``acceleration_S`` are read) sets the state groups
    ``initial_sample`` (``s0``) and ``initial_sample_negated`` (``-s0``), published
    without a callback.
    """

    def __init__(self, measuring_joint_index, initial_law, *, imu: bool = False):
        super().__init__()
        self._joint = int(measuring_joint_index)
        self._reaction_port = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()]))
        self._noise_port = self.DeclareVectorInputPort("noise", 6)
        self._accel_port = self.DeclareVectorInputPort("acceleration_S", 3) if imu else None
        self._true_port = self.DeclareVectorOutputPort("wrench_true", 6, self._calc_true)
        u_vars, exprs = initial_law
        self._law = SymbolicVectorSystem(input=u_vars, output=exprs)
        self._law_context = self._law.CreateDefaultContext()
        self._s0 = self.DeclareDiscreteState(len(exprs))
        self._s0_neg = self.DeclareDiscreteState(len(exprs))
        self.DeclareInitializationDiscreteUpdateEvent(self._initialise)
        self._s0_port = self.DeclareStateOutputPort("initial_sample", self._s0)
        self._s0_neg_port = self.DeclareStateOutputPort("initial_sample_negated", self._s0_neg)

    def get_reaction_forces_input_port(self):
        return self._reaction_port

    def get_noise_input_port(self):
        return self._noise_port

    def get_acceleration_S_input_port(self):
        return self._accel_port

    def get_wrench_true_output_port(self):
        return self._true_port

    def get_initial_sample_output_port(self):
        return self._s0_port

    def get_initial_sample_negated_output_port(self):
        return self._s0_neg_port

    def _calc_true(self, context, output):
        output.SetFromVector(_true_wrench(self._reaction_port.Eval(context)[self._joint]))

    def _initialise(self, context, discrete_state):
        u = [self._true_port.Eval(context)]
        if self._accel_port is not None:
            u.append(self._accel_port.Eval(context))
        u.append(self._noise_port.Eval(context))
        self._law.get_input_port().FixValue(self._law_context, np.concatenate(u))
        s0 = self._law.get_output_port().Eval(self._law_context)
        discrete_state.get_mutable_value(self._s0)[:] = s0
        discrete_state.get_mutable_value(self._s0_neg)[:] = -s0


def _body_with_index(index) -> tuple:
    """A placeholder ``RigidBody`` whose index is ``index`` (and the plant that owns it):
    Drake's ``Accelerometer`` takes a body only to read the body lists at its index."""
    plant = MultibodyPlant(0.0)
    for k in range(int(index)):
        plant.AddRigidBody(f"placeholder_{k}", SpatialInertia.SolidSphereWithMass(1.0, 0.1))
    return plant, plant.get_body(BodyIndex(int(index)))


def _round_half_even(t):
    """Symbolic ``round(t)``, ties to even, exact in floating point (as ``np.round``):
    ``t - floor(t)`` is exact, so ties are found exactly; a non-finite ``t`` passes
    (``NaN`` fails every comparison)."""
    fl = floor(t)
    d = t - fl
    odd = fl - 2.0 * floor(fl / 2.0)  # 1 for an odd integer, else 0 (exact)
    r = if_then_else(d > 0.5, fl + 1.0, if_then_else(d < 0.5, fl, fl + odd))
    return if_then_else(abs(t) < math.inf, r, t)


def instrument_law(sensor: FTSensorPython, reading, noise, prev):
    """The fault-free instrument update as symbolic expressions (the sample's 14 or 17).

    Parameters
    ----------
    sensor : FTSensorPython
        The reference system whose constants (bias, noise std, alpha, resolution, range)
        the law uses.
    reading : sequence of Expression
        ``[wrench_true (6); a_P in S (3, with the IMU)]``.
    noise : sequence of Expression
        The standard-normal noise input (6).
    prev : sequence of Expression or float
        The previous sample ``[out (6), y (6), saturated, counter, a_S (3)]``.

    Returns
    -------
    list of Expression
        The new sample, in the order of ``prev``: the formulas of :class:`FTSensor` in
        the order :class:`FTSensorPython` evaluates them.
    """
    s = sensor
    raw = [reading[i] + s._bias[i] for i in range(6)]
    if s._noisy:
        raw = [raw[i] + s._std[i] * noise[i] for i in range(6)]
    if s._alpha < 1.0:
        y = [prev[6 + i] + s._alpha * (raw[i] - prev[6 + i]) for i in range(6)]
    else:
        y = raw
    q = [_round_half_even(y[i] / s._res[i]) * s._res[i] if s._res[i] > 0.0 else y[i]
         for i in range(6)]
    out, saturated = [], Expression(0.0)
    for i in reversed(range(6)):  # the first clipped channel's code; NaN passes unflagged
        r = s._range[i]
        saturated = if_then_else(logical_or(q[i] > r, q[i] < -r), float(i + 1), saturated)
    for i in range(6):
        r = s._range[i]
        out.append(if_then_else(q[i] > r, r, if_then_else(q[i] < -r, -r, q[i])))
    new = out + y + [saturated, prev[13] + 1.0]
    if s._imu is not None:
        new += list(reading[6:9])
    return [e if isinstance(e, Expression) else Expression(e) for e in new]


class FTSensor(Diagram):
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
        - sample_counter
        - acceleration_S (with imu)

    ``wrench_true`` is the wrench the tool exerts on the sensor, ``-F_CJc_Jc``
    of the plant's reaction force at the measuring joint (child = tool body,
    ``Jc`` = S), as ``[f_S; tau_S]``, no instrument effects. Every
    ``1 / rate_hz`` seconds (and at initialisation) the instrument samples it::

        raw  = true + bias + std * noise         (noise: standard normal input)
        y    = y + alpha (raw - y)                (low-pass, alpha = 1 - exp(-2 pi f_c / rate))
        y_q  = resolution * round(y / resolution) (quantisation, ties to even)
        out  = clip(y_q, -range, +range)          (saturation; flagged while clipped)

    The sample is ``[out (6), y (6), saturated, counter, acceleration_S (3, with the
    IMU)]``: ``saturated`` is 0, or while clipped the first clipped channel of
    ``[F; tau]``, 1 to 6, as :data:`~drake_grind.systems.safety_supervisor.SATURATED_CHANNELS`
    names them (a NaN passes the clip unflagged); the counter advances with every new
    sample, as the sequence number of a real sensor's data stream does.
    ``wrench_measured``, ``saturated``, ``sample_counter`` and ``acceleration_S`` are
    held between samples and have no direct feedthrough.

    With no fault scheduled the update runs in C++, one Python callback a step: a
    Diagram of an :class:`FTSensorReader` (reads the reaction force from the plant's list,
    once a step; takes the sample at initialisation ``s0``), Drake's ``Accelerometer``
    (the IMU, reading the body lists in C++; placed on a placeholder body that carries
    ``imu_body_index``), a Multiplexer, a discrete ``SymbolicVectorSystem`` ``law`` (the
    formulas above, :func:`instrument_law`; its state ``x`` is the last periodic sample),
    and what is published, ``p = x + (s0 + z)`` (two Adders; ``z``, a ZeroOrderHold,
    latches ``-s0`` at the first periodic sample: ``p = s0`` until then, ``p = x``
    exactly after), split by a Demultiplexer. The rounding is written with ``floor`` and
    exact comparisons, ties to even like ``np.round`` (equal to it everywhere, the sign of
    a zero apart). With faults scheduled (``faults``) the sensor is an
    :class:`FTSensorPython` (the same law in Python, with the faults, one callback a
    sample that reads all four lists) inside this Diagram, with the same ports.

    Injected faults (``faults``, :class:`~drake_grind.config.FaultConfig`): ``spike``
    and ``bias_drift`` add to the normal force reading (``f_n = -F_z``, so ``F_z``
    decreases); ``saturation`` lowers the force range; ``stale`` repeats the last sample
    (reading and counter frozen); ``dropout`` reads zero with the counter stalled;
    ``zeros`` / ``nan`` read zero / NaN on every channel with new samples arriving;
    ``noise`` adds Gaussian noise to the normal force.

    With ``imu_body_index`` (the tool body, whose frame is S) the sensor also
    samples, at the same instants, the acceleration of the point ``imu_point_S``
    (the tool's centre of mass) expressed in S, gravity not included
    (``acceleration_S``, m/s^2): an F/T sensor's built-in IMU, its reading
    carried to that point by rigid-body kinematics
    (``a_P = a_So + alpha x r + omega x (omega x r)``). It serves inertia
    compensation.
    """

    def __init__(self, config: FTSensorConfig, measuring_joint_index, imu_body_index=None,
                 imu_point_S=(0.0, 0.0, 0.0), *, faults=()):
        super().__init__()
        reference = FTSensorPython(config, measuring_joint_index, imu_body_index,
                                   imu_point_S, faults=faults)
        self._config = reference.config
        imu = imu_body_index is not None
        outputs = ["wrench_measured", "wrench_true", "saturated", "sample_counter"] + \
            (["acceleration_S"] if imu else [])
        lists = ["reaction_forces"] + (["body_poses", "body_spatial_velocities",
                                        "body_spatial_accelerations"] if imu else [])
        builder = DiagramBuilder()
        if reference._faults:
            self.python_path = True  # the faulted path
            inner = builder.AddNamedSystem("instrument", reference)
            for name in lists + ["noise"]:
                builder.ExportInput(inner.GetInputPort(name), name)
            for name in outputs:
                builder.ExportOutput(inner.GetOutputPort(name), name)
        else:
            self.python_path = False
            self._build_law(builder, reference, measuring_joint_index, imu_body_index,
                            imu_point_S, lists, outputs)
        builder.BuildInto(self)

    def _build_law(self, builder, reference, joint, imu_body, point_S, lists, outputs):
        imu = imu_body is not None
        n_read = 9 if imu else 6  # [wrench_true; acceleration_S]
        n = 14 + (n_read - 6)
        T = 1.0 / reference.config.rate_hz
        u = MakeVectorVariable(n_read + 6, "u")
        d = MakeVectorVariable(n, "d")
        x = MakeVectorVariable(n, "x")
        reading, noise = u[:n_read], u[n_read:]
        reader = builder.AddNamedSystem("reader", FTSensorReader(
            joint, (u, instrument_law(reference, reading, noise, [0.0] * n)), imu=imu))
        # The published sample is p = x + d: d = s0 + (-s0 latched at the first periodic
        # sample) is s0 until then (x = 0) and exactly 0 after it (p = x).
        latch = builder.AddNamedSystem("latch", ZeroOrderHold(T, n))
        d_sum = builder.AddNamedSystem("initial_until_sampled", Adder(2, n))
        p_sum = builder.AddNamedSystem("published", Adder(2, n))
        mux = builder.AddNamedSystem("inputs", Multiplexer([6] + [3] * imu + [6, n]))
        law = builder.AddNamedSystem("law", SymbolicVectorSystem(
            state=x, input=np.concatenate([u, d]),
            dynamics=instrument_law(reference, reading, noise,
                                    [x[j] + d[j] for j in range(n)]),
            output=x, time_period=T))
        split = builder.AddNamedSystem("outputs", Demultiplexer([6, 6, 1, 1] + [3] * imu))
        builder.ExportInput(reader.get_reaction_forces_input_port(), "reaction_forces")
        builder.ExportInput(mux.get_input_port(1 + imu), "noise")
        builder.ConnectInput("noise", reader.get_noise_input_port())
        builder.ExportOutput(reader.get_wrench_true_output_port(), "wrench_true")
        builder.Connect(reader.get_wrench_true_output_port(), mux.get_input_port(0))
        if imu:  # Drake's accelerometer (C++) reads the body lists: a_P in S, no gravity
            self._placeholder_plant, body = _body_with_index(imu_body)
            accel = builder.AddNamedSystem("imu", Accelerometer(
                body, RigidTransform(np.asarray(point_S, dtype=float))))
            for name, port in (("body_poses", accel.get_body_poses_input_port()),
                               ("body_spatial_velocities", accel.get_body_velocities_input_port()),
                               ("body_spatial_accelerations",
                                accel.get_body_accelerations_input_port())):
                builder.ExportInput(port, name)
            builder.Connect(accel.get_measurement_output_port(), mux.get_input_port(1))
            builder.Connect(accel.get_measurement_output_port(),
                            reader.get_acceleration_S_input_port())
        builder.Connect(reader.get_initial_sample_negated_output_port(), latch.get_input_port())
        builder.Connect(reader.get_initial_sample_output_port(), d_sum.get_input_port(0))
        builder.Connect(latch.get_output_port(), d_sum.get_input_port(1))
        builder.Connect(d_sum.get_output_port(), mux.get_input_port(2 + imu))
        builder.Connect(mux.get_output_port(0), law.get_input_port())
        builder.Connect(law.get_output_port(), p_sum.get_input_port(0))
        builder.Connect(d_sum.get_output_port(), p_sum.get_input_port(1))
        builder.Connect(p_sum.get_output_port(), split.get_input_port())
        for name, k in (("wrench_measured", 0), ("saturated", 2), ("sample_counter", 3),
                        ("acceleration_S", 4)):
            if name in outputs:
                builder.ExportOutput(split.get_output_port(k), name)

    def get_reaction_forces_input_port(self):
        return self.GetInputPort("reaction_forces")

    def get_noise_input_port(self):
        return self.GetInputPort("noise")

    def get_body_poses_input_port(self):
        return self.GetInputPort("body_poses")

    def get_body_spatial_velocities_input_port(self):
        return self.GetInputPort("body_spatial_velocities")

    def get_body_spatial_accelerations_input_port(self):
        return self.GetInputPort("body_spatial_accelerations")

    def get_wrench_measured_output_port(self):
        return self.GetOutputPort("wrench_measured")

    def get_wrench_true_output_port(self):
        return self.GetOutputPort("wrench_true")

    def get_saturated_output_port(self):
        return self.GetOutputPort("saturated")

    def get_sample_counter_output_port(self):
        return self.GetOutputPort("sample_counter")

    def get_acceleration_S_output_port(self):
        return self.GetOutputPort("acceleration_S")

    @property
    def config(self) -> FTSensorConfig:
        return self._config
