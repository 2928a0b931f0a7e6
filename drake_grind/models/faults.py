"""Injected faults as functions of time (pure; the systems that suffer them call these).

A fault (:class:`drake_grind.config.FaultConfig`) is active for ``start <= t < end``.
Sensor faults change what the instrument reports; environment faults move or stiffen
the surface; the estimator fault changes the controller's adaptation from the start.
The functions accept float or any Drake scalar for ``t`` where a TemplateSystem calls
them (the branches are :func:`~drake_grind.models.scalar.if_then_else`).
"""

from __future__ import annotations

import copy
import dataclasses as dc

from pydrake.math import max as drake_max
from pydrake.math import min as drake_min

from drake_grind.config import SENSOR_FAULTS, ControllerConfig, FaultConfig
from drake_grind.models.scalar import if_then_else

__all__ = ["active", "sensor_faults", "environment_faults", "surface_offset",
           "stiffness_factor", "SensorFaultState", "sensor_fault_state",
           "apply_estimator_faults"]


def active(fault: FaultConfig, t: float) -> bool:
    """Whether ``fault`` acts at time ``t`` (float ``t``)."""
    return fault.start <= t < fault.end


def sensor_faults(faults) -> list[FaultConfig]:
    """The faults that act on the force sensor."""
    return [f for f in faults if f.kind in SENSOR_FAULTS]


def environment_faults(faults) -> list[FaultConfig]:
    """The faults that act on the surface (contact loss, stiffness step)."""
    return [f for f in faults if f.kind in ("contact_loss", "stiffness_step")]


def _window(fault: FaultConfig, t, inside, outside):
    after_start = if_then_else(t >= fault.start, inside, outside)
    if fault.duration == 0.0:
        return after_start
    return if_then_else(t < fault.end, after_start, outside)


def surface_offset(faults, t):
    """How far the surface has moved away along the normal at ``t``, m (contact loss):
    a trapezoid, away at ``speed`` from ``start``, held, back at ``speed`` from ``end``
    (a step out and back with ``speed`` 0)."""
    out = 0.0 * t
    for f in faults:
        if f.kind != "contact_loss":
            continue
        if f.speed <= 0.0:
            out = out + _window(f, t, f.distance, 0.0)
        else:
            up = f.speed * (t - f.start)
            down = f.speed * (f.end - t) + f.distance
            out = out + drake_max(0.0, drake_min(f.distance, drake_min(up, down)))
    return out


def stiffness_factor(faults, t):
    """Factor on the surface stiffness at ``t`` (stiffness steps)."""
    out = 0.0 * t + 1.0
    for f in faults:
        if f.kind == "stiffness_step":
            out = out * _window(f, t, f.factor, 1.0)
    return out


@dc.dataclass(frozen=True)
class SensorFaultState:
    """What the active sensor faults do to a sample at one instant."""

    normal_offset_N: float = 0.0  # added to the normal force reading (spike, bias drift), N
    force_range_N: float | None = None  # lowered force range (saturation), N
    stale: bool = False  # the sensor repeats its last sample (reading and counter frozen)
    dropout: bool = False  # the sensor sends nothing (reading zero, counter stalled)
    zeros: bool = False  # the sensor reads zero, new samples arriving
    nan: bool = False  # the sensor reads NaN, new samples arriving
    noise_std_N: float = 0.0  # extra Gaussian noise on the normal force reading, N

    @property
    def any(self) -> bool:
        return (self.normal_offset_N != 0.0 or self.force_range_N is not None or self.stale
                or self.dropout or self.zeros or self.nan or self.noise_std_N > 0.0)


_NO_FAULT = SensorFaultState()


def sensor_fault_state(faults, t: float) -> SensorFaultState:
    """The combined effect of the active sensor faults at ``t`` (float)."""
    offset, rng, stale, dropout = 0.0, None, False, False
    zeros = nan = False
    noise = 0.0
    hit = False
    for f in faults:
        if not (f.start <= t < f.end):
            continue
        hit = True
        if f.kind == "spike":
            offset += f.force_N
        elif f.kind == "bias_drift":
            offset += f.rate_N_per_s * (t - f.start)
        elif f.kind == "saturation":
            rng = f.range_N if rng is None else min(rng, f.range_N)
        elif f.kind == "stale":
            stale = True
        elif f.kind == "dropout":
            dropout = True
        elif f.kind == "zeros":
            zeros = True
        elif f.kind == "nan":
            nan = True
        elif f.kind == "noise":
            noise = (noise**2 + f.force_N**2) ** 0.5
    if not hit:
        return _NO_FAULT
    return SensorFaultState(offset, rng, stale, dropout, zeros, nan, noise)


def apply_estimator_faults(controller: ControllerConfig, faults) -> ControllerConfig:
    """The controller with the estimator faults applied (gains times ``factor``; the
    initial stiffness estimate set to ``k_e_hat0`` when > 0, the projection floor lowered
    to it if needed). Returns ``controller`` itself when there is none."""
    est = [f for f in faults if f.kind == "estimator"]
    if not est:
        return controller
    c = copy.deepcopy(controller)
    ad = c.adaptation
    for f in est:
        ad.r1 *= f.factor
        ad.r2 *= f.factor
        if f.k_e_hat0 > 0.0:
            ad.k_e_hat0 = f.k_e_hat0
            ad.k_e_min = min(ad.k_e_min, f.k_e_hat0)
    return c
