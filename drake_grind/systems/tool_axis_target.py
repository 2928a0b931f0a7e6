"""The nominal TCP pose, the controller's offset along the tool axis, and what the robot
controller reports of the tool (the arm scenarios' fixed or swept nominal pose)."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_grind.config import SweepConfig
from drake_grind.systems._common import measure_tool

__all__ = ["ToolAxisTarget"]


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
        R_sweep = RotationMatrix(AngleAxis(angle, self._axis))
        p = self._axis_point + R_sweep.matrix() @ (self._X_WT0.translation() - self._axis_point)
        R = R_sweep @ self._X_WT0.rotation() @ RotationMatrix.MakeZRotation(roll)
        return RigidTransform(R, p)

    def _calc_nominal(self, context, output):
        output.set_value(self.nominal_pose(context.get_time()))

    def _calc_measured(self, context, abstract_value):
        X_WS = self._poses_port.Eval(context)[self._body]
        abstract_value.set_value(
            measure_tool(X_WS, self._X_ST, self.nominal_pose(context.get_time()))[:2])
