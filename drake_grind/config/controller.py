"""The force controllers' parameters: impedance, adaptation, RLS, variable impedance, PI force.

Part of :mod:`drake_grind.config` (import the names from there).
"""

import dataclasses as dc
import math

from drake_grind.validation import (
    check_choice,
    check_finite,
    check_nonnegative,
    check_positive,
    check_range,
)

DISCRETISATIONS = ("corrected", "printed")
#: Largest distance the adaptive reference may start beyond x^_e (f_d / k^_e), m.
MAX_REFERENCE_OFFSET = 1.0
#: Longest simulated time of a 1-D or arm scenario, s (a grinding pass is ~40 s).
MAX_DURATION = 3600.0
INITIALISATIONS = ("at_rest", "static")
ROBOT_MODELS = ("ideal", "second_order", "delay")


@dc.dataclass
class ImpedanceConfig:
    """Target impedance ``m_d x_p'' + b_d x_p' + k_d x_p = f_d - f``."""

    m_d: float = 3.0  # target mass, kg (Table 1)
    b_d: float = 500.0  # target damping, N s/m (Table 1)
    k_d: float = 2.0e4  # target stiffness, N/m (Table 1)

    def validate(self, prefix: str = "impedance") -> None:
        check_positive(f"{prefix}.m_d", self.m_d, "kg")
        check_nonnegative(f"{prefix}.b_d", self.b_d, "N s/m")
        check_positive(f"{prefix}.k_d", self.k_d, "N/m")


@dc.dataclass
class AdaptationConfig:
    """Online estimate of ``k_e`` and ``x_e``: the paper's gradient law (EQUATIONS.md Section
    3.3; ``r1``, ``r2``); the initial estimates, the projection floor and the contact gate
    are shared with ``controller.kind: rls``."""

    # Today's selector, kept: false is controller.kind fixed, true paper-adaptive; null (the
    # default) follows controller.kind. A value that contradicts controller.kind is an error.
    enabled: bool | None = None
    k_e_hat0: float = 2.0e4  # initial stiffness estimate, N/m (Table 1)
    x_e_hat0: float = 0.013  # initial environment-position estimate, m (Table 1)
    r1: float = 10.0  # gain of the k_e estimate, 1/(m s) (Table 1)
    r2: float = 20.0  # gain of the k_x = k_e x_e estimate, 1/s (Table 1)
    k_e_min: float = 100.0  # projection floor keeping the estimate positive, N/m
    gate_on_contact: bool = True  # estimate only while the force exceeds the threshold
    contact_force_threshold: float = 0.0  # contact gate, N

    def validate(self, prefix: str = "adaptation") -> None:
        check_positive(f"{prefix}.k_e_hat0", self.k_e_hat0, "N/m")
        check_finite(f"{prefix}.x_e_hat0", self.x_e_hat0)
        check_positive(f"{prefix}.r1", self.r1)
        check_positive(f"{prefix}.r2", self.r2)
        check_positive(f"{prefix}.k_e_min", self.k_e_min, "N/m")
        check_nonnegative(f"{prefix}.contact_force_threshold",
                          self.contact_force_threshold, "N")
        if self.k_e_hat0 < self.k_e_min:
            raise ValueError(f"{prefix}.k_e_hat0 must be >= {prefix}.k_e_min "
                             f"({self.k_e_min} N/m), got {self.k_e_hat0} N/m")


#: The force laws a scenario can select with ``controller.kind`` (``drake_grind.systems``).
CONTROLLER_KINDS = ("fixed", "paper-adaptive", "rls", "variable-impedance", "pi-force")


@dc.dataclass
class RlsConfig:
    """Recursive least squares on ``f = k_e x - k_x`` (``controller.kind: rls``).

    The initial covariance is ``diag(k_e_std^2, k_x_std^2) / force_std^2`` (the prior's
    spread over the measurement noise's); the initial estimates, the projection floor and
    the contact gate are ``controller.adaptation``'s.
    """

    # Exponential forgetting factor of both parameters per update (1: none). 0.995 forgets
    # in 0.2 s, but along a path, where the surface moves and the force does not, it drives
    # k^_e to 0: the default forgets by covariance addition on k_x instead (k_x_walk).
    forgetting: float = 1.0
    k_x_walk: float = 0.1  # random walk of k_x = k_e x_e (the surface moving), N/sqrt(s)
    k_e_std: float = 1.0e4  # prior standard deviation of k_e, N/m
    k_x_std: float = 100.0  # prior standard deviation of k_x = k_e x_e, N
    force_std: float = 0.1  # measurement noise of the force, N (scales the covariance)
    # The excitation guard (conditional updating): a sample updates the estimate (and is
    # forgotten) only if the model mispredicts it by more than dead_zone, or if it is
    # informative: the variance of the predicted force, over the noise's, above
    # excitation_min. A tool at rest on a part that the estimate predicts is neither.
    dead_zone: float = 0.05  # N
    excitation_min: float = 0.05  # phi' P phi (dimensionless); above its value at rest
    # A prediction error above reset_error and reset_sigmas standard deviations of the
    # innovation is a change of the environment: the covariance is reset to P0
    reset_error: float = 1.0  # N; 0: never
    reset_sigmas: float = 5.0
    covariance_limit: float = 1.0  # forgetting stops while it would take P past this x P0
    # the reference uses the estimate once both standard deviations are below this fraction
    # of the prior's (the excitation guard); until then it holds the last trusted estimate
    trust_std_ratio: float = 0.1

    def validate(self, prefix: str = "rls", period: float | None = None) -> None:
        check_range(f"{prefix}.forgetting", self.forgetting, 0.9, 1.0, low_inclusive=True)
        check_nonnegative(f"{prefix}.k_x_walk", self.k_x_walk, "N/sqrt(s)")
        check_positive(f"{prefix}.k_e_std", self.k_e_std, "N/m")
        check_positive(f"{prefix}.k_x_std", self.k_x_std, "N")
        check_positive(f"{prefix}.force_std", self.force_std, "N")
        check_nonnegative(f"{prefix}.dead_zone", self.dead_zone, "N")
        check_positive(f"{prefix}.excitation_min", self.excitation_min)
        # phi' P phi of a tool at rest settles near 1/lambda - lambda + sqrt(q) (+ q): below
        # that the updates would never stop. q needs the controller's period: the bound is
        # checked only where the RLS law runs (``period`` given), as the variable-impedance
        # bound is, so that it never refuses a period for another law.
        if period is None:
            floor = -math.inf
        else:
            q = self.k_x_walk ** 2 / self.force_std ** 2 * period
            floor = 1.0 / self.forgetting - self.forgetting + q ** 0.5 + q
        if not self.excitation_min > floor:
            raise ValueError(f"{prefix}.excitation_min must be above where phi' P phi settles "
                             f"for a tool at rest, 1/forgetting - forgetting + sqrt(q) + q = "
                             f"{floor:.4g} (q = k_x_walk^2 T / force_std^2), got "
                             f"{self.excitation_min!r}")
        check_nonnegative(f"{prefix}.reset_error", self.reset_error, "N")
        if 0.0 < self.reset_error <= self.dead_zone:
            raise ValueError(f"{prefix}.reset_error must be 0 (off) or > {prefix}.dead_zone "
                             f"({self.dead_zone} N), got {self.reset_error} N")
        check_range(f"{prefix}.reset_sigmas", self.reset_sigmas, 1.0, 100.0)
        check_range(f"{prefix}.covariance_limit", self.covariance_limit, 1e-6, 1e6)
        check_range(f"{prefix}.trust_std_ratio", self.trust_std_ratio, 0.0, 1.0,
                    low_inclusive=False)


@dc.dataclass
class VariableImpedanceConfig:
    """Adaptive variable impedance (Jung, Hsia, Bonitz 2004; ``controller.kind:
    variable-impedance``): ``controller.impedance``'s ``m_d`` and ``b_d`` with zero target
    stiffness, and the damping term adapted from the force error at rate ``sigma``."""

    sigma: float = 0.01  # update rate of the adaptive damping term per sample (dimensionless)
    # Anti-windup: the command is kept within this of the measured position (and Phi
    # frozen while it is held there): a robot that limits its speed (the arm's 12.5 mm/s)
    # would otherwise let the law run ahead and overshoot, m
    max_lead: float = 2.0e-4

    def validate(self, prefix: str = "variable_impedance", m_d: float | None = None,
                 b_d: float | None = None, period: float | None = None) -> None:
        check_positive(f"{prefix}.sigma", self.sigma)
        check_range(f"{prefix}.max_lead", self.max_lead, 0.0, 0.02, "m", low_inclusive=False)
        if m_d is not None and b_d is not None and period is not None:
            # Routh on m s^3 + b s^2 + k_e s + (sigma / T) k_e: sigma < b T / m, for every k_e
            bound = b_d * period / m_d
            if not self.sigma < bound:
                raise ValueError(f"{prefix}.sigma must be in (0, {bound:.4g}) (b_d T / m_d, the "
                                 f"loop's Routh bound for every k_e), got {self.sigma!r}")


@dc.dataclass
class PiForceConfig:
    """Integral force control with a proportional term (``controller.kind: pi-force``): the
    position correction is ``k_p e_f + k_i sum(e_f) T`` of the low-passed force error ``e_f``.

    Defaults: ``drake_grind.analysis.frequency.tune_pi_force`` for a 5 Hz crossover and a
    60 deg phase margin of the 1-D loop at k_e = 15000 N/m (ideal robot, 1 ms), the force
    error filtered at 5 Hz.
    """

    k_p: float = 2.441e-5  # proportional gain, m/N
    k_i: float = 2.849e-3  # integral gain, m/(N s) (the free-space approach speed per N)
    lowpass_hz: float = 5.0  # first-order low-pass of the force error, Hz (0: off)
    # Anti-windup: the command is kept within this of the measured position (the integral
    # clamped), m (see variable_impedance.max_lead)
    max_lead: float = 2.0e-4

    def validate(self, prefix: str = "pi_force", period: float | None = None) -> None:
        check_nonnegative(f"{prefix}.k_p", self.k_p, "m/N")
        check_positive(f"{prefix}.k_i", self.k_i, "m/(N s)")
        check_nonnegative(f"{prefix}.lowpass_hz", self.lowpass_hz, "Hz")
        check_range(f"{prefix}.max_lead", self.max_lead, 0.0, 0.02, "m", low_inclusive=False)
        if period is not None and self.lowpass_hz >= 0.5 / period:
            raise ValueError(f"{prefix}.lowpass_hz must be below the Nyquist frequency "
                             f"{0.5 / period:g} Hz of controller.period, got {self.lowpass_hz} Hz")


@dc.dataclass
class ControllerConfig:
    """The force controller along the tool axis: its law (``kind``) and parameters."""

    # The law (drake_grind.systems): "fixed" (impedance, fixed reference x_d), "paper-adaptive"
    # (the paper's estimator), "rls", "variable-impedance", "pi-force"; "auto": paper-adaptive,
    # or fixed when adaptation.enabled is false (today's selector)
    kind: str = "auto"
    f_d: float = 5.0  # desired contact force, N (Section 3.4)
    period: float = 1.0e-3  # controller sample time, s (Table 1)
    discretisation: str = "corrected"  # "corrected" (with T) or "printed" (the paper's Eq. 38)
    # "at_rest": the first command is the robot's position; "static": the paper's Eq. 39
    initialisation: str = "at_rest"
    x_d: float = 0.01025  # fixed reference when adaptation is off, m
    impedance: ImpedanceConfig = dc.field(default_factory=ImpedanceConfig)
    adaptation: AdaptationConfig = dc.field(default_factory=AdaptationConfig)
    rls: RlsConfig = dc.field(default_factory=RlsConfig)
    variable_impedance: VariableImpedanceConfig = dc.field(
        default_factory=VariableImpedanceConfig)
    pi_force: PiForceConfig = dc.field(default_factory=PiForceConfig)

    @property
    def resolved_kind(self) -> str:
        """The law that runs: ``kind``, with ``"auto"`` resolved by ``adaptation.enabled``
        (``fixed`` when it is false, else ``paper-adaptive``)."""
        if self.kind != "auto":
            return self.kind
        return "fixed" if self.adaptation.enabled is False else "paper-adaptive"

    @property
    def estimates_environment(self) -> bool:
        """Whether the law estimates ``k_e`` and ``x_e`` (paper-adaptive, rls)."""
        return self.resolved_kind in ("paper-adaptive", "rls")

    def validate(self, prefix: str = "controller") -> None:
        check_choice(f"{prefix}.kind", self.kind, ("auto", *CONTROLLER_KINDS))
        enabled = self.adaptation.enabled
        if enabled is not None and not isinstance(enabled, bool):
            raise ValueError(f"{prefix}.adaptation.enabled must be true, false or null, "
                             f"got {enabled!r}")
        if enabled is not None and self.kind != "auto":
            implied = "paper-adaptive" if enabled else "fixed"
            if self.kind != implied:
                raise ValueError(
                    f"{prefix}.adaptation.enabled = {str(enabled).lower()} (which selects "
                    f"{implied!r}) contradicts {prefix}.kind = {self.kind!r}; set only "
                    f"{prefix}.kind (leave {prefix}.adaptation.enabled null)")
        check_positive(f"{prefix}.f_d", self.f_d, "N")
        check_range(f"{prefix}.period", self.period, 0.0, 1.0, "s", low_inclusive=False)
        check_choice(f"{prefix}.discretisation", self.discretisation, DISCRETISATIONS)
        check_choice(f"{prefix}.initialisation", self.initialisation, INITIALISATIONS)
        check_finite(f"{prefix}.x_d", self.x_d)
        self.impedance.validate(f"{prefix}.impedance")
        self.adaptation.validate(f"{prefix}.adaptation")
        self.rls.validate(f"{prefix}.rls",
                          period=self.period if self.resolved_kind == "rls" else None)
        # the bound that couples the law to the impedance only where that law runs
        vi = self.resolved_kind == "variable-impedance"
        self.variable_impedance.validate(f"{prefix}.variable_impedance",
                                         m_d=self.impedance.m_d if vi else None,
                                         b_d=self.impedance.b_d, period=self.period)
        self.pi_force.validate(f"{prefix}.pi_force", period=self.period)
