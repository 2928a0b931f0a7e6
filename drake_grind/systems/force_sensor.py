"""The 1-D loop's force sensor: the spring's force as an instrument reports it, with faults."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_grind.config import ForceSensorConfig
from drake_grind.models.faults import sensor_fault_state, sensor_faults

__all__ = ["ForceSensor"]


class ForceSensor(LeafSystem):
    """A normal-force sensor along the 1-D loop's normal.

    .. pydrake_system::

        name: ForceSensor
        input_ports:
        - force_true
        - noise (optional)
        output_ports:
        - force_measured
        - saturated
        - sample_counter

    The reading is a direct function of the true force and the held noise sample (so
    the sensor adds no delay to the loop, like the ideal measurement it replaces)::

        raw = f + bias + std * noise + (spike, bias drift while active)
        q   = resolution * round(raw / resolution)          (quantisation)
        out = clip(q, -range, range)                        (saturated flag while clipped)

    Faults (:class:`~drake_grind.config.FaultConfig`): ``stale`` repeats the last reading
    and freezes the sample counter; ``dropout`` reads 0 with the counter stalled;
    ``zeros`` / ``nan`` read 0 / NaN with new samples arriving; ``noise`` adds Gaussian
    noise of its ``force_N``; ``saturation`` lowers the range. Every period ``T`` the update
    stores the reading and advances ``sample_counter`` (unless the sensor is stale or dropped out).
    State: ``[last reading, sample counter, saturated]``.
    """

    def __init__(self, config: ForceSensorConfig, *, period: float, faults=()):
        super().__init__()
        config.validate()
        self._config = config
        self._faults = sensor_faults(faults)
        self._bias = float(config.force_bias_N)
        self._std = float(config.force_noise_std_N)
        self._res = float(config.force_resolution_N)
        self._range = float(config.force_range_N)
        self._true_port = self.DeclareVectorInputPort("force_true", 1)
        self._noise_port = self.DeclareVectorInputPort("noise", 1)
        self._state = self.DeclareDiscreteState(np.array([0.0, 0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        dep = {self.xd_ticket(), self.time_ticket(), self._true_port.ticket(),
               self._noise_port.ticket()}
        self._out = self.DeclareVectorOutputPort(
            "force_measured", 1, lambda c, o: o.SetAtIndex(0, self._read(c)[0]),
            prerequisites_of_calc=dep)
        self._sat = self.DeclareVectorOutputPort(
            "saturated", 1, lambda c, o: o.SetAtIndex(0, self._read(c)[1]),
            prerequisites_of_calc=dep)
        self._seq = self.DeclareVectorOutputPort(
            "sample_counter", 1,
            lambda c, o: o.SetAtIndex(0, c.get_discrete_state(self._state).GetAtIndex(1)),
            prerequisites_of_calc={self.xd_ticket()})

    def get_force_true_input_port(self):
        return self._true_port

    def get_noise_input_port(self):
        return self._noise_port

    def get_force_measured_output_port(self):
        return self._out

    def get_saturated_output_port(self):
        return self._sat

    def get_sample_counter_output_port(self):
        return self._seq

    @property
    def config(self) -> ForceSensorConfig:
        return self._config

    def _read(self, context) -> tuple[float, float, bool]:
        """``(reading, saturated flag, new sample?)`` at the context's time."""
        t = context.get_time()
        fault = sensor_fault_state(self._faults, t) if self._faults else None
        s = context.get_discrete_state(self._state).value()
        if fault is not None and fault.stale:
            return float(s[0]), float(s[2]), False
        if fault is not None and fault.dropout:
            return 0.0, 0.0, False
        if fault is not None and (fault.zeros or fault.nan):
            return (math.nan if fault.nan else 0.0), 0.0, True
        raw = float(self._true_port.Eval(context)[0]) + self._bias
        std = self._std
        if fault is not None and fault.noise_std_N > 0.0:
            std = math.hypot(std, fault.noise_std_N)
        if std > 0.0:
            raw += std * float(self._noise_port.Eval(context)[0])
        rng = self._range
        if fault is not None:
            raw += fault.normal_offset_N
            if fault.force_range_N is not None:
                rng = min(rng, fault.force_range_N)
        if self._res > 0.0 and math.isfinite(raw):
            raw = self._res * round(raw / self._res)
        saturated = abs(raw) > rng
        # flagged with the code of its one channel, the normal force (SATURATED_CHANNELS)
        return (max(-rng, min(rng, raw)) if saturated else raw), 7.0 * saturated, True

    def _update(self, context, discrete_state):
        value, sat, fresh = self._read(context)
        s = context.get_discrete_state(self._state).value()
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            [value, s[1] + 1.0 if fresh else s[1], sat])
