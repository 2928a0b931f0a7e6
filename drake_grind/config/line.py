"""The 1-D grinding line: the environment spring, the robot's position loop, the 1-D force
sensor and the line scenario.

Part of :mod:`drake_grind.config` (import the names from there).
"""

import dataclasses as dc

from drake_grind.config.controller import (
    MAX_DURATION,
    ROBOT_MODELS,
    ControllerConfig,
)
from drake_grind.config.safety import (
    ApproachConfig,
    FaultConfig,
    SafetyConfig,
    _check_rated_force,
    _validate_faults,
)
from drake_grind.validation import (
    check_choice,
    check_finite,
    check_int_range,
    check_name,
    check_nonnegative,
    check_positive,
    check_range,
)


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
