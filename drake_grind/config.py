"""Typed configuration of the controller, the environment and the robot loop.

These dataclasses are the schema of the scenario YAML files (loaded with
pydrake's ``yaml_load_typed``; see :mod:`drake_grind.scenarios`) and the
parameters of the Drake systems in :mod:`drake_grind.systems`. Every field is
SI; its unit is in the comment beside it. Defaults are the paper's Table 1.

``validate()`` on each raises ``ValueError`` naming the field and its allowed
range; the systems call it, so a bad value is caught before a simulation runs.
"""


import dataclasses as dc

from drake_grind.validation import (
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
class ArmConfig:
    """The robot: its interface rate, joint servo and the nominal tool pose."""

    interface_period: float = 0.004  # robot-interface cycle (KUKA RSI 4 ms), s
    plant_time_step: float = 0.001  # MultibodyPlant discrete step, s
    max_correction_per_cycle_mm: float = 0.05  # largest TCP target step per cycle, mm (12.5 mm/s)
    max_acceleration: float = 1.0  # largest TCP target acceleration, m/s^2
    # Joint servo stiffness (N m/rad) and damping (N m s/rad), A1..A6 (models.DEFAULT_JOINT_*).
    joint_kp: list[float] = dc.field(default_factory=lambda: list(DEFAULT_JOINT_KP))
    joint_kd: list[float] = dc.field(default_factory=lambda: list(DEFAULT_JOINT_KD))
    # Nominal TCP start: position in the robot base frame (m) and tool axis direction.
    tcp_start_xyz: list[float] = dc.field(default_factory=lambda: [0.95, 0.0, 0.55])
    tcp_start_abc_deg: list[float] = dc.field(default_factory=lambda: [0.0, 180.0, 0.0])
    tilt_deg: float = 0.0  # wheel tilt about the TCP's y axis, deg (paper: >= theta_min)
    tracking_error_limit_mm: float = 5.0  # |TCP target - DiffIK pose| that aborts the run, mm

    def validate(self, prefix: str = "arm", controller_period: float | None = None) -> None:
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
        _check_vec3(f"{prefix}.tcp_start_xyz", self.tcp_start_xyz)
        _check_vec3(f"{prefix}.tcp_start_abc_deg", self.tcp_start_abc_deg)
        check_range(f"{prefix}.tilt_deg", self.tilt_deg, -30.0, 30.0, "deg")
        check_positive(f"{prefix}.tracking_error_limit_mm", self.tracking_error_limit_mm, "mm")
        if controller_period is not None:
            for name, p in (("interface_period", self.interface_period),
                            ("plant_time_step", self.plant_time_step)):
                ratio = p / controller_period
                if abs(ratio - round(ratio)) > 1e-9 and abs(1 / ratio - round(1 / ratio)) > 1e-9:
                    raise ValueError(f"{prefix}.{name} ({p} s) and controller.period "
                                     f"({controller_period} s) must be integer multiples")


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

    def validate(self) -> None:
        check_range("duration", self.duration, 0.0, 1.0e5, "s", low_inclusive=False)
        check_range("settle_band", self.settle_band, 0.0, 1.0, low_inclusive=False)
        self.controller.validate()
        self.surface.validate()
        self.sensor.validate()
        self.compensation.validate()
        self.arm.validate(controller_period=self.controller.period)
        self.sweep.validate()
        if self.sweep.enabled and self.surface.kind != "concave_cylinder":
            raise ValueError("sweep.enabled needs surface.kind: concave_cylinder "
                             f"(got {self.surface.kind!r})")


# --------------------------------------------------------------------------------------
# The grinding job (blade patch, scan path, dynamic trajectory, material removal).
# --------------------------------------------------------------------------------------

WORKPIECE_KINDS = ("blade", "grid", "plate")
PATH_KINDS = ("zigzag", "spiral", "hilbert")


@dc.dataclass
class WorkpieceConfig:
    """The workpiece surface and where its patch sits in front of the robot."""

    kind: str = "blade"  # "blade" (parametric, the paper's envelope) | "grid" | "plate"
    grid_file: str = ""  # kind "grid": CSV/NPY height grid of z over x, y in mm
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


@dc.dataclass
class PathConfig:
    """The scan path over the patch and how the TCP moves along it."""

    kind: str = "zigzag"  # "zigzag" | "spiral" | "hilbert"
    track_spacing_mm: float = 20.0  # between tracks (paper: 20 mm)
    grinding_step_mm: float = 25.0  # between taught points along a track (paper: 25 mm)
    feed_step_mm: float = 20.0  # between taught points of the move to the next track (20 mm)
    hilbert_order: int = 3  # order of the Hilbert curve (kind hilbert)
    # TCP speed along the path, m/s (the paper: 20 passes of ~3 m in 672 s; our zigzag is 3.5 m)
    feed_speed: float = 0.09
    approach_mm: float = 10.0  # start this far above the first taught point, mm
    dwell: float = 0.8  # time at the first point before moving (contact settles), s
    tilt_margin_deg: float = 0.0  # extra wheel tilt beyond theta_min, deg
    compensate_next: bool = True  # Section 4.3: compensate the next taught point
    k_nominal: float = 15000.0  # nominal stiffness used to locate the surface, N/m

    def validate(self, prefix: str = "path") -> None:
        check_choice(f"{prefix}.kind", self.kind, PATH_KINDS)
        check_positive(f"{prefix}.track_spacing_mm", self.track_spacing_mm, "mm")
        check_positive(f"{prefix}.grinding_step_mm", self.grinding_step_mm, "mm")
        check_positive(f"{prefix}.feed_step_mm", self.feed_step_mm, "mm")
        check_int_range(f"{prefix}.hilbert_order", self.hilbert_order, 1, 8)
        check_range(f"{prefix}.feed_speed", self.feed_speed, 0.0, 1.0, "m/s",
                    low_inclusive=False)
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
class JobScenario:
    """A grinding job: the cell running a scan path over a patch of the workpiece."""

    name: str = "custom-job"  # short name, used for output folders
    description: str = ""  # one line shown by `drake-grind list`
    passes: int = 1  # passes over the path (the paper used 20)
    settle_band: float = 0.02  # force band, fraction of f_d
    controller: ControllerConfig = dc.field(default_factory=ControllerConfig)
    sensor: FTSensorConfig = dc.field(default_factory=FTSensorConfig)
    compensation: CompensationConfig = dc.field(default_factory=CompensationConfig)
    arm: ArmConfig = dc.field(default_factory=ArmConfig)
    workpiece: WorkpieceConfig = dc.field(default_factory=WorkpieceConfig)
    path: PathConfig = dc.field(default_factory=PathConfig)
    disturbances: DisturbanceConfig = dc.field(default_factory=DisturbanceConfig)
    removal: RemovalConfig = dc.field(default_factory=RemovalConfig)

    def validate(self) -> None:
        check_int_range("passes", self.passes, 1, 1000)
        check_range("settle_band", self.settle_band, 0.0, 1.0, low_inclusive=False)
        self.controller.validate()
        self.sensor.validate()
        self.compensation.validate()
        self.arm.validate(controller_period=self.controller.period)
        self.workpiece.validate()
        self.path.validate()
        self.disturbances.validate()
        self.removal.validate()
