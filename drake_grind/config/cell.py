"""The grinding cell: the arm, the F/T sensor, gravity compensation, the 3-D environment
and the arm scenario.

Part of :mod:`drake_grind.config` (import the names from there).
"""

import dataclasses as dc

from drake_grind.config.controller import (
    MAX_DURATION,
    ControllerConfig,
)
from drake_grind.config.line import (
    EnvironmentConfig,
    Step,
)
from drake_grind.config.safety import (
    ApproachConfig,
    FaultConfig,
    SafetyConfig,
    _check_rated_force,
    _check_sensor_rate,
    _validate_faults,
)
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
