"""Impedance control with a recursive-least-squares estimate of the environment
(``controller.kind: rls``).

The paper's reference ``x^_d = x^_e + f_d / k^_e`` (EQUATIONS.md 3.3), with ``k_e`` and
``x_e`` identified by guarded RLS with forgetting (:mod:`drake_grind.models.rls`) instead
of the paper's gradient law, which tracks the force but does not identify the environment
(no persistent excitation). A ``TemplateSystem``: it converts to AutoDiffXd
(``Linearize``) and symbolic.Expression.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_grind.config import ControllerConfig
from drake_grind.models.adaptive import reference_from_estimates
from drake_grind.models.impedance import discrete_coefficients, printed_eq38_coefficients
from drake_grind.models.rls import rls_initial_covariance, rls_step, rls_trusted
from drake_grind.models.scalar import if_then_else
from drake_grind.systems._common import (
    ForceControllerPorts,
    check_measurement,
    state_reader,
    vector,
)

__all__ = ["RlsImpedanceController", "RlsImpedanceController_"]


@TemplateSystem.define("RlsImpedanceController_")
def RlsImpedanceController_(T):
    class Impl(ForceControllerPorts, LeafSystem_[T]):
        """Impedance around ``x^_e + f_d / k^_e``, with ``k^_e``, ``x^_e`` from guarded RLS.

        .. pydrake_system::

            name: RlsImpedanceController
            input_ports:
            - force_measured
            - position_measured
            - reference_offset (optional; not used)
            - engaged (optional)
            output_ports:
            - position_command
            - estimates
            - reference

        Every period ``T`` (an event at t = 0, T, 2T, ...), with ``f`` and ``x`` the
        inputs::

            theta = [k^_e, k^_x], P  <- rls_step(theta, P, x(k), f(k))   (models.rls)
            trusted  = sqrt(P11 / P0_11) <= r and sqrt(P22 / P0_22) <= r
            [k_a, x_a] <- [k^_e, k^_x / k^_e]      if trusted
                          [k_a,  x(k) - f(k) / k_a] else, in contact
                          held                      else
            x^_d(k)  = x_a + f_d / k_a
            x_c(k)   = [(2m + bT) x_c(k-1) - m x_c(k-2) + T^2 (e(k) + k_d x^_d(k))]
                       / (m + bT + k_d T^2)

        RLS (Ljung and Soederstroem 1983; Aastroem and Wittenmark, *Adaptive Control*,
        1995) on ``f = k_e x - k_x``, regressor ``[x, -1]``, with forgetting (exponential,
        ``rls.forgetting``, off by default, and by covariance addition on ``k_x``,
        ``rls.k_x_walk``: the surface moves along a path, its stiffness does not), gated
        by contact, with a dead zone (conditional updating: no update, and no forgetting,
        while the prediction error is within the noise), a bound on the covariance and a
        reset of it on a large prediction error (an environment change). The excitation
        guard: the reference uses the estimate only once both parameters are identified
        (``r = rls.trust_std_ratio`` of the prior's standard deviation): a single contact
        sample does not determine two parameters, and a reference from it would pull the
        tool off the part. Until then (from the start, and after a reset) the stiffness
        is the last trusted one (initially ``adaptation.k_e_hat0``) and, in contact, the
        surface is where the measured force puts it with that stiffness, ``x - f / k_a``:
        the reference ``x + (f_d - f) / k_a`` then tracks the force as the paper's law
        does on its line of equilibria (EQUATIONS.md 3.3), whatever ``k_e``; out of
        contact it is held (initially ``x_e_hat0``).

        The impedance is the corrected discrete law (or the printed Eq. 38 with
        ``discretisation: printed``) written on the command ``x_c`` with the reference in
        the stiffness term, ``m x_c'' + b x_c' + k_d (x_c - x^_d) = e``: for a constant
        reference it is the paper's law, and a new estimate moves the command through
        the impedance instead of by a jump. State ``[x_c(k-1), x_c(k-2), k^_e, k^_x, P11,
        P12, P22, k_a, x_a]`` (m, m, N/m, N, 1/m^2, 1/m, 1, N/m, m). Output ``estimates``
        is the RLS estimate ``[k^_e, k^_x / k^_e]``; ``reference`` is ``x^_d``. Outputs
        are functions of the state only (one sample of delay). ``reference_offset`` is
        not used: as for the paper's law, the estimate ``x^_e`` carried from one taught
        point to the next is the trajectory's compensation.

        Initialisation ``at_rest``: the first command is ``initial_position``;
        ``static``: ``x_c = x^_d(0) + f_d / k_d`` (the paper's Eq. 39). ``engaged``
        (optional, engaged when unconnected): while it is 0 the controller tracks the
        tool: the command is where the tool is, ``k^_e`` and ``k_a`` are held, ``x^_e``
        and ``x_a`` are where the measured force puts the surface (``x - f / k``), ``P``
        is held.
        """

        def _construct(self, config: ControllerConfig, initial_position: float = 0.0,
                       converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            self._read = state_reader(T)
            config.validate()
            self._config = config
            self._x0 = float(initial_position)
            imp, ad, rls = config.impedance, config.adaptation, config.rls
            if config.discretisation == "corrected":
                c = discrete_coefficients(imp.m_d, imp.b_d, imp.k_d, config.period)
            else:
                c = printed_eq38_coefficients(imp.m_d, imp.b_d, imp.k_d)
            self._a1, self._a2, self._b0 = c.a1, c.a2, c.b0
            self._k_d = imp.k_d
            self._P0 = rls_initial_covariance(rls.k_e_std, rls.k_x_std, rls.force_std)
            self._rls = dict(forgetting=rls.forgetting,
                             k_x_walk=rls.k_x_walk ** 2 * config.period / rls.force_std ** 2,
                             dead_zone=rls.dead_zone,
                             excitation_min=rls.excitation_min,
                             reset_error=rls.reset_error, reset_sigmas=rls.reset_sigmas,
                             force_std=rls.force_std, P0=self._P0,
                             covariance_limit=rls.covariance_limit, k_e_min=ad.k_e_min,
                             contact_force_threshold=ad.contact_force_threshold,
                             gate_on_contact=ad.gate_on_contact)
            x_d0 = reference_from_estimates(config.f_d, ad.k_e_hat0, ad.x_e_hat0)
            x_c0 = self._x0 if config.initialisation == "at_rest" else \
                x_d0 + config.f_d / imp.k_d
            k0, x_e0 = ad.k_e_hat0, ad.x_e_hat0
            self.declare_contract_inputs()
            self._state = self.DeclareDiscreteState(np.array(
                [x_c0, x_c0, k0, k0 * x_e0, *self._P0, k0, x_e0]))
            self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0, self._update)
            state_only = {self.xd_ticket()}
            self._command_port = self.DeclareVectorOutputPort(
                "position_command", 1, self._calc_command, prerequisites_of_calc=state_only)
            self._estimates_port = self.DeclareVectorOutputPort(
                "estimates", 2, self._calc_estimates, prerequisites_of_calc=state_only)
            self._reference_port = self.DeclareVectorOutputPort(
                "reference", 1, self._calc_reference, prerequisites_of_calc=state_only)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._config, other._x0, converter=converter)

        def get_estimates_output_port(self):
            return self._estimates_port

        @property
        def config(self) -> ControllerConfig:
            return self._config

        @property
        def initial_covariance(self) -> tuple:
            """``(P11, P12, P22)`` of ``P0``."""
            return self._P0

        def discrete_state_names(self) -> list[str]:
            """Names of the discrete state, in order."""
            return ["x_c1", "x_c2", "k_e_hat", "k_x_hat", "P11", "P12", "P22", "k_e_ref",
                    "x_e_ref"]

        def _update(self, context, discrete_state):
            f = self._force_port.Eval(context)[0]
            x = self._position_port.Eval(context)[0]
            x_c1, x_c2, k_e, k_x, P11, P12, P22, k_a, x_a = self._read(context, self._state)
            check_measurement(f, "force_measured", context.get_time())
            check_measurement(x, "position_measured", context.get_time())
            out = discrete_state.get_mutable_vector(self._state)
            if self._engaged_port.HasValue(context) and \
                    not self._engaged_port.Eval(context)[0] > 0.5:
                out.SetFromVector(vector(
                    [x, x, k_e, k_e * x - f, P11, P12, P22, k_a, x - f / k_a], x))
                return
            k_e, k_x, P11, P12, P22 = rls_step(k_e, k_x, P11, P12, P22, x, f, **self._rls)
            trusted = rls_trusted(P11, P22, self._P0, self._config.rls.trust_std_ratio)
            ad = self._config.adaptation
            x_a = if_then_else(f > ad.contact_force_threshold, x - f / k_a, x_a) \
                if ad.gate_on_contact else x - f / k_a
            x_a = if_then_else(trusted, k_x / k_e, x_a)
            k_a = if_then_else(trusted, k_e, k_a)
            x_d = reference_from_estimates(self._config.f_d, k_a, x_a)
            e = self._config.f_d - f
            x_c = self._a1 * x_c1 + self._a2 * x_c2 + self._b0 * (e + self._k_d * x_d)
            out.SetFromVector(vector([x_c, x_c1, k_e, k_x, P11, P12, P22, k_a, x_a], x_c))

        def _calc_command(self, context, output):
            output.SetAtIndex(0, self._read(context, self._state)[0])

        def _calc_estimates(self, context, output):
            s = self._read(context, self._state)
            output.SetAtIndex(0, s[2])
            output.SetAtIndex(1, s[3] / s[2])

        def _calc_reference(self, context, output):
            s = self._read(context, self._state)
            output.SetAtIndex(0, reference_from_estimates(self._config.f_d, s[7], s[8]))

    return Impl


RlsImpedanceController = RlsImpedanceController_[None]
