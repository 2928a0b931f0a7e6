"""The robot's inner position loop along the contact normal (1-D).

A ``TemplateSystem`` (converts to AutoDiffXd and symbolic.Expression): ideal, exact
zero-order-hold second order, or a pure delay of N samples.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_grind.config import RobotLoopConfig
from drake_grind.models.discretise import second_order_zoh
from drake_grind.systems._common import state_reader, vector

__all__ = ["RobotPositionLoop", "RobotPositionLoop_"]


@TemplateSystem.define("RobotPositionLoop_")
def RobotPositionLoop_(T):
    class Impl(LeafSystem_[T]):
        """The robot's inner position loop along the normal.

        .. pydrake_system::

            name: RobotPositionLoop
            input_ports:
            - position_command
            output_ports:
            - position
            - velocity

        Models (``RobotLoopConfig.model``), period ``T``:

        * ``ideal``: ``x = x_c`` (direct feedthrough of the held command, so
          the robot is where the controller asked one sample after it asked);
          state ``[x_c(k-1)]``, velocity the backward difference
          ``(x_c - x_c(k-1)) / T``.
        * ``second_order``: ``x'' = w^2 (x_c - x) - 2 zeta w x'`` discretised
          exactly with a zero-order hold over ``T``; state ``[x, x']``.
        * ``delay``: ``x(k) = x_c(k - N)``; state the last ``N + 1`` commands.

        ``second_order`` and ``delay`` start at rest at ``x0``; ``ideal`` is at
        its command from t = 0 (which the controller's ``at_rest``
        initialisation makes ``x0``).
        """

        def _construct(self, config: RobotLoopConfig, period: float, converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            self._read = state_reader(T)
            config.validate(period=period)
            self._config = config
            self._period = float(period)
            self._command_port = self.DeclareVectorInputPort("position_command", 1)
            x0 = config.x0
            if config.model == "ideal":
                self._state = self.DeclareDiscreteState(np.array([x0]))
                feedthrough = None
            elif config.model == "second_order":
                self._Ad, self._Bd = second_order_zoh(
                    config.bandwidth_hz, config.damping_ratio, period)
                self._state = self.DeclareDiscreteState(np.array([x0, 0.0]))
                feedthrough = {self.xd_ticket()}
            else:
                self._state = self.DeclareDiscreteState(
                    np.full(config.delay_samples + 1, x0))
                feedthrough = {self.xd_ticket()}
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
            self._position_port = self.DeclareVectorOutputPort(
                "position", 1, self._calc_position,
                **({} if feedthrough is None else {"prerequisites_of_calc": feedthrough}))
            self._velocity_port = self.DeclareVectorOutputPort(
                "velocity", 1, self._calc_velocity,
                **({} if feedthrough is None else {"prerequisites_of_calc": feedthrough}))

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._config, other._period, converter=converter)

        def get_position_command_input_port(self):
            return self._command_port

        def get_position_output_port(self):
            return self._position_port

        def get_velocity_output_port(self):
            return self._velocity_port

        @property
        def config(self) -> RobotLoopConfig:
            return self._config

        def discrete_state_names(self) -> list[str]:
            """Names of the discrete state, in order."""
            if self._config.model == "ideal":
                return ["x_c_prev"]
            if self._config.model == "second_order":
                return ["x", "v"]
            return [f"x_c_prev{i + 1}" for i in range(self._config.delay_samples + 1)]

        def _update(self, context, discrete_state):
            u = self._command_port.Eval(context)[0]
            s = self._read(context, self._state)
            model = self._config.model
            if model == "ideal":
                new = [u]
            elif model == "second_order":
                new = [self._Ad[0, 0] * s[0] + self._Ad[0, 1] * s[1] + self._Bd[0] * u,
                       self._Ad[1, 0] * s[0] + self._Ad[1, 1] * s[1] + self._Bd[1] * u]
            else:
                new = [u] + list(s[:-1])
            discrete_state.get_mutable_vector(self._state).SetFromVector(vector(new, u))

        def _calc_position(self, context, output):
            model = self._config.model
            s = self._read(context, self._state)
            if model == "ideal":
                output.SetAtIndex(0, self._command_port.Eval(context)[0])
            elif model == "second_order":
                output.SetAtIndex(0, s[0])
            else:
                output.SetAtIndex(0, s[-2])

        def _calc_velocity(self, context, output):
            model = self._config.model
            s = self._read(context, self._state)
            if model == "ideal":
                v = (self._command_port.Eval(context)[0] - s[0]) / self._period
            elif model == "second_order":
                v = s[1]
            else:
                v = (s[-2] - s[-1]) / self._period
            output.SetAtIndex(0, v)

    return Impl


RobotPositionLoop = RobotPositionLoop_[None]
