"""Drake systems of the 1-D adaptive impedance loop.

All three are written with ``TemplateSystem`` so that a diagram made of them
converts to AutoDiffXd (``Linearize``) and to symbolic.Expression
(``ToSymbolic``). All state lives in the Context, updated by periodic discrete
events at the controller's sample time ``T``; ports are reached through their
``get_*_port()`` getters.

Sign convention (EQUATIONS.md): ``x`` along the contact normal, positive INTO
the workpiece; ``f = k_e max(x - x_e, 0)``; ``e = f_d - f``.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_grind.config import (
    ControllerConfig,
    EnvironmentConfig,
    RobotLoopConfig,
)
from drake_grind.models.adaptive import estimator_step, reference_from_estimates
from drake_grind.models.discretise import second_order_zoh
from drake_grind.models.impedance import discrete_coefficients, printed_eq38_coefficients
from drake_grind.models.scalar import if_then_else, smax

__all__ = [
    "AdaptiveImpedanceController",
    "AdaptiveImpedanceController_",
    "EnvironmentSpring",
    "EnvironmentSpring_",
    "RobotPositionLoop",
    "RobotPositionLoop_",
]


def _check_measurement(value, port_name: str, t) -> None:
    """Raise on a NaN or infinite measurement (double scalar type only)."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"input '{port_name}' is {value} at t = {float(t):.6f} s; "
                         "a measurement must be finite")


def _state_reader(T):
    """Read a discrete-state group: by reference for float, by copy otherwise."""
    if T is float:
        return lambda context, index: context.get_discrete_state(index).value()
    return lambda context, index: context.get_discrete_state(index).CopyToVector()


def _vector(values, like):
    """A numpy vector of the scalar type of ``like`` (float or object)."""
    if isinstance(like, float):
        return np.array(values, dtype=float)
    return np.array(values, dtype=object)


@TemplateSystem.define("AdaptiveImpedanceController_")
def AdaptiveImpedanceController_(T):
    class Impl(LeafSystem_[T]):
        """Discrete position-based (adaptive) impedance controller along the normal.

        .. pydrake_system::

            name: AdaptiveImpedanceController
            input_ports:
            - force_measured
            - position_measured
            - reference_offset (optional)
            output_ports:
            - position_command
            - estimates
            - reference

        Every period ``T`` (an event at t = 0, T, 2T, ...), with ``f`` and ``x``
        read from the inputs::

            e(k)        = f_d - f(k)
            k^_e, x^_e  <- estimator_step(k^_e, x^_e, x(k), f(k))   (adaptive only)
            x^_d(k)     = x^_e + f_d / k^_e                         (adaptive)
                        = x_d + reference_offset                     (plain impedance)
            x_p(k)      = a1 x_p(k-1) + a2 x_p(k-2) + b0 e(k)
            x_c(k)      = x^_d(k) + x_p(k)

        with ``(a1, a2, b0)`` from the corrected discretisation
        ``[(2m + bT), -m, T^2] / (m + bT + k_d T^2)`` or the paper's printed
        Eq. 38 ``[(2m + b), -m, 1] / (m + b + k_d)``. Outputs are functions of
        the state only (no direct feedthrough), so the controller adds one
        sample of delay to the loop, as a real controller does.

        State (one group): ``[x_p(k-1), x_p(k-2), k^_e, x^_e]`` (m, m, N/m, m).
        Output ``estimates`` is ``[k^_e, x^_e]``; ``reference`` is ``x^_d``.

        Initialisation ``at_rest`` sets both offsets so that the first command
        equals ``initial_position`` (the robot starts at rest where it is);
        ``static`` uses the paper's Eq. 39, ``k_d x_p = e`` with ``e = f_d``
        (a start in free space), which makes the command jump.

        ``reference_offset`` (m, optional, 0 when unconnected) shifts the fixed
        reference of plain impedance: the trajectory manager's compensation of
        the next taught point (Section 4.3). The adaptive reference ignores it:
        there the estimate ``x^_e``, carried from point to point, IS that
        compensation.

        The estimator keeps ``k^_e >= k_e_min`` and is frozen while
        ``f <= contact_force_threshold`` when ``gate_on_contact``.
        """

        def _construct(self, config: ControllerConfig, initial_position: float = 0.0,
                       converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            self._read = _state_reader(T)
            config.validate()
            self._config = config
            self._x0 = float(initial_position)
            imp = config.impedance
            if config.discretisation == "corrected":
                c = discrete_coefficients(imp.m_d, imp.b_d, imp.k_d, config.period)
            else:
                c = printed_eq38_coefficients(imp.m_d, imp.b_d, imp.k_d)
            self._a1, self._a2, self._b0 = c.a1, c.a2, c.b0
            ad = config.adaptation
            x_d0 = (reference_from_estimates(config.f_d, ad.k_e_hat0, ad.x_e_hat0)
                    if ad.enabled else config.x_d)
            if config.initialisation == "at_rest":
                x_p0 = self._x0 - x_d0
            else:
                x_p0 = config.f_d / imp.k_d
            self._force_port = self.DeclareVectorInputPort("force_measured", 1)
            self._position_port = self.DeclareVectorInputPort("position_measured", 1)
            self._offset_port = self.DeclareVectorInputPort("reference_offset", 1)
            # One state group, so that the controller alone is a difference-equation
            # system that Drake's Linearize accepts.
            self._state = self.DeclareDiscreteState(
                np.array([x_p0, x_p0, ad.k_e_hat0, ad.x_e_hat0]))
            self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0, self._update)
            state_only = {self.xd_ticket()}
            state_and_offset = {self.xd_ticket(),
                                self.input_port_ticket(self._offset_port.get_index())}
            self._command_port = self.DeclareVectorOutputPort(
                "position_command", 1, self._calc_command,
                prerequisites_of_calc=state_and_offset)
            self._estimates_port = self.DeclareVectorOutputPort(
                "estimates", 2, self._calc_estimates, prerequisites_of_calc=state_only)
            self._reference_port = self.DeclareVectorOutputPort(
                "reference", 1, self._calc_reference, prerequisites_of_calc=state_and_offset)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._config, other._x0, converter=converter)

        # Port getters (Drake style: never reach a port by index).
        def get_force_measured_input_port(self):
            return self._force_port

        def get_position_measured_input_port(self):
            return self._position_port

        def get_reference_offset_input_port(self):
            return self._offset_port

        def get_position_command_output_port(self):
            return self._command_port

        def get_estimates_output_port(self):
            return self._estimates_port

        def get_reference_output_port(self):
            return self._reference_port

        @property
        def config(self) -> ControllerConfig:
            return self._config

        def discrete_state_names(self) -> list[str]:
            """Names of the discrete state, in the order of the Context's groups."""
            return ["x_p1", "x_p2", "k_e_hat", "x_e_hat"]

        def _reference(self, context, k_e_hat, x_e_hat):
            if self._config.adaptation.enabled:
                return reference_from_estimates(self._config.f_d, k_e_hat, x_e_hat)
            if self._offset_port.HasValue(context):
                return self._config.x_d + self._offset_port.Eval(context)[0]
            return self._config.x_d

        def _update(self, context, discrete_state):
            f = self._force_port.Eval(context)[0]
            x = self._position_port.Eval(context)[0]
            _check_measurement(f, "force_measured", context.get_time())
            _check_measurement(x, "position_measured", context.get_time())
            x_p1, x_p2, k_e_hat, x_e_hat = self._read(context, self._state)
            cfg = self._config
            ad = cfg.adaptation
            if ad.enabled:
                k_e_hat, x_e_hat = estimator_step(
                    k_e_hat, x_e_hat, x, f, r1=ad.r1, r2=ad.r2, T=cfg.period,
                    k_e_min=ad.k_e_min, contact_force_threshold=ad.contact_force_threshold,
                    gate_on_contact=ad.gate_on_contact)
            e = cfg.f_d - f
            x_p = self._a1 * x_p1 + self._a2 * x_p2 + self._b0 * e
            discrete_state.get_mutable_vector(self._state).SetFromVector(
                _vector([x_p, x_p1, k_e_hat, x_e_hat], x_p))

        def _calc_command(self, context, output):
            x_p1, _, k_e_hat, x_e_hat = self._read(context, self._state)
            output.SetAtIndex(0, self._reference(context, k_e_hat, x_e_hat) + x_p1)

        def _calc_estimates(self, context, output):
            s = self._read(context, self._state)
            output.SetAtIndex(0, s[2])
            output.SetAtIndex(1, s[3])

        def _calc_reference(self, context, output):
            _, _, k_e_hat, x_e_hat = self._read(context, self._state)
            output.SetAtIndex(0, self._reference(context, k_e_hat, x_e_hat))

    return Impl


AdaptiveImpedanceController = AdaptiveImpedanceController_[None]


def _schedule_value(t, base: float, steps) -> object:
    """Piecewise-constant schedule: ``base`` until the first step, then each step's value."""
    value = base
    for s in steps:
        value = if_then_else(t >= s.time, s.value, value)
    return value


@TemplateSystem.define("EnvironmentSpring_")
def EnvironmentSpring_(T):
    class Impl(LeafSystem_[T]):
        """1-D unilateral environment spring with scheduled stiffness and position.

        .. pydrake_system::

            name: EnvironmentSpring
            input_ports:
            - position
            - velocity (optional; used only when b_e > 0)
            - surface_offset (optional; added to x_e)
            output_ports:
            - force
            - surface

        ::

            d = x - (x_e(t) + surface_offset)
            f = max(k_e(t) d + b_e v, 0)   if d > 0
              = 0                           otherwise

        ``k_e(t)`` and ``x_e(t)`` are piecewise constant (``EnvironmentConfig``
        steps take effect at ``t >= time``). The ``max(., 0)`` keeps damping
        from pulling the tool in (no sticky contact). Output ``surface`` is
        ``[k_e(t), x_e(t) + surface_offset]`` for logging. No state;
        the force is a direct feedthrough of the position.
        """

        def _construct(self, config: EnvironmentConfig, converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            config.validate()
            self._config = config
            self._position_port = self.DeclareVectorInputPort("position", 1)
            self._velocity_port = self.DeclareVectorInputPort("velocity", 1)
            self._offset_port = self.DeclareVectorInputPort("surface_offset", 1)
            self._force_port = self.DeclareVectorOutputPort("force", 1, self._calc_force)
            self._surface_port = self.DeclareVectorOutputPort(
                "surface", 2, self._calc_surface)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._config, converter=converter)

        def get_position_input_port(self):
            return self._position_port

        def get_velocity_input_port(self):
            return self._velocity_port

        def get_surface_offset_input_port(self):
            return self._offset_port

        def get_force_output_port(self):
            return self._force_port

        def get_surface_output_port(self):
            return self._surface_port

        @property
        def config(self) -> EnvironmentConfig:
            return self._config

        def _surface(self, context):
            t = context.get_time()
            cfg = self._config
            k_e = _schedule_value(t, cfg.k_e, cfg.k_e_steps)
            x_e = _schedule_value(t, cfg.x_e, cfg.x_e_steps)
            if self._offset_port.HasValue(context):
                x_e = x_e + self._offset_port.Eval(context)[0]
            return k_e, x_e

        def _calc_force(self, context, output):
            k_e, x_e = self._surface(context)
            d = self._position_port.Eval(context)[0] - x_e
            f = k_e * d
            if self._config.b_e > 0.0:
                f = f + self._config.b_e * self._velocity_port.Eval(context)[0]
            # Zero of the scalar type of d; "+ 0.0" turns IEEE -0.0 into 0.0 in logs.
            zero = 0.0 * d + 0.0
            output.SetAtIndex(0, if_then_else(d > 0.0, smax(f, 0.0), zero))

        def _calc_surface(self, context, output):
            k_e, x_e = self._surface(context)
            output.SetAtIndex(0, k_e)
            output.SetAtIndex(1, x_e)

    return Impl


EnvironmentSpring = EnvironmentSpring_[None]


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
            self._read = _state_reader(T)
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
            discrete_state.get_mutable_vector(self._state).SetFromVector(_vector(new, u))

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
