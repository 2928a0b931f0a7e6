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

from drake_grind.models.gravity import kuka_abc_of_rows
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
    return measure_tool_rows(X_WS.GetAsMatrix34().tolist(), X_ST.translation().tolist(),
                             X_WTn.GetAsMatrix34().tolist())


def measure_tool_rows(rows_WS, p_ST, rows_WTn):
    """:func:`measure_tool` of poses given as the three rows of their 3 x 4 matrices
    (lists of floats) and ``p_ST`` as a list (the 1 kHz path)."""
    # Plain floats: p_WT = R_WS p_ST + p_WS, x = (p_WT - p_n) . z_n.
    s0, s1, s2 = p_ST
    p = [r[0] * s0 + r[1] * s1 + r[2] * s2 + r[3] for r in rows_WS]
    (_, _, z0, n0), (_, _, z1, n1), (_, _, z2, n2) = rows_WTn
    x = (p[0] - n0) * z0 + (p[1] - n1) * z1 + (p[2] - n2) * z2
    return x, kuka_abc_of_rows(rows_WS), np.array(p)


class ForceControllerPorts:
    """The force-controller contract's ports (:mod:`drake_grind.systems.force_controller`)
    for the shipped laws: :meth:`declare_contract_inputs` declares the four inputs, and the
    getters (Drake style: never reach a port by index) return the ports a law stores as
    ``_command_port``, ``_reference_port`` and, where it estimates, ``_estimates_port``.
    A mixin placed before ``LeafSystem_[T]``; it holds no state of its own."""

    def declare_contract_inputs(self) -> None:
        """``force_measured``, ``position_measured``, ``reference_offset``, ``engaged``."""
        self._force_port = self.DeclareVectorInputPort("force_measured", 1)
        self._position_port = self.DeclareVectorInputPort("position_measured", 1)
        self._offset_port = self.DeclareVectorInputPort("reference_offset", 1)
        self._engaged_port = self.DeclareVectorInputPort("engaged", 1)

    def get_force_measured_input_port(self):
        return self._force_port

    def get_position_measured_input_port(self):
        return self._position_port

    def get_reference_offset_input_port(self):
        return self._offset_port

    def get_engaged_input_port(self):
        return self._engaged_port

    def get_position_command_output_port(self):
        return self._command_port

    def get_reference_output_port(self):
        return self._reference_port
