"""The discrete (adaptive) impedance controller along the contact normal.

Written with ``TemplateSystem`` so that a diagram made of it converts to AutoDiffXd
(``Linearize``) and to symbolic.Expression (``ToSymbolic``). All state lives in the
Context, updated by a periodic discrete event at the controller's sample time ``T``.
:class:`CompiledAdaptiveImpedanceController` is the same law evaluated in C++ (its
expressions taken from this LeafSystem, which stays the reference).

Sign convention (EQUATIONS.md): ``x`` along the contact normal, positive INTO
the workpiece; ``f = k_e max(x - x_e, 0)``; ``e = f_d - f``.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_grind.config import ControllerConfig
from drake_grind.models.adaptive import estimator_step, reference_from_estimates
from drake_grind.models.impedance import discrete_coefficients, printed_eq38_coefficients
from drake_grind.models.scalar import if_then_else
from drake_grind.systems._common import (
    ForceControllerPorts,
    check_measurement,
    state_reader,
    vector,
)
from drake_grind.systems.compiled_law import OPTIONAL_INPUTS, CompiledForceController

__all__ = ["AdaptiveImpedanceController", "AdaptiveImpedanceController_",
           "CompiledAdaptiveImpedanceController"]


@TemplateSystem.define("AdaptiveImpedanceController_")
def AdaptiveImpedanceController_(T):
    class Impl(ForceControllerPorts, LeafSystem_[T]):
        """Discrete position-based (adaptive) impedance controller along the normal.

        .. pydrake_system::

            name: AdaptiveImpedanceController
            input_ports:
            - force_measured
            - position_measured
            - reference_offset (optional)
            - engaged (optional)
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

        ``engaged`` (optional, engaged when unconnected): while it is 0 the safety
        supervisor, not this controller, moves the tool (a guarded approach, a hold, a
        retract); the controller then tracks the tool: ``k^_e`` is held, ``x^_e = x(k) -
        f(k) / k^_e`` (the surface where the measured force puts it; the tool's own
        position in free space) and ``x_p(k-1) = x_p(k-2) = x(k) - x^_d(k)``, so that its
        command is where the tool is. Force control resumes from there without a jump
        (bumpless transfer), its reference at ``x^_e + f_d / k^_e``.
        """

        def _construct(self, config: ControllerConfig, initial_position: float = 0.0,
                       converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            self._read = state_reader(T)
            self._float = T is float  # the 1 kHz path: plain Python floats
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
            kind = config.resolved_kind
            if kind not in ("fixed", "paper-adaptive"):
                raise ValueError(f"AdaptiveImpedanceController runs controller.kind 'fixed' or "
                                 f"'paper-adaptive', got {kind!r} (see "
                                 "drake_grind.systems.force_controller.MakeForceController)")
            self._adaptive = kind == "paper-adaptive"
            x_d0 = (reference_from_estimates(config.f_d, ad.k_e_hat0, ad.x_e_hat0)
                    if self._adaptive else config.x_d)
            if config.initialisation == "at_rest":
                x_p0 = self._x0 - x_d0
            else:
                x_p0 = config.f_d / imp.k_d
            self.declare_contract_inputs()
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

        # The contract's port getters come from ForceControllerPorts.
        def get_estimates_output_port(self):
            return self._estimates_port

        @property
        def config(self) -> ControllerConfig:
            return self._config

        def discrete_state_names(self) -> list[str]:
            """Names of the discrete state, in the order of the Context's groups."""
            return ["x_p1", "x_p2", "k_e_hat", "x_e_hat"]

        def _reference(self, context, k_e_hat, x_e_hat):
            if self._adaptive:
                return reference_from_estimates(self._config.f_d, k_e_hat, x_e_hat)
            if self._offset_port.HasValue(context):
                return self._config.x_d + self._offset_port.Eval(context)[0]
            return self._config.x_d

        def _update(self, context, discrete_state):
            f = self._force_port.Eval(context)[0]
            x = self._position_port.Eval(context)[0]
            if self._float:
                f, x = float(f), float(x)
                x_p1, x_p2, k_e_hat, x_e_hat = \
                    context.get_discrete_state(self._state).value().tolist()
            else:
                x_p1, x_p2, k_e_hat, x_e_hat = self._read(context, self._state)
            check_measurement(f, "force_measured", context.get_time())
            check_measurement(x, "position_measured", context.get_time())
            engaged = (self._engaged_port.Eval(context)[0]
                       if self._engaged_port.HasValue(context) else 1.0)
            if self._float and not engaged > 0.5:
                discrete_state.get_mutable_vector(self._state).SetFromVector(
                    self._tracking(context, x, f, k_e_hat, x_e_hat))
                return
            cfg = self._config
            ad = cfg.adaptation
            k_new, x_e_new = k_e_hat, x_e_hat
            if self._adaptive:
                k_new, x_e_new = estimator_step(
                    k_e_hat, x_e_hat, x, f, r1=ad.r1, r2=ad.r2, T=cfg.period,
                    k_e_min=ad.k_e_min, contact_force_threshold=ad.contact_force_threshold,
                    gate_on_contact=ad.gate_on_contact)
            e = cfg.f_d - f
            x_p = self._a1 * x_p1 + self._a2 * x_p2 + self._b0 * e
            new = [x_p, x_p1, k_new, x_e_new]
            if not self._float:
                # The same branch as a Formula (AutoDiffXd, symbolic.Expression), so that
                # the law compiles to one expression (drake_grind.systems.compiled_law).
                track = self._tracking(context, x, f, k_e_hat, x_e_hat)
                new = [if_then_else(engaged > 0.5, a, b) for a, b in zip(new, track, strict=True)]
            discrete_state.get_mutable_vector(self._state).SetFromVector(vector(new, x_p))

        def _tracking(self, context, x, f, k_e_hat, x_e_hat):
            """The state while ``engaged`` is 0: tracking the tool while the supervisor
            moves it (bumpless transfer): the surface is where the measured force says it
            is, and the command is where the tool is."""
            if self._adaptive:
                x_e_hat = x - f / k_e_hat
            x_p = x - self._reference(context, k_e_hat, x_e_hat)
            return vector([x_p, x_p, k_e_hat, x_e_hat], x_p)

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


class CompiledAdaptiveImpedanceController(CompiledForceController):
    """:class:`AdaptiveImpedanceController`'s law evaluated in C++ (no Python callback).

    A Diagram of a ``SymbolicVectorSystem`` holding the expressions of the LeafSystem's
    update and outputs (:class:`~drake_grind.systems.compiled_law.CompiledLaw`), with the
    same port names, sizes, initial command, event times and direct feedthrough; it
    converts to AutoDiffXd (``Linearize``). The LeafSystem stays the reference law (the
    tests hold the two to 1e-12).

    .. pydrake_system::

        name: AdaptiveImpedanceController
        input_ports:
        - force_measured
        - position_measured
        - reference_offset (if in connected_inputs)
        - engaged (if in connected_inputs)
        output_ports:
        - position_command
        - estimates
        - reference

    Parameters
    ----------
    config : ControllerConfig
        ``kind`` 'fixed' or 'paper-adaptive' (as the LeafSystem).
    initial_position : float
        The first command, m along the tool axis.
    connected_inputs : collection of str
        The optional inputs the caller will connect (see
        :class:`~drake_grind.systems.compiled_law.CompiledForceController`; the adaptive
        law does not read ``reference_offset``, which may then stay unconnected).

    The law's state is ``discrete_state_value(context)`` (``[x_p(k-1), x_p(k-2), k^_e,
    x^_e]``); the Context holds it and a flag ``started``. A NaN measurement is not
    raised on here (the LeafSystem raises): it reaches the command, which the robot
    interface refuses.
    """

    def __init__(self, config: ControllerConfig, initial_position: float = 0.0, *,
                 connected_inputs=tuple(OPTIONAL_INPUTS)):
        CompiledForceController.__init__(
            self, AdaptiveImpedanceController(config, initial_position), connected_inputs,
            "AdaptiveImpedanceController")

    def get_estimates_output_port(self):
        return self.GetOutputPort("estimates")
