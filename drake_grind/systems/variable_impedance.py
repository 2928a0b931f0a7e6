"""The adaptive variable-impedance force tracker (``controller.kind: variable-impedance``).

Jung, Hsia and Bonitz, IEEE Trans. Control Systems Technology 12(3), 2004, in the discrete
form of Duan et al., Robotics and Autonomous Systems 102, 2018 (see
:mod:`drake_grind.models.force_control` for the law and its sign convention). A
``TemplateSystem``: it converts to AutoDiffXd (``Linearize``) and symbolic.Expression.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import max as drake_max
from pydrake.math import min as drake_min
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_grind.config import ControllerConfig
from drake_grind.models.force_control import variable_impedance_coefficients
from drake_grind.models.scalar import if_then_else
from drake_grind.systems._common import (
    ForceControllerPorts,
    check_measurement,
    state_reader,
    vector,
)

__all__ = ["VariableImpedanceController", "VariableImpedanceController_"]


@TemplateSystem.define("VariableImpedanceController_")
def VariableImpedanceController_(T):
    class Impl(ForceControllerPorts, LeafSystem_[T]):
        """Adaptive variable impedance: zero target stiffness, damping adapted from the error.

        .. pydrake_system::

            name: VariableImpedanceController
            input_ports:
            - force_measured
            - position_measured
            - reference_offset (optional)
            - engaged (optional)
            output_ports:
            - position_command
            - reference

        Every period ``T`` (an event at t = 0, T, 2T, ...), with ``f`` and ``x`` the
        inputs, ``m = m_d``, ``b = b_d`` (``controller.impedance``; ``k_d`` is not used:
        the target stiffness along the force direction is zero) and ``sigma``
        (``controller.variable_impedance``)::

            e(k)   = f_d - f(k)
            x_p(k) = [(2m + bT) x_p(k-1) - m x_p(k-2) + T^2 (e(k) + b Phi(k))] / (m + bT)
            Phi(k+1) = Phi(k) + sigma e(k) / b          (only while f > contact threshold)
            x_c    = x_r + x_p,    x_r = x_d + reference_offset

        i.e. ``m x_p'' + b (x_p' - Phi) = e`` with ``Phi(k) = Phi(k-1) + sigma e(k-1) / b``
        (Jung et al. 2004; Duan et al. 2018). Anti-windup (beyond the references, which
        assume a robot that follows): ``x_c`` is clamped to within
        ``variable_impedance.max_lead`` of the measured ``x`` and ``Phi`` is held while
        it is; a speed-limited robot (the arm's interface) would otherwise let the law run
        ahead into a limit cycle. ``Phi`` (m/s) is frozen
        out of contact: in free space the law approaches at ``f_d / b``, without it
        ``Phi`` would wind up to an impact. Zero steady-state error for any ``k_e`` and
        ``x_e``, and the error of a ramp surface adapted away, without estimating the
        environment. Outputs are functions of the state and the offset only (one sample
        of delay). State ``[x_p(k-1), x_p(k-2), Phi]`` (m, m, m/s). No ``estimates``
        output: the law estimates neither ``k_e`` nor ``x_e``.

        ``at_rest`` initialisation: the first command is ``initial_position``.
        ``engaged`` (optional, engaged when unconnected): while it is 0 the controller
        tracks the tool, ``x_p(k-1) = x_p(k-2) = x(k) - x_r`` and ``Phi = 0``, so that force
        control resumes from where the tool is, at rest (bumpless transfer).
        """

        def _construct(self, config: ControllerConfig, initial_position: float = 0.0,
                       converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            self._read = state_reader(T)
            config.validate()
            if config.discretisation != "corrected" or config.initialisation != "at_rest":
                raise ValueError(
                    "controller.kind 'variable-impedance' is discretised with the sample time "
                    "and starts at rest: controller.discretisation must be 'corrected' and "
                    f"controller.initialisation 'at_rest', got {config.discretisation!r}, "
                    f"{config.initialisation!r}")
            self._config = config
            self._x0 = float(initial_position)
            imp = config.impedance
            c = variable_impedance_coefficients(imp.m_d, imp.b_d, config.period)
            self._a1, self._a2, self._b0 = c.a1, c.a2, c.b0
            self._b = imp.b_d
            self._sigma_over_b = config.variable_impedance.sigma / imp.b_d
            self._threshold = config.adaptation.contact_force_threshold
            self._max_lead = config.variable_impedance.max_lead
            x_p0 = self._x0 - config.x_d
            self.declare_contract_inputs()
            self._state = self.DeclareDiscreteState(np.array([x_p0, x_p0, 0.0]))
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
            return ["x_p1", "x_p2", "Phi"]

        def _reference(self, context):
            if self._offset_port.HasValue(context):
                return self._config.x_d + self._offset_port.Eval(context)[0]
            return self._config.x_d

        def _update(self, context, discrete_state):
            f = self._force_port.Eval(context)[0]
            x = self._position_port.Eval(context)[0]
            x_p1, x_p2, phi = self._read(context, self._state)
            check_measurement(f, "force_measured", context.get_time())
            check_measurement(x, "position_measured", context.get_time())
            out = discrete_state.get_mutable_vector(self._state)
            if self._engaged_port.HasValue(context) and \
                    not self._engaged_port.Eval(context)[0] > 0.5:
                x_p = x - self._reference(context)
                out.SetFromVector(vector([x_p, x_p, 0.0 * x_p], x_p))
                return
            e = self._config.f_d - f
            x_p = self._a1 * x_p1 + self._a2 * x_p2 + self._b0 * (e + self._b * phi)
            # Anti-windup: the command stays within max_lead of the tool, Phi held meanwhile.
            x_r = self._reference(context)
            lead = self._max_lead
            x_p_held = drake_min(drake_max(x_p, x - lead - x_r), x + lead - x_r)
            free = (x_p - x_p_held) * (x_p - x_p_held) <= 0.0
            phi_next = if_then_else(f > self._threshold,
                                    if_then_else(free, phi + self._sigma_over_b * e, phi), phi)
            out.SetFromVector(vector([x_p_held, x_p1, phi_next], x_p))

        def _calc_command(self, context, output):
            s = self._read(context, self._state)
            output.SetAtIndex(0, self._reference(context) + s[0])

        def _calc_reference(self, context, output):
            output.SetAtIndex(0, self._reference(context))

    return Impl


VariableImpedanceController = VariableImpedanceController_[None]
