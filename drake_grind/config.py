"""Typed configuration of the controller, the environment and the robot loop.

These dataclasses are the schema of the scenario YAML files (loaded with
pydrake's ``yaml_load_typed``; see :mod:`drake_grind.scenarios`) and the
parameters of the Drake systems in :mod:`drake_grind.systems`. Every field is
SI; its unit is in the comment beside it. Defaults are the paper's Table 1.

``validate()`` on each raises ``ValueError`` naming the field and its allowed
range; the systems call it, so a bad value is caught before a simulation runs.
"""


import dataclasses as dc
import math

from drake_grind.validation import (
    check_choice,
    check_finite,
    check_int_range,
    check_model_file,
    check_name,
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


@dc.dataclass
class Step:
    """A step of a piecewise-constant schedule."""

    time: float = 0.0  # when the new value takes effect, s
    value: float = 0.0  # the new value, SI unit of the scheduled quantity


@dc.dataclass
class EnvironmentConfig:
    """1-D unilateral spring ``f = k_e max(x - x_e, 0)`` (+ damping while in contact)."""

    k_e: float = 15000.0  # environment stiffness, N/m (Section 3.4)
    x_e: float = 0.010  # surface position along the normal, m (Section 3.4)
    b_e: float = 0.0  # contact damping, N s/m (0: none, as in the paper)
    k_e_steps: list[Step] = dc.field(default_factory=list)  # later values of k_e, N/m
    x_e_steps: list[Step] = dc.field(default_factory=list)  # later values of x_e, m

    def validate(self, prefix: str = "environment") -> None:
        check_positive(f"{prefix}.k_e", self.k_e, "N/m")
        check_finite(f"{prefix}.x_e", self.x_e)
        check_nonnegative(f"{prefix}.b_e", self.b_e, "N s/m")
        for name, steps, positive in (("k_e_steps", self.k_e_steps, True),
                                      ("x_e_steps", self.x_e_steps, False)):
            last = 0.0
            for i, s in enumerate(steps):
                t = check_nonnegative(f"{prefix}.{name}[{i}].time", s.time, "s")
                if t < last:
                    raise ValueError(f"{prefix}.{name}[{i}].time must be >= the previous "
                                     f"step's time ({last} s), got {t} s")
                last = t
                if positive:
                    check_positive(f"{prefix}.{name}[{i}].value", s.value, "N/m")
                else:
                    check_finite(f"{prefix}.{name}[{i}].value", s.value)

    def step_times(self) -> list[float]:
        """Sorted times of all scheduled steps, s."""
        return sorted({s.time for s in self.k_e_steps} | {s.time for s in self.x_e_steps})


@dc.dataclass
class RobotLoopConfig:
    """The robot's inner position loop along the normal."""

    model: str = "ideal"  # "ideal" | "second_order" | "delay"
    bandwidth_hz: float = 20.0  # natural frequency of "second_order", Hz
    damping_ratio: float = 1.0  # damping ratio of "second_order"
    delay_samples: int = 1  # extra samples of pure delay for "delay"
    x0: float = 0.0  # initial tool position along the normal (at rest), m

    def validate(self, prefix: str = "robot", period: float | None = None) -> None:
        check_choice(f"{prefix}.model", self.model, ROBOT_MODELS)
        check_positive(f"{prefix}.bandwidth_hz", self.bandwidth_hz, "Hz")
        check_positive(f"{prefix}.damping_ratio", self.damping_ratio)
        check_int_range(f"{prefix}.delay_samples", self.delay_samples, 1, 1000)
        check_finite(f"{prefix}.x0", self.x0)
        if period is not None and self.model == "second_order":
            nyquist = 0.5 / period
            if self.bandwidth_hz >= nyquist:
                raise ValueError(f"{prefix}.bandwidth_hz must be below the Nyquist frequency "
                                 f"{nyquist:g} Hz of the controller period, "
                                 f"got {self.bandwidth_hz} Hz")


# --------------------------------------------------------------------------------------
# Safety: the approach, the supervisor's limits, and injected faults (every scenario kind).
# --------------------------------------------------------------------------------------

APPROACH_MODES = ("guarded", "controller")
FAULT_KINDS = ("spike", "dropout", "stale", "saturation", "bias_drift", "zeros", "nan",
               "noise", "contact_loss", "stiffness_step", "estimator")
SENSOR_FAULTS = ("spike", "dropout", "stale", "saturation", "bias_drift", "zeros", "nan",
                 "noise")


@dc.dataclass
class ApproachConfig:
    """How the tool reaches the surface from its stand-off, and leaves it at the end.

    ``guarded`` (what commercial force control does): the supervisor moves the tool along
    the normal at ``speed`` until the measured force exceeds ``contact_force``, then hands
    over to the force controller (bumpless: the controller starts from where the tool is).
    ``controller``: the impedance law itself drives the approach from the start (the
    paper's Section 3.4 simulation, whose impact this reproduces).
    """

    mode: str = "guarded"  # "guarded" | "controller"
    speed: float = 0.01  # approach (and re-approach) speed, m/s (below the interface's 12.5)
    contact_force: float = 1.0  # measured force that ends the approach, N
    max_travel: float = 0.03  # no contact within this travel: stop (no part there), m
    retract: bool = False  # retract along the normal when the program ends
    retract_speed: float = 0.025  # m/s
    retract_distance: float = 0.01  # m, from where the tool is when it starts retracting
    # Two-stage touch-down (guarded): at `speed` to `standoff` before the taught surface,
    # then at `final_speed`; after contact the supervisor presses on at `final_speed`
    # (slowing as the force nears its target) until the force reaches
    # touchdown_fraction * f_d, then hands over (0: hand over at contact).
    standoff: float = 0.001  # m before the taught surface where the slow stage starts
    final_speed: float = 0.002  # m/s, the slow final approach and the touch-down
    touchdown_fraction: float = 0.9  # of f_d, where the force controller takes over
    reapproach_speed: float = 0.001  # m/s, beyond where the surface was last seen
    # Contact: the measured force above max(contact_force, noise_sigmas * sigma) (sigma:
    # the sensor's configured noise) for contact_confirm_samples periods with the tool
    # held; a detection that does not last returns to approaching.
    noise_sigmas: float = 5.0
    contact_confirm_samples: int = 5

    def validate(self, prefix: str = "approach") -> None:
        check_choice(f"{prefix}.mode", self.mode, APPROACH_MODES)
        check_range(f"{prefix}.speed", self.speed, 0.0, 0.1, "m/s", low_inclusive=False)
        check_range(f"{prefix}.contact_force", self.contact_force, 0.0, 100.0, "N",
                    low_inclusive=False)
        check_range(f"{prefix}.max_travel", self.max_travel, 0.0, 1.0, "m", low_inclusive=False)
        check_range(f"{prefix}.retract_speed", self.retract_speed, 0.0, 0.5, "m/s",
                    low_inclusive=False)
        check_range(f"{prefix}.retract_distance", self.retract_distance, 0.0, 0.5, "m",
                    low_inclusive=False)
        check_range(f"{prefix}.standoff", self.standoff, 0.0, 0.1, "m")
        check_range(f"{prefix}.final_speed", self.final_speed, 0.0, self.speed, "m/s",
                    low_inclusive=False)
        check_range(f"{prefix}.touchdown_fraction", self.touchdown_fraction, 0.0, 1.0)
        check_range(f"{prefix}.reapproach_speed", self.reapproach_speed, 0.0, self.speed,
                    "m/s", low_inclusive=False)
        check_range(f"{prefix}.noise_sigmas", self.noise_sigmas, 0.0, 100.0)
        check_int_range(f"{prefix}.contact_confirm_samples", self.contact_confirm_samples,
                        1, 1000)


@dc.dataclass
class SafetyConfig:
    """The safety supervisor between the sensor, the controller and the robot.

    Every control period it checks the measured force (limit, contact loss) and the
    sensor's health (non-finite, stale, spike, saturation), and the controller's command
    (finite, step, offset); each event is logged with its time and reason. Reactions:
    force limit, saturation, a bad command, no contact within the approach travel, or a
    sensor invalid for longer than ``sensor_timeout``: stop (retract and end the run);
    a spike below the limit: the sample is rejected (the controller sees the last good
    one); a non-finite or stale reading: hold (the tool stops where it is, the estimator
    is frozen) until the sensor is back; contact lost while the program expects it:
    re-approach at the approach speed.
    """

    enabled: bool = True  # False: no supervisor (to see what it prevents)
    force_limit: float = 22.0  # largest measured normal force, N (the tool's rating, Table 2)
    contact_loss_force: float = 0.3  # below this while contact is expected ..., N
    contact_loss_time: float = 0.02  # ... this long: contact lost, re-approach, s
    spike_step: float = 3.0  # a one-sample jump of the reading above this is a spike, N
    max_reject_samples: int = 5  # a jump that persists longer is taken as real
    stale_samples: int = 20  # the same sensor sample this many periods: stale
    sensor_timeout: float = 0.05  # invalid or stale longer than this: stop, s
    max_command_step: float = 0.001  # largest change of the command in one period, m
    max_command_offset: float = 0.02  # largest |command - measured position|, m
    # A run ends "completed" only if it was in contact (true force > 0) for at least
    # 1 - max_out_of_contact_fraction of its grinding time, else "incomplete: <why>".
    max_out_of_contact_fraction: float = 0.1
    # Rise rate (touch-down, force control, re-approach): r, the smaller of the
    # least-squares slopes of the two halves of the last force_rate_window samples; stop
    # when r > max(force_rate_floor, noise_sigmas x the slope's noise spread) and
    # f + r * reaction_time > force_limit (0 samples: no rate check).
    force_rate_window: int = 20  # samples (even; two halves)
    force_rate_floor: float = 100.0  # smallest rise rate acted on, N/s
    reaction_time: float = 0.03  # what the controller and robot need to turn a rise, s

    def validate(self, prefix: str = "safety") -> None:
        check_range(f"{prefix}.force_limit", self.force_limit, 0.0, 1.0e4, "N",
                    low_inclusive=False)
        check_range(f"{prefix}.contact_loss_force", self.contact_loss_force, 0.0,
                    self.force_limit, "N")
        check_range(f"{prefix}.contact_loss_time", self.contact_loss_time, 0.0, 10.0, "s",
                    low_inclusive=False)
        check_range(f"{prefix}.spike_step", self.spike_step, 0.0, 1.0e4, "N",
                    low_inclusive=False)
        check_int_range(f"{prefix}.max_reject_samples", self.max_reject_samples, 1, 1000)
        check_int_range(f"{prefix}.stale_samples", self.stale_samples, 2, 100000)
        check_range(f"{prefix}.sensor_timeout", self.sensor_timeout, 0.0, 10.0, "s",
                    low_inclusive=False)
        check_range(f"{prefix}.max_command_step", self.max_command_step, 0.0, 0.1, "m",
                    low_inclusive=False)
        check_range(f"{prefix}.max_command_offset", self.max_command_offset, 0.0, 1.0, "m",
                    low_inclusive=False)
        check_range(f"{prefix}.max_out_of_contact_fraction",
                    self.max_out_of_contact_fraction, 0.0, 1.0)
        n = check_int_range(f"{prefix}.force_rate_window", self.force_rate_window, 0, 1000)
        if n and (n < 4 or n % 2):
            raise ValueError(f"{prefix}.force_rate_window must be 0 (off) or an even "
                             f"integer in [4, 1000], got {n}")
        check_range(f"{prefix}.force_rate_floor", self.force_rate_floor, 0.0, 1.0e6, "N/s",
                    low_inclusive=False)
        check_range(f"{prefix}.reaction_time", self.reaction_time, 0.0, 1.0, "s",
                    low_inclusive=False)


@dc.dataclass
class FaultConfig:
    """A fault injected into a run: its kind, when it starts, how long it lasts, its size.

    Kinds and the field that sizes each (the others are ignored):

    - ``spike``: the normal force reading jumps by ``force_N``;
    - ``dropout``: the sensor sends nothing (reading zero, sample counter stalled);
    - ``stale``: the sensor repeats its last sample (reading and counter frozen);
    - ``saturation``: the force range drops to ``range_N`` per axis;
    - ``bias_drift``: the normal force bias grows at ``rate_N_per_s``, and is re-tared at
      the end of the fault;
    - ``zeros``: the sensor reads zero on every channel, new samples still arriving (a
      dead gauge amplifier);
    - ``nan``: the sensor reads NaN on every channel, new samples still arriving;
    - ``noise``: Gaussian noise of standard deviation ``force_N`` is added to the normal
      force reading;
    - ``contact_loss``: the surface moves ``distance`` away along the normal at ``speed``
      (0: at once), stays there until ``start + duration`` and comes back at ``speed``;
    - ``stiffness_step``: the surface stiffness is multiplied by ``factor`` (``duration``
      0: for the rest of the run; 1000 is the literal reading of the paper's "K_e = 10");
    - ``estimator``: the adaptation gains are multiplied by ``factor`` and, if
      ``k_e_hat0`` > 0, the initial stiffness estimate is set to it (for the whole run:
      ``start`` must be 0, ``duration`` is not used).
    """

    kind: str = "spike"  # one of FAULT_KINDS
    start: float = 1.5  # s
    duration: float = 0.005  # s (0: to the end of the run, stiffness_step only)
    force_N: float = 1000.0  # spike: jump of the reading, N; noise: its standard deviation, N
    range_N: float = 10.0  # saturation: force range per axis during the fault, N
    rate_N_per_s: float = 20.0  # bias_drift: growth of the normal force bias, N/s
    distance: float = 0.005  # contact_loss: how far the surface moves away, m
    speed: float = 0.01  # contact_loss: how fast it moves away and back, m/s (0: at once)
    factor: float = 1000.0  # stiffness_step: stiffness factor; estimator: gain factor
    k_e_hat0: float = 0.0  # estimator: initial stiffness estimate, N/m (0: unchanged)

    def validate(self, prefix: str = "fault") -> None:
        check_choice(f"{prefix}.kind", self.kind, FAULT_KINDS)
        check_nonnegative(f"{prefix}.start", self.start, "s")
        check_nonnegative(f"{prefix}.duration", self.duration, "s")
        if self.duration == 0.0 and self.kind not in ("stiffness_step", "estimator"):
            raise ValueError(f"{prefix}.duration must be > 0 s for kind {self.kind!r} "
                             "(0, for the rest of the run, is for stiffness_step and "
                             "estimator only)")
        if self.kind == "spike":
            check_finite(f"{prefix}.force_N", self.force_N)
        elif self.kind == "noise":
            # the noise's standard deviation
            check_range(f"{prefix}.force_N", self.force_N, 0.0, 100.0, "N",
                        low_inclusive=False)
        elif self.kind == "saturation":
            check_positive(f"{prefix}.range_N", self.range_N, "N")
        elif self.kind == "bias_drift":
            check_finite(f"{prefix}.rate_N_per_s", self.rate_N_per_s)
        elif self.kind == "contact_loss":
            check_range(f"{prefix}.distance", self.distance, 0.0, 0.1, "m",
                        low_inclusive=False)
            check_range(f"{prefix}.speed", self.speed, 0.0, 10.0, "m/s")
        elif self.kind in ("stiffness_step", "estimator"):
            check_range(f"{prefix}.factor", self.factor, 0.0, 1.0e9, low_inclusive=False)
        if self.kind == "estimator":
            check_nonnegative(f"{prefix}.k_e_hat0", self.k_e_hat0, "N/m")
            if self.start != 0.0:
                raise ValueError(f"{prefix}.start must be 0 for kind 'estimator' (the gains "
                                 f"and the initial estimate apply from the start), "
                                 f"got {self.start} s")

    @property
    def end(self) -> float:
        """End of the fault, s (inf for a stiffness step with duration 0)."""
        return self.start + self.duration if self.duration > 0.0 else float("inf")

    @property
    def effect_end(self) -> float:
        """When the fault has no effect any more, s: its end, or for a contact loss the
        surface back in place (it returns at ``speed`` from ``end``)."""
        if self.kind == "contact_loss" and self.speed > 0.0:
            return self.end + min(self.distance, self.speed * self.duration) / self.speed
        return self.end


def _check_rated_force(controller, safety) -> None:
    """The desired force must be below the supervisor's limit, the tool's rating; the
    adaptive reference ``x^_e + f_d / k^_e`` must start within a metre of ``x^_e`` (an
    estimate near zero puts it kilometres into the part). Scenario-level checks: an
    injected estimator fault may break the second on purpose."""
    safety.validate()
    f_d = check_finite("controller.f_d", controller.f_d)
    if not 0.0 < f_d < safety.force_limit:
        raise ValueError(f"controller.f_d must be in (0, {safety.force_limit:g}) N, below "
                         f"safety.force_limit (the tool's rated force), got {controller.f_d:g} N")
    prefix = "controller"
    ad = controller.adaptation
    if controller.estimates_environment:
        for field, k in (("k_e_hat0", ad.k_e_hat0), ("k_e_min", ad.k_e_min)):
            if check_positive(f"{prefix}.adaptation.{field}", k, "N/m") and \
                    f_d / k > MAX_REFERENCE_OFFSET:
                raise ValueError(
                    f"{prefix}.adaptation.{field} = {k:g} N/m puts the reference "
                    f"f_d / k^_e = {f_d / k:.3g} m beyond x^_e; it must be >= "
                    f"f_d / {MAX_REFERENCE_OFFSET:g} m = {f_d / MAX_REFERENCE_OFFSET:g} N/m")


def _check_sensor_rate(sensor, controller, safety) -> None:
    """A force-control sensor samples at 100 Hz or faster, often enough for the supervisor
    not to take it for stale."""
    check_range("sensor.rate_hz", sensor.rate_hz, 100.0, 1.0e5, "Hz")
    per_sample = 1.0 / (sensor.rate_hz * controller.period)  # control periods per sample
    if per_sample >= safety.stale_samples:
        raise ValueError(f"sensor.rate_hz = {sensor.rate_hz:g} Hz gives a new sample every "
                         f"{per_sample:.0f} control periods: safety.stale_samples "
                         f"({safety.stale_samples}) would take it for stale; sample faster")


def _validate_faults(faults, duration: float | None = None, prefix: str = "faults") -> None:
    """Each fault, then the schedule against the run: a fault must start before the run
    ends (``duration``, s; None: not known at load, checked at build), and two faults of
    one kind must not overlap in time."""
    for i, f in enumerate(faults):
        f.validate(f"{prefix}[{i}]")
    if duration is not None:
        check_fault_schedule(faults, duration, prefix)
    for i, a in enumerate(faults):
        for j in range(i):
            b = faults[j]
            if a.kind == b.kind and a.kind != "estimator" and a.start < b.end \
                    and b.start < a.end:
                raise ValueError(f"{prefix}[{i}] ({a.kind}, {a.start:g} s to {a.end:g} s) "
                                 f"overlaps {prefix}[{j}] ({b.start:g} s to {b.end:g} s): "
                                 "one fault of a kind at a time")


def check_fault_schedule(faults, end: float, prefix: str = "faults",
                         what: str = "duration") -> None:
    """Every fault must start before the run ends at ``end`` (s)."""
    for i, f in enumerate(faults):
        if f.kind != "estimator" and f.start >= end:
            raise ValueError(f"{prefix}[{i}].start = {f.start:g} s is after the run's end "
                             f"({what} {end:g} s)")


@dc.dataclass
class ForceSensorConfig:
    """The 1-D loop's force sensor (ideal by default: the spring's force as it is)."""

    force_bias_N: float = 0.0  # offset of the reading, N
    force_noise_std_N: float = 0.0  # Gaussian noise, N
    force_resolution_N: float = 0.0  # quantisation step (0: none), N
    force_range_N: float = 300.0  # saturation (the reading clips, a flag is set), N
    seed: int = 1  # seed of the noise

    def validate(self, prefix: str = "sensor") -> None:
        check_finite(f"{prefix}.force_bias_N", self.force_bias_N)
        check_nonnegative(f"{prefix}.force_noise_std_N", self.force_noise_std_N, "N")
        check_nonnegative(f"{prefix}.force_resolution_N", self.force_resolution_N, "N")
        check_positive(f"{prefix}.force_range_N", self.force_range_N, "N")
        check_int_range(f"{prefix}.seed", self.seed, 0, 2**31 - 1)

    @property
    def ideal(self) -> bool:
        return (self.force_bias_N == 0.0 and self.force_noise_std_N == 0.0
                and self.force_resolution_N == 0.0)


@dc.dataclass
class LineScenario:
    """A 1-D scenario: controller, environment spring and robot loop along the normal."""

    name: str = "custom"  # short name, used for output folders
    description: str = ""  # one line shown by `drake-grind show`
    duration: float = 5.0  # simulated time, s
    settle_band: float = 0.02  # force settling band, fraction of f_d
    controller: ControllerConfig = dc.field(default_factory=ControllerConfig)
    environment: EnvironmentConfig = dc.field(default_factory=EnvironmentConfig)
    robot: RobotLoopConfig = dc.field(default_factory=RobotLoopConfig)
    sensor: ForceSensorConfig = dc.field(default_factory=ForceSensorConfig)
    # The 1-D loop is the paper's Section 3.4 model: by default the impedance law itself
    # approaches the surface (its impact is the paper's), under the supervisor's limits.
    approach: ApproachConfig = dc.field(
        default_factory=lambda: ApproachConfig(mode="controller"))
    safety: SafetyConfig = dc.field(default_factory=SafetyConfig)
    faults: list[FaultConfig] = dc.field(default_factory=list)  # injected faults

    def validate(self) -> None:
        check_name("name", self.name)
        check_range("duration", self.duration, 0.0, MAX_DURATION, "s", low_inclusive=False)
        check_range("settle_band", self.settle_band, 0.0, 1.0, low_inclusive=False)
        _check_rated_force(self.controller, self.safety)
        self.controller.validate()
        self.environment.validate()
        self.robot.validate(period=self.controller.period)
        self.sensor.validate()
        self.approach.validate()
        self.safety.validate()
        _validate_faults(self.faults, self.duration)


# --------------------------------------------------------------------------------------
# The grinding cell (arm, F/T sensor, gravity compensation, 3-D environment).
# --------------------------------------------------------------------------------------

SURFACE_KINDS = ("plate", "concave_cylinder")
# Defaults of the joint servos; kept in step with drake_grind.cell.robot_models (a test checks).
DEFAULT_JOINT_KP = (1.0e6, 1.0e6, 5.0e5, 1.0e5, 1.0e5, 5.0e4)
DEFAULT_JOINT_KD = (1.2e4, 1.2e4, 4.4e3, 3.5e2, 3.7e2, 5.4e1)
COMPENSATION_MODES = ("identified", "model", "none")


def _check_vec3(name: str, v) -> None:
    if len(v) != 3:
        raise ValueError(f"{name} must have 3 entries, got {len(v)}")
    for i, x in enumerate(v):
        check_finite(f"{name}[{i}]", x)


@dc.dataclass
class FTSensorConfig:
    """The 6-axis F/T instrument (defaults: a typical small strain-gauge sensor)."""

    rate_hz: float = 1000.0  # sample rate, Hz
    force_bias_N: list[float] = dc.field(default_factory=lambda: [0.8, -0.5, 1.2])  # N
    torque_bias_Nm: list[float] = dc.field(default_factory=lambda: [0.02, -0.01, 0.03])  # N m
    force_noise_std_N: float = 0.0  # Gaussian noise per force axis, N
    torque_noise_std_Nm: float = 0.0  # Gaussian noise per torque axis, N m
    force_resolution_N: float = 0.0  # quantisation step (0: none), N
    torque_resolution_Nm: float = 0.0  # quantisation step (0: none), N m
    force_range_N: float = 300.0  # saturation per force axis, N
    torque_range_Nm: float = 10.0  # saturation per torque axis, N m
    lowpass_hz: float = 0.0  # first-order low-pass cut-off (0: off), Hz
    seed: int = 1  # seed of the noise

    def validate(self, prefix: str = "sensor") -> None:
        check_range(f"{prefix}.rate_hz", self.rate_hz, 0.0, 1.0e5, "Hz", low_inclusive=False)
        _check_vec3(f"{prefix}.force_bias_N", self.force_bias_N)
        _check_vec3(f"{prefix}.torque_bias_Nm", self.torque_bias_Nm)
        check_nonnegative(f"{prefix}.force_noise_std_N", self.force_noise_std_N, "N")
        check_nonnegative(f"{prefix}.torque_noise_std_Nm", self.torque_noise_std_Nm, "N m")
        check_nonnegative(f"{prefix}.force_resolution_N", self.force_resolution_N, "N")
        check_nonnegative(f"{prefix}.torque_resolution_Nm", self.torque_resolution_Nm, "N m")
        check_positive(f"{prefix}.force_range_N", self.force_range_N, "N")
        check_positive(f"{prefix}.torque_range_Nm", self.torque_range_Nm, "N m")
        check_nonnegative(f"{prefix}.lowpass_hz", self.lowpass_hz, "Hz")
        if self.lowpass_hz >= 0.5 * self.rate_hz:
            raise ValueError(f"{prefix}.lowpass_hz must be below half the sample rate "
                             f"({0.5 * self.rate_hz:g} Hz), got {self.lowpass_hz} Hz")
        check_int_range(f"{prefix}.seed", self.seed, 0, 2**31 - 1)


@dc.dataclass
class CompensationConfig:
    """Gravity compensation of the F/T reading (EQUATIONS.md Section 4.1)."""

    # "identified": least squares from static poses before the run (the user need not know
    # the tool); "model": the true tool mass, centre of mass and sensor bias; "none": off.
    mode: str = "identified"
    # Also remove the tool's inertial force -m a, with a from an accelerometer in the
    # sensor (beyond the paper, which neglects inertia).
    inertia: bool = True
    poses: int = 12  # static poses used by the identification
    samples_per_pose: int = 50  # readings averaged per pose

    def validate(self, prefix: str = "compensation") -> None:
        check_choice(f"{prefix}.mode", self.mode, COMPENSATION_MODES)
        check_int_range(f"{prefix}.poses", self.poses, 3, 1000)
        check_int_range(f"{prefix}.samples_per_pose", self.samples_per_pose, 1, 100000)


@dc.dataclass
class SurfaceConfig:
    """The workpiece surface the wheel presses on, and its contact law.

    Placement is along the nominal tool axis: the surface is ``x_e`` ahead of the
    TCP's start (the same normal coordinate as the 1-D model).
    """

    kind: str = "plate"  # "plate" | "concave_cylinder"
    radius: float = 0.5  # radius of the concave cylinder, m
    k_e: float = 15000.0  # contact stiffness, N/m
    b_e: float = 0.0  # contact damping, N s/m
    mu: float = 0.0  # tangential grinding-force ratio F_t / F_n (paper: 0.2 to 0.5)
    sliding_speed_eps: float = 1.0e-3  # speed below which F_t is scaled down, m/s
    x_e: float = 0.010  # surface distance ahead of the TCP start along the tool axis, m
    x_e_steps: list[Step] = dc.field(default_factory=list)  # later values of x_e, m
    k_e_steps: list[Step] = dc.field(default_factory=list)  # later values of k_e, N/m
    rim_points: int = 24  # points on the wheel's outer rim checked for penetration

    def validate(self, prefix: str = "surface") -> None:
        check_choice(f"{prefix}.kind", self.kind, SURFACE_KINDS)
        check_positive(f"{prefix}.radius", self.radius, "m")
        EnvironmentConfig(k_e=self.k_e, x_e=self.x_e, b_e=self.b_e, k_e_steps=self.k_e_steps,
                          x_e_steps=self.x_e_steps).validate(prefix)
        check_range(f"{prefix}.mu", self.mu, 0.0, 1.0)
        check_positive(f"{prefix}.sliding_speed_eps", self.sliding_speed_eps, "m/s")
        check_int_range(f"{prefix}.rim_points", self.rim_points, 4, 720)

    def step_times(self) -> list[float]:
        return sorted({s.time for s in self.k_e_steps} | {s.time for s in self.x_e_steps})


@dc.dataclass
class RobotArmConfig:
    """The robot: its model, where it stands, its interface rate, joint servos and tracking
    limit (every cell and job)."""

    # The arm: a URDF or SDF (a path or package://drake_grind/...) with six actuated revolute
    # joints; its joint limits are read from it. Default the project's KR 16; the project
    # also ships a UR10e-class arm, package://drake_grind/ur10e/ur10e.urdf.
    model: str = "package://drake_grind/kr16/kr16.urdf"
    base_frame: str = "base_link"  # the arm's frame welded to the floor
    flange_frame: str = "flange"  # the tool flange (+z out of it): the F/T sensor mounts here
    # Pose of base_frame in the cell: x, y, z (m) and roll, pitch, yaw (deg).
    base_pose: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    # Home configuration, deg (6): where the inverse kinematics starts from (it picks the
    # arm's elbow and wrist configuration); empty: the KR 16's home (required for another arm).
    start_joint_deg: list[float] = dc.field(default_factory=list)
    interface_period: float = 0.004  # robot-interface cycle (KUKA RSI 4 ms), s
    plant_time_step: float = 0.001  # MultibodyPlant discrete step, s
    max_correction_per_cycle_mm: float = 0.05  # largest TCP target step per cycle, mm (12.5 mm/s)
    max_acceleration: float = 1.0  # largest TCP target acceleration, m/s^2
    # Joint servo stiffness (N m/rad) and damping (N m s/rad), A1..A6 (models.DEFAULT_JOINT_*).
    joint_kp: list[float] = dc.field(default_factory=lambda: list(DEFAULT_JOINT_KP))
    joint_kd: list[float] = dc.field(default_factory=lambda: list(DEFAULT_JOINT_KD))
    tracking_error_limit_mm: float = 5.0  # |TCP target - DiffIK pose| that aborts the run, mm

    def validate(self, prefix: str = "arm", controller_period: float | None = None) -> None:
        check_model_file(f"{prefix}.model", self.model, (".urdf", ".sdf"))
        for key in ("base_frame", "flange_frame"):
            if not getattr(self, key):
                raise ValueError(f"{prefix}.{key} must name a frame of the arm model")
        if len(self.base_pose) != 6:
            raise ValueError(f"{prefix}.base_pose must be [x, y, z (m), roll, pitch, yaw "
                             f"(deg)], got {len(self.base_pose)} entries")
        for i, v in enumerate(self.base_pose):
            check_finite(f"{prefix}.base_pose[{i}]", v)
        if self.start_joint_deg:
            if len(self.start_joint_deg) != 6:
                raise ValueError(f"{prefix}.start_joint_deg must have 6 entries (deg), got "
                                 f"{len(self.start_joint_deg)}")
            for i, v in enumerate(self.start_joint_deg):
                check_range(f"{prefix}.start_joint_deg[{i}]", v, -720.0, 720.0, "deg")
        elif self.model != RobotArmConfig.model:
            raise ValueError(f"{prefix}.start_joint_deg must be given (6 joint angles, deg) "
                             f"for an arm other than the KR 16 ({prefix}.model = "
                             f"{self.model!r}): the inverse kinematics starts there")
        check_range(f"{prefix}.interface_period", self.interface_period, 0.0, 0.1, "s",
                    low_inclusive=False)
        check_range(f"{prefix}.plant_time_step", self.plant_time_step, 0.0, 0.01, "s",
                    low_inclusive=False)
        check_positive(f"{prefix}.max_correction_per_cycle_mm",
                       self.max_correction_per_cycle_mm, "mm")
        check_positive(f"{prefix}.max_acceleration", self.max_acceleration, "m/s^2")
        for name, gains, check in (("joint_kp", self.joint_kp, check_positive),
                                   ("joint_kd", self.joint_kd, check_nonnegative)):
            if len(gains) != 6:
                raise ValueError(f"{prefix}.{name} must have 6 entries (A1..A6), "
                                 f"got {len(gains)}")
            for i, g in enumerate(gains):
                check(f"{prefix}.{name}[{i}]", g)
        check_positive(f"{prefix}.tracking_error_limit_mm", self.tracking_error_limit_mm, "mm")
        if controller_period is not None:
            for name, p in (("interface_period", self.interface_period),
                            ("plant_time_step", self.plant_time_step)):
                ratio = p / controller_period
                if abs(ratio - round(ratio)) > 1e-9 and abs(1 / ratio - round(1 / ratio)) > 1e-9:
                    raise ValueError(f"{prefix}.{name} ({p} s) and controller.period "
                                     f"({controller_period} s) must be integer multiples")


@dc.dataclass
class ArmConfig(RobotArmConfig):
    """The robot and, for an arm scenario, the nominal start pose of the tool (a job starts
    above its first taught point instead)."""

    # Nominal TCP start: position in the robot base frame (m) and tool axis direction.
    tcp_start_xyz: list[float] = dc.field(default_factory=lambda: [0.95, 0.0, 0.55])
    tcp_start_abc_deg: list[float] = dc.field(default_factory=lambda: [0.0, 180.0, 0.0])
    tilt_deg: float = 0.0  # wheel tilt about the TCP's y axis, deg (paper: >= theta_min)

    def validate(self, prefix: str = "arm", controller_period: float | None = None) -> None:
        super().validate(prefix, controller_period)
        _check_vec3(f"{prefix}.tcp_start_xyz", self.tcp_start_xyz)
        _check_vec3(f"{prefix}.tcp_start_abc_deg", self.tcp_start_abc_deg)
        check_range(f"{prefix}.tilt_deg", self.tilt_deg, -30.0, 30.0, "deg")


@dc.dataclass
class SweepConfig:
    """An orientation sweep of the nominal tool pose (arm-reorient).

    The TCP moves along the surface so that the tool axis follows the surface
    normal: on a concave cylinder, an arc about the cylinder axis; the sensor's
    A, B, C angles change with it.
    """

    enabled: bool = False  # off: the nominal pose stays at the start
    start_time: float = 1.0  # s
    duration: float = 3.0  # s
    angle_deg: float = 40.0  # total swing about the cylinder axis, deg (centred on start)
    roll_deg: float = 0.0  # extra swing about the tool axis (changes A), deg

    def validate(self, prefix: str = "sweep") -> None:
        check_nonnegative(f"{prefix}.start_time", self.start_time, "s")
        check_positive(f"{prefix}.duration", self.duration, "s")
        check_range(f"{prefix}.angle_deg", self.angle_deg, -120.0, 120.0, "deg")
        check_range(f"{prefix}.roll_deg", self.roll_deg, -180.0, 180.0, "deg")


@dc.dataclass
class ArmScenario:
    """A grinding-cell scenario: the 1-D controller acting through the arm."""

    name: str = "custom-arm"  # short name, used for output folders
    description: str = ""  # one line shown by `drake-grind list`
    duration: float = 5.0  # simulated time, s
    settle_band: float = 0.02  # force settling band, fraction of f_d
    controller: ControllerConfig = dc.field(default_factory=ControllerConfig)
    surface: SurfaceConfig = dc.field(default_factory=SurfaceConfig)
    sensor: FTSensorConfig = dc.field(default_factory=FTSensorConfig)
    compensation: CompensationConfig = dc.field(default_factory=CompensationConfig)
    arm: ArmConfig = dc.field(default_factory=ArmConfig)
    sweep: SweepConfig = dc.field(default_factory=SweepConfig)
    approach: ApproachConfig = dc.field(default_factory=ApproachConfig)
    safety: SafetyConfig = dc.field(default_factory=SafetyConfig)
    faults: list[FaultConfig] = dc.field(default_factory=list)  # injected faults

    def validate(self) -> None:
        check_name("name", self.name)
        check_range("duration", self.duration, 0.0, MAX_DURATION, "s", low_inclusive=False)
        check_range("settle_band", self.settle_band, 0.0, 1.0, low_inclusive=False)
        _check_rated_force(self.controller, self.safety)
        self.controller.validate()
        self.surface.validate()
        self.sensor.validate()
        _check_sensor_rate(self.sensor, self.controller, self.safety)
        self.compensation.validate()
        self.arm.validate(controller_period=self.controller.period)
        self.sweep.validate()
        self.approach.validate()
        self.safety.validate()
        _validate_faults(self.faults, self.duration)
        if self.sweep.enabled and self.surface.kind != "concave_cylinder":
            raise ValueError("sweep.enabled needs surface.kind: concave_cylinder "
                             f"(got {self.surface.kind!r})")


# --------------------------------------------------------------------------------------
# The grinding job (blade patch, scan path, dynamic trajectory, material removal).
# --------------------------------------------------------------------------------------

WORKPIECE_KINDS = ("blade", "grid", "plate", "mesh")
#: File types of ``workpiece.mesh_file`` (read by trimesh, models.mesh_files).
MESH_SUFFIXES = (".stl", ".obj", ".ply")
PATH_KINDS = ("zigzag", "spiral", "hilbert", "slicer")


@dc.dataclass
class WorkpieceConfig:
    """The workpiece surface and where its patch sits in front of the robot."""

    kind: str = "blade"  # "blade" (parametric, the paper's envelope) | "grid" | "plate" | "mesh"
    grid_file: str = ""  # kind "grid": CSV/NPY height grid of z over x, y in mm
    # kind "mesh": a triangle mesh (STL, OBJ, PLY; a path or package://drake_grind/...) of the
    # part, its unit ("m" or "mm"), and the patch to grind given in the mesh's frame: a point
    # on the surface at the patch centre (mm), the outward normal there (out of the material),
    # the direction of the patch's width (empty: the mesh's x axis) and its size [width,
    # height] (mm). The patch is fitted by a least-squares bicubic spline with knots every
    # mesh_knot_spacing_mm (models.mesh_surface).
    mesh_file: str = ""
    mesh_units: str = "m"
    patch_point_mm: list[float] = dc.field(default_factory=list)
    patch_normal: list[float] = dc.field(default_factory=list)
    patch_x_axis: list[float] = dc.field(default_factory=list)
    patch_size_mm: list[float] = dc.field(default_factory=list)
    # Or, instead of patch_point_mm and patch_size_mm, the patch's boundary: points [x, y, z]
    # in the mesh frame (mm, in order, near the surface); ground by path.kind: slicer.
    patch_polygon_mm: list[list[float]] = dc.field(default_factory=list)
    mesh_knot_spacing_mm: float = 50.0  # spline knot spacing, mm (2/3 of the wheel)
    # Patch (x0, y0, width, height) on the surface, mm; empty: the blade's paper patch.
    patch_mm: list[float] = dc.field(default_factory=list)
    # Where the patch centre's surface point lies in the robot base frame, m.
    patch_centre_xyz: list[float] = dc.field(default_factory=lambda: [0.95, 0.0, 0.40])
    k_e: float = 15000.0  # contact stiffness of the part, N/m
    b_e: float = 0.0  # contact damping, N s/m
    mu: float = 0.3  # tangential grinding-force ratio F_t / F_n (paper: 0.2 to 0.5)

    def validate(self, prefix: str = "workpiece") -> None:
        check_choice(f"{prefix}.kind", self.kind, WORKPIECE_KINDS)
        if self.kind == "grid" and not self.grid_file:
            raise ValueError(f"{prefix}.grid_file must name a CSV/NPY file for kind: grid")
        if self.kind == "mesh":
            self._validate_mesh(prefix)
        else:
            for key in ("mesh_file", "patch_point_mm", "patch_normal", "patch_x_axis",
                        "patch_size_mm", "patch_polygon_mm"):
                if getattr(self, key):
                    raise ValueError(f"{prefix}.{key} is only used by kind: mesh (kind is "
                                     f"{self.kind!r})")
        if self.patch_mm and len(self.patch_mm) != 4:
            raise ValueError(f"{prefix}.patch_mm must be [x0, y0, width, height] in mm, "
                             f"got {len(self.patch_mm)} entries")
        for i, v in enumerate(self.patch_mm):
            check_finite(f"{prefix}.patch_mm[{i}]", v)
        if self.patch_mm:
            check_positive(f"{prefix}.patch_mm[2] (width)", self.patch_mm[2], "mm")
            check_positive(f"{prefix}.patch_mm[3] (height)", self.patch_mm[3], "mm")
        _check_vec3(f"{prefix}.patch_centre_xyz", self.patch_centre_xyz)
        check_positive(f"{prefix}.k_e", self.k_e, "N/m")
        check_nonnegative(f"{prefix}.b_e", self.b_e, "N s/m")
        check_range(f"{prefix}.mu", self.mu, 0.0, 1.0)

    def _validate_mesh(self, prefix: str) -> None:
        check_model_file(f"{prefix}.mesh_file", self.mesh_file, MESH_SUFFIXES)
        check_choice(f"{prefix}.mesh_units", self.mesh_units, ("m", "mm"))
        if self.patch_mm:
            raise ValueError(f"{prefix}.patch_mm is for the analytic and grid surfaces; a mesh "
                             f"patch is patch_point_mm, patch_normal and patch_size_mm")
        if self.patch_polygon_mm:
            if self.patch_point_mm or self.patch_size_mm:
                raise ValueError(f"{prefix}.patch_polygon_mm replaces patch_point_mm and "
                                 f"patch_size_mm: give one or the other")
            if len(self.patch_polygon_mm) < 3:
                raise ValueError(f"{prefix}.patch_polygon_mm needs 3 or more points, got "
                                 f"{len(self.patch_polygon_mm)}")
            for i, p in enumerate(self.patch_polygon_mm):
                _check_vec3(f"{prefix}.patch_polygon_mm[{i}]", p)
        else:
            _check_vec3(f"{prefix}.patch_point_mm", self.patch_point_mm)
        for key in ("patch_normal", "patch_x_axis"):
            v = getattr(self, key)
            if key == "patch_x_axis" and not v:
                continue
            _check_vec3(f"{prefix}.{key}", v)
            if not math.hypot(*v) > 1e-9:
                raise ValueError(f"{prefix}.{key} must be a non-zero direction, got {v}")
        if len(self.patch_size_mm) != 2 and not self.patch_polygon_mm:
            raise ValueError(f"{prefix}.patch_size_mm must be [width, height] in mm, got "
                             f"{len(self.patch_size_mm)} entries")
        for i, v in enumerate(self.patch_size_mm):
            check_positive(f"{prefix}.patch_size_mm[{i}]", v, "mm")
        check_range(f"{prefix}.mesh_knot_spacing_mm", self.mesh_knot_spacing_mm, 5.0, 500.0,
                    "mm")

    def mesh_path(self):
        """The mesh file as a ``Path`` (a ``package://drake_grind/`` URL resolved)."""
        return check_model_file("workpiece.mesh_file", self.mesh_file, MESH_SUFFIXES)


@dc.dataclass
class PathConfig:
    """The scan path over the patch and how the TCP moves along it."""

    # "zigzag" | "spiral" | "hilbert" | "slicer" (noether's plane slicer: parallel cuts of
    # the surface at track_spacing_mm, each resampled every grinding_step_mm along the surface)
    kind: str = "zigzag"
    track_spacing_mm: float = 20.0  # between tracks (paper: 20 mm)
    grinding_step_mm: float = 25.0  # between taught points along a track (paper: 25 mm)
    feed_step_mm: float = 20.0  # between taught points of the move to the next track (20 mm)
    hilbert_order: int = 3  # order of the Hilbert curve (kind hilbert)
    slicer_angle_deg: float = 0.0  # kind slicer: direction of the cuts from the patch's x, deg
    # TCP speed along the path, m/s (the paper: 20 passes of ~3 m in 672 s; our zigzag's
    # taught path over the blade patch is 3.63 m)
    feed_speed: float = 0.09
    # Corner zone, mm (KUKA C_DIS, ABB zonedata): the TCP leaves a segment this far before
    # a taught corner and joins the next on a quintic blend (clipped at half of each
    # adjacent segment); 0: no blending, the TCP stops at every corner
    blend_zone_mm: float = 10.0
    # Taught points of a pass (1 to n - 2) passed exactly, at rest (KUKA/ABB `fine`)
    exact_stops: list[int] = dc.field(default_factory=list)
    # The tool's acceleration limit along and across the path (the centripetal one in a
    # blend, the ramps into and out of stops and pass reversals), m/s^2
    max_acceleration: float = 2.0
    max_jerk: float = 50.0  # the tool's jerk limit, m/s^3
    joint_speed_fraction: float = 1.0  # of the arm's joint velocity limits (its URDF), 0 to 1
    # Joint acceleration limits A1..A6, deg/s^2 (KUKA publishes none: estimates for a
    # KR 16-class arm, the main axes slower than the wrist)
    joint_acceleration_limits_deg: list[float] = dc.field(
        default_factory=lambda: [200.0, 200.0, 200.0, 600.0, 600.0, 900.0])
    approach_mm: float = 10.0  # start this far above the first taught point, mm
    dwell: float = 0.8  # time at the first point after the approach (contact settles), s
    tilt_margin_deg: float = 0.0  # extra wheel tilt beyond theta_min, deg
    compensate_next: bool = True  # Section 4.3: compensate the next taught point
    k_nominal: float = 15000.0  # nominal stiffness used to locate the surface, N/m

    def validate(self, prefix: str = "path") -> None:
        check_choice(f"{prefix}.kind", self.kind, PATH_KINDS)
        check_positive(f"{prefix}.track_spacing_mm", self.track_spacing_mm, "mm")
        check_positive(f"{prefix}.grinding_step_mm", self.grinding_step_mm, "mm")
        check_positive(f"{prefix}.feed_step_mm", self.feed_step_mm, "mm")
        check_int_range(f"{prefix}.hilbert_order", self.hilbert_order, 1, 8)
        check_range(f"{prefix}.slicer_angle_deg", self.slicer_angle_deg, -90.0, 90.0, "deg")
        check_range(f"{prefix}.feed_speed", self.feed_speed, 0.0, 1.0, "m/s",
                    low_inclusive=False)
        check_range(f"{prefix}.blend_zone_mm", self.blend_zone_mm, 0.0, 200.0, "mm")
        for i, v in enumerate(self.exact_stops):
            check_int_range(f"{prefix}.exact_stops[{i}]", v, 1, 100000)
        check_range(f"{prefix}.max_acceleration", self.max_acceleration, 0.0, 50.0, "m/s^2",
                    low_inclusive=False)
        check_range(f"{prefix}.max_jerk", self.max_jerk, 0.0, 5000.0, "m/s^3",
                    low_inclusive=False)
        check_range(f"{prefix}.joint_speed_fraction", self.joint_speed_fraction, 0.0, 1.0,
                    low_inclusive=False)
        if len(self.joint_acceleration_limits_deg) != 6:
            raise ValueError(f"{prefix}.joint_acceleration_limits_deg must have 6 entries "
                             f"(A1..A6), got {len(self.joint_acceleration_limits_deg)}")
        for i, v in enumerate(self.joint_acceleration_limits_deg):
            check_positive(f"{prefix}.joint_acceleration_limits_deg[{i}]", v, "deg/s^2")
        check_range(f"{prefix}.approach_mm", self.approach_mm, 0.0, 100.0, "mm")
        check_nonnegative(f"{prefix}.dwell", self.dwell, "s")
        check_range(f"{prefix}.tilt_margin_deg", self.tilt_margin_deg, 0.0, 20.0, "deg")
        check_positive(f"{prefix}.k_nominal", self.k_nominal, "N/m")


@dc.dataclass
class DisturbanceConfig:
    """Named disturbances of the job (sensor noise and bias live in ``sensor``).

    Defaults: a clamping error of a few tenths of a millimetre and degree is
    typical of a manually clamped 600 kg forging; the milling marks are the
    paper's Fig. 1 cusps with an assumed height and pitch (the paper gives none).
    """

    part_offset_mm: float = 0.5  # real part displaced along the patch normal, mm
    part_tilt_deg: list[float] = dc.field(default_factory=lambda: [0.1, -0.05])  # about x, y
    milling_marks: bool = True  # the initial surface carries milling cusps
    mark_height_um: float = 50.0  # residual height H of the milling marks, um
    mark_width_mm: float = 2.0  # pitch W of the milling marks, mm
    wheel_wear_per_cm3: float = 0.0  # fractional loss of removal rate per cm^3 removed

    def validate(self, prefix: str = "disturbances") -> None:
        check_range(f"{prefix}.part_offset_mm", self.part_offset_mm, -20.0, 20.0, "mm")
        if len(self.part_tilt_deg) != 2:
            raise ValueError(f"{prefix}.part_tilt_deg must be [about x, about y] in deg")
        for i, v in enumerate(self.part_tilt_deg):
            check_range(f"{prefix}.part_tilt_deg[{i}]", v, -5.0, 5.0, "deg")
        check_nonnegative(f"{prefix}.mark_height_um", self.mark_height_um, "um")
        check_positive(f"{prefix}.mark_width_mm", self.mark_width_mm, "mm")
        check_range(f"{prefix}.wheel_wear_per_cm3", self.wheel_wear_per_cm3, 0.0, 1.0)


@dc.dataclass
class RemovalConfig:
    """Preston removal on the patch's height map."""

    enabled: bool = True
    k_p: float = 0.0  # Preston coefficient, 1/Pa (0: the removal_map module's default)
    spin_rps: float = 0.0  # wheel spin, rev/s (0: the removal_map module's default)
    resolution_mm: float = 0.5  # height-map cell size, mm (<= mark width / 4)
    update_period: float = 0.05  # how often removal is integrated, s

    def validate(self, prefix: str = "removal") -> None:
        check_nonnegative(f"{prefix}.k_p", self.k_p, "1/Pa")
        check_nonnegative(f"{prefix}.spin_rps", self.spin_rps, "rev/s")
        check_range(f"{prefix}.resolution_mm", self.resolution_mm, 0.1, 25.0, "mm")
        check_range(f"{prefix}.update_period", self.update_period, 1e-3, 1.0, "s")


@dc.dataclass
class LogConfig:
    """What a job records and how often: the size of its signals and of its replay.

    ``period`` samples the result's signals (forces, position, command, estimates,
    supervisor status, TCP position, compensation; the metrics are computed from them, so a
    period longer than the controller's misses the peaks between samples). ``detail_period``
    samples the sensor chain's detail (raw and compensated wrench, saturation flag, sensor
    angles, contact force, reference, force seen by the controller, limited interface
    cycles; ``null``: not logged). ``replay_period`` is the frame period of the Meshcat
    replay, when one is asked for.
    """

    period: float | None = None  # s; null: the controller period
    detail_period: float | None = 0.01  # s; null: not logged
    replay_period: float = 0.1  # s, a replay frame (10 per second)

    def validate(self, prefix: str = "log") -> None:
        if self.period is not None:
            check_range(f"{prefix}.period", self.period, 1e-4, 1.0, "s")
        if self.detail_period is not None:
            check_range(f"{prefix}.detail_period", self.detail_period, 1e-4, 10.0, "s")
        check_range(f"{prefix}.replay_period", self.replay_period, 1e-3, 10.0, "s")


@dc.dataclass
class JobScenario:
    """A grinding job: the cell running a scan path over a patch of the workpiece."""

    name: str = "custom-job"  # short name, used for output folders
    description: str = ""  # one line shown by `drake-grind list`
    passes: int = 1  # passes over the path (the paper used 20)
    settle_band: float = 0.02  # force band, fraction of f_d
    controller: ControllerConfig = dc.field(default_factory=ControllerConfig)
    sensor: FTSensorConfig = dc.field(default_factory=FTSensorConfig)
    compensation: CompensationConfig = dc.field(default_factory=CompensationConfig)
    arm: RobotArmConfig = dc.field(default_factory=RobotArmConfig)  # starts above the path
    workpiece: WorkpieceConfig = dc.field(default_factory=WorkpieceConfig)
    path: PathConfig = dc.field(default_factory=PathConfig)
    disturbances: DisturbanceConfig = dc.field(default_factory=DisturbanceConfig)
    removal: RemovalConfig = dc.field(default_factory=RemovalConfig)
    approach: ApproachConfig = dc.field(
        default_factory=lambda: ApproachConfig(retract=True))
    safety: SafetyConfig = dc.field(default_factory=SafetyConfig)
    faults: list[FaultConfig] = dc.field(default_factory=list)  # injected faults
    log: LogConfig = dc.field(default_factory=LogConfig)

    def validate(self) -> None:
        check_name("name", self.name)
        check_int_range("passes", self.passes, 1, 100)
        self.log.validate()
        check_range("settle_band", self.settle_band, 0.0, 1.0, low_inclusive=False)
        _check_rated_force(self.controller, self.safety)
        self.controller.validate()
        self.sensor.validate()
        _check_sensor_rate(self.sensor, self.controller, self.safety)
        self.compensation.validate()
        self.arm.validate(controller_period=self.controller.period)
        self.workpiece.validate()
        self.path.validate()
        if self.workpiece.kind == "mesh" and self.workpiece.patch_polygon_mm and \
                self.path.kind != "slicer":
            raise ValueError(f"workpiece.patch_polygon_mm is ground by path.kind: slicer (the "
                             f"{self.path.kind} covers a rectangle), got {self.path.kind!r}")
        self.disturbances.validate()
        self.removal.validate()
        d, res = self.disturbances, self.removal.resolution_mm
        if self.removal.enabled and d.milling_marks:
            cells = d.mark_width_mm / res
            if abs(cells / 2.0 - round(cells / 2.0)) > 1e-6:
                raise ValueError(
                    f"disturbances.mark_width_mm = {d.mark_width_mm!r} mm must be an even "
                    f"number of removal.resolution_mm = {res!r} mm cells (it is {cells:.4g}), "
                    f"so that the height map samples every cusp and groove bottom; e.g. "
                    f"removal.resolution_mm = {d.mark_width_mm / 4:g} or "
                    f"{d.mark_width_mm / 8:g}")
        self.approach.validate()
        self.safety.validate()
        _validate_faults(self.faults)
