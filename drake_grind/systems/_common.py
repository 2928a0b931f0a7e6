"""Helpers shared by the systems of this folder (private to ``drake_grind.systems``).

Scalar-type helpers for the ``TemplateSystem`` s, the piecewise-constant schedules of
the environments, the robot controller's report of the tool, and the default values of
the plant's abstract ports.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialAcceleration, SpatialVelocity

from drake_grind.models.gravity import rotation_to_kuka_abc
from drake_grind.models.scalar import if_then_else


def check_measurement(value, port_name: str, t) -> None:
    """Raise on a NaN or infinite measurement (double scalar type only)."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"input '{port_name}' is {value} at t = {float(t):.6f} s; "
                         "a measurement must be finite")


def state_reader(T):
    """Read a discrete-state group: by reference for float, by copy otherwise."""
    if T is float:
        return lambda context, index: context.get_discrete_state(index).value()
    return lambda context, index: context.get_discrete_state(index).CopyToVector()


def vector(values, like):
    """A numpy vector of the scalar type of ``like`` (float or object)."""
    if isinstance(like, float):
        return np.array(values, dtype=float)
    return np.array(values, dtype=object)


def schedule_value(t, base, steps):
    """Piecewise-constant schedule: ``base`` until the first step, then each step's value.

    ``t`` may be a float or any Drake scalar (the branch is ``if_then_else``); steps take
    effect at ``t >= step.time``.
    """
    value = base
    for s in steps:
        value = if_then_else(t >= s.time, s.value, value)
    return value


def cross(a, b) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross costs ~15 us a call; this ~1 us)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def zero_spatial_velocity() -> SpatialVelocity:
    return SpatialVelocity(np.zeros(3), np.zeros(3))


def zero_spatial_acceleration() -> SpatialAcceleration:
    return SpatialAcceleration(np.zeros(3), np.zeros(3))


def measure_tool(X_WS: RigidTransform, X_ST: RigidTransform, X_WTn: RigidTransform):
    """What the robot controller reports of the tool, from the measured sensor pose.

    Returns ``(x, (A, B, C), p_WT)``: the TCP's offset along the nominal tool axis
    from the nominal pose ``X_WTn`` (m), the sensor frame's KUKA angles (rad)
    and the TCP position (m).
    """
    X_WT = X_WS @ X_ST
    p = X_WT.translation()
    x = float((p - X_WTn.translation()) @ X_WTn.rotation().col(2))
    return x, rotation_to_kuka_abc(X_WS.rotation()), p
