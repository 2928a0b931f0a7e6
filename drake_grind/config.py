"""Typed configuration of the controller, the environment and the robot loop.

These dataclasses are the schema of the scenario YAML files (loaded with
pydrake's ``yaml_load_typed``; see :mod:`drake_grind.scenarios`) and the
parameters of the Drake systems in :mod:`drake_grind.systems`. Every field is
SI; its unit is in the comment beside it. Defaults are the paper's Table 1.

``validate()`` on each raises ``ValueError`` naming the field and its allowed
range; the systems call it, so a bad value is caught before a simulation runs.
"""


import dataclasses as dc

from drake_grind._validation import (
    check_choice,
    check_finite,
    check_int_range,
    check_nonnegative,
    check_positive,
    check_range,
)

DISCRETISATIONS = ("corrected", "printed")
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
    """Online estimator of ``k_e`` and ``x_e`` (EQUATIONS.md Section 3.3)."""

    enabled: bool = True  # False: plain impedance with the fixed reference controller.x_d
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


@dc.dataclass
class ControllerConfig:
    """The discrete (adaptive) impedance controller."""

    f_d: float = 5.0  # desired contact force, N (Section 3.4)
    period: float = 1.0e-3  # controller sample time, s (Table 1)
    discretisation: str = "corrected"  # "corrected" (with T) or "printed" (the paper's Eq. 38)
    # "at_rest": the first command is the robot's position; "static": the paper's Eq. 39
    initialisation: str = "at_rest"
    x_d: float = 0.01025  # fixed reference when adaptation is off, m
    impedance: ImpedanceConfig = dc.field(default_factory=ImpedanceConfig)
    adaptation: AdaptationConfig = dc.field(default_factory=AdaptationConfig)

    def validate(self, prefix: str = "controller") -> None:
        check_finite(f"{prefix}.f_d", self.f_d)
        check_range(f"{prefix}.period", self.period, 0.0, 1.0, "s", low_inclusive=False)
        check_choice(f"{prefix}.discretisation", self.discretisation, DISCRETISATIONS)
        check_choice(f"{prefix}.initialisation", self.initialisation, INITIALISATIONS)
        check_finite(f"{prefix}.x_d", self.x_d)
        self.impedance.validate(f"{prefix}.impedance")
        self.adaptation.validate(f"{prefix}.adaptation")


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

    def validate(self) -> None:
        check_range("duration", self.duration, 0.0, 1.0e5, "s", low_inclusive=False)
        check_range("settle_band", self.settle_band, 0.0, 1.0, low_inclusive=False)
        self.controller.validate()
        self.environment.validate()
        self.robot.validate(period=self.controller.period)
