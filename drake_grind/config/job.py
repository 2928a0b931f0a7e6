"""The grinding job: the blade patch, the scan path, the dynamic trajectory, material
removal and the job scenario.

Part of :mod:`drake_grind.config` (import the names from there).
"""

import dataclasses as dc
import math

from drake_grind.config.cell import (
    CompensationConfig,
    FTSensorConfig,
    RobotArmConfig,
    _check_vec3,
)
from drake_grind.config.controller import (
    ControllerConfig,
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
