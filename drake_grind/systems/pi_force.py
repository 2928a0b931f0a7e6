"""PI force control on a position-controlled robot (``controller.kind: pi-force``).

The admittance with integral action that commercial force control uses: the force error,
low-passed, drives a position correction through a proportional and an integral gain
(Volpe and Khosla 1993; Wilfinger, Wen and Murphy 1994; the law and its references are in
:mod:`drake_grind.models.force_control`). A ``TemplateSystem``: it converts to AutoDiffXd
(``Linearize``) and symbolic.Expression.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import max as drake_max
from pydrake.math import min as drake_min
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_grind.config import ControllerConfig
from drake_grind.models.force_control import lowpass_alpha
from drake_grind.models.scalar import if_then_else
from drake_grind.systems._common import (
    ForceControllerPorts,
    check_measurement,
    state_reader,
    vector,
)
from drake_grind.systems.compiled_law import OPTIONAL_INPUTS, CompiledForceController

__all__ = ["CompiledPiForceController", "PiForceController", "PiForceController_"]


@TemplateSystem.define("PiForceController_")
def PiForceController_(T):
    class Impl(ForceControllerPorts, LeafSystem_[T]):
        """PI force control: ``X / E = k_p + k_i / s`` on the low-passed force error.

        .. pydrake_system::

            name: PiForceController
            input_ports:
            - force_measured
            - position_measured
            - reference_offset (optional)
            - engaged (optional)
            output_ports:
            - position_command
            - reference

        Every period ``T`` (an event at t = 0, T, 2T, ...), with ``f`` the measured force
        and ``k_p``, ``k_i``, ``f_lp`` from ``controller.pi_force``::

            e(k)   = f_d - f(k)
            e_f(k) = e_f(k-1) + alpha (e(k) - e_f(k-1)),   alpha = 1 - exp(-2 pi f_lp T)
            I(k)   = I(k-1) + k_i T e_f(k)
            x_c    = x_r + k_p e_f(k) + I(k),              x_r = x_d + reference_offset
            I(k)  <- clamped so that |x_c - x(k)| <= max_lead      (anti-windup)

        The integral makes the steady-state error zero for any ``k_e`` and ``x_e`` (and,
        in free space, moves the tool towards the part at ``k_i f_d``). Its loop gain
        scales with ``k_e``: the shipped gains give a 5 Hz crossover with a 60 deg phase
        margin at k_e = 15000 N/m (:func:`drake_grind.analysis.frequency.tune_pi_force`),
        which becomes about 24 Hz and 61 deg at ten times that stiffness. Outputs are
        functions of the state and the offset (one sample of delay). State ``[e_f, I]``
        (N, m). No ``estimates`` output.

        ``at_rest`` initialisation: the first command is ``initial_position`` (``I(0) =
        x0 - x_d``, ``e_f(0) = 0``). ``engaged`` (optional, engaged when unconnected):
        while it is 0 the controller tracks the tool, ``e_f = 0`` and ``I = x(k) - x_r``,
        so that force control resumes from where the tool is (bumpless transfer).
        """

        def _construct(self, config: ControllerConfig, initial_position: float = 0.0,
                       converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            self._read = state_reader(T)
            self._float = T is float  # the Python if; otherwise an if_then_else
            config.validate()
            if config.discretisation != "corrected" or config.initialisation != "at_rest":
                raise ValueError(
                    "controller.kind 'pi-force' has no impedance to discretise and starts at "
                    "rest: controller.discretisation must be 'corrected' (the default) and "
                    f"controller.initialisation 'at_rest', got {config.discretisation!r}, "
                    f"{config.initialisation!r}")
            self._config = config
            self._x0 = float(initial_position)
            pi = config.pi_force
            self._alpha = lowpass_alpha(pi.lowpass_hz, config.period)
            self._k_p = pi.k_p
            self._k_i_T = pi.k_i * config.period
            self._max_lead = pi.max_lead
            self.declare_contract_inputs()
            self._state = self.DeclareDiscreteState(np.array([0.0, self._x0 - config.x_d]))
            self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0, self._update)
            deps = {self.xd_ticket(), self.input_port_ticket(self._offset_port.get_index())}
            self._command_port = self.DeclareVectorOutputPort(
                "position_command", 1, self._calc_command, prerequisites_of_calc=deps)
            self._reference_port = self.DeclareVectorOutputPort(
                "reference", 1, self._calc_reference, prerequisites_of_calc=deps)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._config, other._x0, converter=converter)

        @property
        def config(self) -> ControllerConfig:
            return self._config

        def discrete_state_names(self) -> list[str]:
            """Names of the discrete state, in order."""
            return ["e_f", "I"]

        def _reference(self, context):
            if self._offset_port.HasValue(context):
                return self._config.x_d + self._offset_port.Eval(context)[0]
            return self._config.x_d

        def _update(self, context, discrete_state):
            f = self._force_port.Eval(context)[0]
            x = self._position_port.Eval(context)[0]
            e_f, integral = self._read(context, self._state)
            check_measurement(f, "force_measured", context.get_time())
            check_measurement(x, "position_measured", context.get_time())
            out = discrete_state.get_mutable_vector(self._state)
            engaged = (self._engaged_port.Eval(context)[0]
                       if self._engaged_port.HasValue(context) else 1.0)
            if self._float and not engaged > 0.5:
                i_new = x - self._reference(context)
                out.SetFromVector(vector([0.0 * i_new, i_new], i_new))
                return
            e = self._config.f_d - f
            e_f_new = e_f + self._alpha * (e - e_f)
            # Anti-windup: the integral is clamped so that the command stays within max_lead
            # of the tool.
            base = self._reference(context) + self._k_p * e_f_new
            lead = self._max_lead
            i_new = drake_min(drake_max(integral + self._k_i_T * e_f_new, x - lead - base),
                              x + lead - base)
            new = [e_f_new, i_new]
            if not self._float:
                # The same branch as a Formula (drake_grind.systems.compiled_law).
                i_track = x - self._reference(context)
                new = [if_then_else(engaged > 0.5, a, b)
                       for a, b in zip(new, [0.0 * i_track, i_track], strict=True)]
            out.SetFromVector(vector(new, new[0]))

        def _calc_command(self, context, output):
            e_f, integral = self._read(context, self._state)
            output.SetAtIndex(0, self._reference(context) + self._k_p * e_f + integral)

        def _calc_reference(self, context, output):
            output.SetAtIndex(0, self._reference(context))

    return Impl


PiForceController = PiForceController_[None]


class CompiledPiForceController(CompiledForceController):
    """:class:`PiForceController`'s law evaluated in C++ (no Python callback): the same
    ports, numbers and events (see
    :class:`~drake_grind.systems.compiled_law.CompiledForceController`, whose
    ``connected_inputs`` it takes); the LeafSystem stays the reference law. Its command
    depends directly on ``reference_offset`` (when that is connected), as the LeafSystem's.

    .. pydrake_system::

        name: PiForceController
        input_ports:
        - force_measured
        - position_measured
        - reference_offset (if in connected_inputs)
        - engaged (if in connected_inputs)
        output_ports:
        - position_command
        - reference
    """

    def __init__(self, config: ControllerConfig, initial_position: float = 0.0, *,
                 connected_inputs=tuple(OPTIONAL_INPUTS)):
        CompiledForceController.__init__(
            self, PiForceController(config, initial_position), connected_inputs,
            "PiForceController")
