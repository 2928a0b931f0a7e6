"""The grinding job: a scan path over a patch of the blade, run through the cell.

Pieces (each its own module): the workpiece surface (:mod:`drake_grind.models.workpiece`),
the scan path and its taught TCP poses (:mod:`drake_grind.paths`), the dynamic
trajectory (:mod:`drake_grind.systems.trajectory_manager`), the Preston removal height map
(:mod:`drake_grind.models.removal_map`) and the cell
(:func:`drake_grind.cell.grinding_cell.WireCell`).
This module places the patch in front of the robot, adds the real (displaced)
part, the contact with its current surface and the material removal, and runs
the job pass by pass.
"""

from __future__ import annotations

import copy
import dataclasses as dc
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.geometry import Box
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_grind.cell.grinding_cell import WireCell, add_arm_plant, solve_start_configuration
from drake_grind.cell.robot_models import WHEEL_OUTER_RADIUS
from drake_grind.config import JobScenario, SurfaceConfig
from drake_grind.models.penetration import WorkpieceGeometry
from drake_grind.models.removal_map import MillingMarks, RemovalMap
from drake_grind.models.workpiece import BladeSurface, HeightGridSurface, Plane
from drake_grind.paths import hilbert_path, spiral_path, tcp_poses, zigzag_path
from drake_grind.running import advance_keeping_partial, chunk_stops, save_meshcat_recording
from drake_grind.systems.environment_spring_3d import WorkpieceSpring3D
from drake_grind.systems.material_removal import MaterialRemoval
from drake_grind.systems.trajectory_manager import TrajectoryManager

__all__ = [
    "JobPlan",
    "plan_job",
    "MakeGrindingJob",
    "JobResult",
    "run_job",
    "job_metrics",
    "write_job_outputs",
    "PAPER_EXPERIMENT",
    "run_experiment",
]

#: The paper's Section 5 results: target force (N) -> max |fluctuation| (N) and percent.
PAPER_EXPERIMENT = {4.0: (1.5, 37.5), 8.0: (1.5, 18.8), 12.0: (2.2, 18.3), 16.0: (2.7, 16.9)}
#: The paper's grinding efficiency, cm^2/s (600 cm^2 in 11.2 min, 20 passes).
PAPER_EFFICIENCY_CM2_PER_S = 0.89


# ----------------------------------------------------------------------------------
# Planning: surface, patch, placement, path, taught poses.
# ----------------------------------------------------------------------------------

@dc.dataclass
class JobPlan:
    """Everything decided before the simulation: where the part is and where to go."""

    surface: object  # a workpiece.GraphSurface
    patch: tuple  # (x0, y0, width, height) on the surface, m
    X_WP: RigidTransform  # nominal pose of the workpiece frame P in the robot base
    X_WP_real: RigidTransform  # where the part really is (teaching/clamping error)
    path: object  # paths.ScanPath of one pass
    taught: object  # paths.TaughtPath of one pass (nominal)
    X_WT_all: list  # taught poses of all passes (alternating direction)
    pass_lengths: list  # path length of each pass, m


def _build_surface(scenario: JobScenario):
    wp = scenario.workpiece
    if wp.kind == "blade":
        surface = BladeSurface()
        default_patch = surface.paper_patch()
    elif wp.kind == "grid":
        if not Path(wp.grid_file).is_file():
            raise ValueError(f"workpiece.grid_file: no such file '{wp.grid_file}' "
                             "(a CSV or NPY/NPZ height grid, z over x, y in mm)")
        surface = HeightGridSurface.load(wp.grid_file)
        (x0, x1), (y0, y1) = surface.x_range, surface.y_range
        default_patch = (x0 + 0.05 * (x1 - x0), y0 + 0.05 * (y1 - y0),
                         0.9 * (x1 - x0), 0.9 * (y1 - y0))
    else:
        surface = Plane(x_range=(-0.5, 0.5), y_range=(-0.5, 0.5))
        default_patch = (-0.1, -0.15, 0.2, 0.3)
    patch = tuple(1e-3 * np.asarray(wp.patch_mm)) if wp.patch_mm else tuple(default_patch)
    x0, y0, w, h = patch
    (sx0, sx1), (sy0, sy1) = surface.x_range, surface.y_range
    if x0 < sx0 or y0 < sy0 or x0 + w > sx1 or y0 + h > sy1:
        raise ValueError(
            f"workpiece.patch_mm {np.round(1e3 * np.array(patch), 1).tolist()} leaves the "
            f"surface, whose domain is x in [{1e3 * sx0:.0f}, {1e3 * sx1:.0f}] mm, "
            f"y in [{1e3 * sy0:.0f}, {1e3 * sy1:.0f}] mm")
    return surface, patch


def _make_path(scenario: JobScenario, patch):
    pc = scenario.path
    if pc.kind == "zigzag":
        return zigzag_path(patch, track_spacing=1e-3 * pc.track_spacing_mm,
                           grinding_step=1e-3 * pc.grinding_step_mm,
                           feed_step=1e-3 * pc.feed_step_mm)
    if pc.kind == "spiral":
        return spiral_path(patch, spacing=1e-3 * pc.track_spacing_mm,
                           step=1e-3 * pc.grinding_step_mm)
    return hilbert_path(patch, order=pc.hilbert_order)


def _placement(surface, patch, centre_W) -> RigidTransform:
    """Pose of P so that the patch centre's surface point is at ``centre_W`` with its
    outward normal along +z of the robot base (the tool then points down)."""
    cx, cy = patch[0] + 0.5 * patch[2], patch[1] + 0.5 * patch[3]
    p_c = np.asarray(surface.point(cx, cy), dtype=float).reshape(3)
    n_c = np.asarray(surface.normal(cx, cy), dtype=float).reshape(3)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(n_c, z)
    s = float(np.linalg.norm(axis))
    angle = math.atan2(s, float(n_c @ z))
    R = RotationMatrix() if s < 1e-12 else RotationMatrix(AngleAxis(angle, axis / s))
    p = np.asarray(centre_W, dtype=float) - R.matrix() @ p_c
    return RigidTransform(R, p), p_c


def plan_job(scenario: JobScenario) -> JobPlan:
    """Surface, patch, placement, one pass of the path and the taught poses of all passes.

    Raises
    ------
    ValueError
        If the patch or a path point leaves the surface (naming the first bad
        point), or the plan is otherwise impossible.
    """
    scenario.validate()
    surface, patch = _build_surface(scenario)
    path = _make_path(scenario, patch)
    X_WP, p_c = _placement(surface, patch, scenario.workpiece.patch_centre_xyz)
    taught = tcp_poses(surface, path, tilt_margin_deg=scenario.path.tilt_margin_deg, X_WP=X_WP)
    forward = list(taught.X_WT)
    X_all, lengths = [], []
    for k in range(scenario.passes):
        poses = forward if k % 2 == 0 else forward[::-1]
        if X_all:
            poses = poses[1:]  # the reversed pass starts where the previous one ended
        X_all += poses
        lengths.append(path.length)
    # The real part: tilted about the patch centre and offset along the patch normal.
    d = scenario.disturbances
    tx, ty = (math.radians(a) for a in d.part_tilt_deg)
    R_err = RollPitchYaw(tx, ty, 0.0).ToRotationMatrix()
    X_err = RigidTransform(p_c) @ RigidTransform(R_err) @ RigidTransform(-p_c)
    X_err = RigidTransform([0.0, 0.0, 1e-3 * d.part_offset_mm]) @ X_err
    return JobPlan(surface=surface, patch=patch, X_WP=X_WP, X_WP_real=X_WP @ X_err, path=path,
                   taught=taught, X_WT_all=X_all, pass_lengths=lengths)


# ----------------------------------------------------------------------------------
# The part in the cell: contact with its current surface, and removal.
# ----------------------------------------------------------------------------------

# ----------------------------------------------------------------------------------
# The cell for the job.
# ----------------------------------------------------------------------------------

#: Logged signals of the job beyond the cell's own.
JOB_LOGGED_SIGNALS = {
    "index": ("target", "index"),
    "progress": ("target", "progress"),
    "compensation": ("target", "compensation"),
    "tcp_position": ("target", "tcp_position_W"),
}


def _removal_map(scenario: JobScenario, plan: JobPlan) -> RemovalMap:
    d, r = scenario.disturbances, scenario.removal
    marks = (MillingMarks(H=1e-6 * d.mark_height_um, W=1e-3 * d.mark_width_mm)
             if d.milling_marks and d.mark_height_um > 0 else None)
    kwargs = {}
    if r.k_p > 0:
        kwargs["k_p"] = r.k_p
    if r.spin_rps > 0:
        kwargs["spin_rps"] = r.spin_rps
    if d.wheel_wear_per_cm3 > 0:
        kwargs["wear_rate"] = d.wheel_wear_per_cm3 * 1e6  # per cm^3 -> per m^3
    return RemovalMap(plan.patch, resolution=1e-3 * r.resolution_mm, initial=marks, **kwargs)


def _add_part_visual(plant, plan: JobPlan, tiles: int = 12) -> None:
    """Tiles on the real part's patch, for Meshcat (visual only; contact is computed)."""
    x0, y0, w, h = plan.patch
    dx, dy = w / tiles, h / tiles
    surf = plan.surface
    for i in range(tiles):
        for j in range(tiles):
            x, y = x0 + (i + 0.5) * dx, y0 + (j + 0.5) * dy
            p = np.asarray(surf.point(x, y), dtype=float).reshape(3)
            n = np.asarray(surf.normal(x, y), dtype=float).reshape(3)
            R = RotationMatrix.MakeFromOneVector(n, 2)
            X_PG = RigidTransform(R, p - 0.005 * n)
            plant.RegisterVisualGeometry(
                plant.world_body(), plan.X_WP_real @ X_PG, Box(dx, dy, 0.01),
                f"patch_{i}_{j}", np.array([0.55, 0.57, 0.6, 1.0]))


def MakeGrindingJob(scenario: JobScenario, meshcat=None, *, plan: JobPlan | None = None,
                    identification=None, logging: bool = True):
    """Build the cell for a grinding job; returns ``(GrindingCell, JobPlan)``.

    The TCP starts ``path.approach_mm`` above the first taught point, dwells
    there ``path.dwell`` seconds while the controller makes contact, then the
    :class:`TrajectoryManager` moves it along all passes at ``path.feed_speed``.
    """
    plan = plan or plan_job(scenario)
    builder = DiagramBuilder()
    plant, scene_graph, arm_model = add_arm_plant(builder, scenario)
    _add_part_visual(plant, plan)
    plant.Finalize()
    approach = 1e-3 * scenario.path.approach_mm
    X_first = plan.X_WT_all[0]
    X_start = X_first @ RigidTransform([0.0, 0.0, -approach])
    q0 = solve_start_configuration(plant, arm_model, X_start)
    _check_path_reach(plant, arm_model, plan, q0)
    geometry = WorkpieceGeometry(plan.surface, plan.X_WP_real)
    wp = scenario.workpiece
    surface_cfg = SurfaceConfig(kind="plate", k_e=wp.k_e, b_e=wp.b_e, mu=wp.mu, x_e=0.0)
    env = WorkpieceSpring3D(surface_cfg, geometry, arm_model.tool_body.index(), arm_model.X_ST,
                            WHEEL_OUTER_RADIUS)
    ctrl = scenario.controller
    target = TrajectoryManager(
        plan.X_WT_all, arm_model.X_ST, arm_model.tool_body.index(),
        feed_speed=scenario.path.feed_speed, start_time=scenario.path.dwell,
        period=ctrl.period, k_nominal=scenario.path.k_nominal,
        compensate=scenario.path.compensate_next,
        contact_force_threshold=ctrl.adaptation.contact_force_threshold)
    removal = None
    if scenario.removal.enabled:
        removal = builder.AddNamedSystem("removal", MaterialRemoval(
            _removal_map(scenario, plan), geometry, arm_model.tool_body.index(),
            arm_model.X_ST, period=scenario.removal.update_period))
        builder.Connect(plant.get_body_poses_output_port(), removal.get_body_poses_input_port())
        builder.Connect(plant.get_body_spatial_velocities_output_port(),
                        removal.get_body_spatial_velocities_input_port())
    cell = WireCell(builder, plant, scene_graph, arm_model, scenario, q0=q0, X_WT0=X_start,
                    environment=env, target=target, initial_position=-approach,
                    meshcat=meshcat, logging=logging, identification=identification,
                    extra_logs=JOB_LOGGED_SIGNALS, before_build=_connect_removal(removal))
    return cell, plan


def _check_path_reach(plant, arm_model, plan: JobPlan, q_start) -> None:
    """Every taught point of one pass must be reachable (IK within the joint limits)."""
    from drake_grind.paths import check_reach

    guess = {"q": q_start}

    def reachable(X_WT) -> bool:
        try:
            guess["q"] = solve_start_configuration(plant, arm_model, X_WT, guess["q"])
            return True
        except ValueError:
            return False

    check_reach(plan.taught.X_WT, reachable)


def _connect_removal(removal):
    """Wire the removal system to the environment (which WireCell adds to the builder)."""

    def connect(builder):
        if removal is None:
            return
        env = builder.GetSubsystemByName("environment")
        builder.Connect(env.get_normal_force_output_port(), removal.get_normal_force_input_port())
        builder.Connect(removal.get_removal_map_output_port(), env.get_removal_map_input_port())
    return connect


# ----------------------------------------------------------------------------------
# Running the job.
# ----------------------------------------------------------------------------------

@dc.dataclass
class JobResult:
    """A grinding job's logs (SI), its removal map and history, and its metrics.

    Attributes
    ----------
    t, force, force_measured, position, command : ndarray (N,)
        Time (s), true and compensated normal force (N), tool-axis position and
        command relative to the nominal path (m).
    index, progress : ndarray (N,)
        Current segment of the taught path and the fraction of path travelled.
    compensation : ndarray (N, 2)
        Compensation of the current and the next taught point, m.
    tcp_position : ndarray (N, 3)
        Measured TCP position in the robot base, m.
    taught_W : ndarray (M, 3)
        Taught TCP positions of all passes, m.
    removal_map : RemovalMap or None
        The patch's height map at the end.
    residual_history_um : list of float
        Residual milling-mark height before the job and after each pass, um.
    metrics : dict
        See :func:`job_metrics`.
    """

    scenario: JobScenario
    plan: JobPlan
    t: np.ndarray
    force: np.ndarray
    force_measured: np.ndarray
    position: np.ndarray
    command: np.ndarray
    k_e_hat: np.ndarray
    x_e_hat: np.ndarray
    index: np.ndarray
    progress: np.ndarray
    compensation: np.ndarray
    tcp_position: np.ndarray
    taught_W: np.ndarray
    removal_map: object
    residual_history_um: list
    pass_end_times: list
    metrics: dict
    completed: bool = True
    error: str | None = None
    identification: object = None  # the tool identification used (to reuse it)

    def arrays(self) -> dict[str, np.ndarray]:
        return {f.name: getattr(self, f.name) for f in dc.fields(self)
                if isinstance(getattr(self, f.name), np.ndarray)}


def job_metrics(r: JobResult, wall_time_s: float | None, grinding_time_s: float) -> dict:
    """Metrics of a job, as in ``metrics.json``.

    ``force_fluctuation_max_N``: largest ``|f - F_d|`` of the true normal force
    while the TCP moves along the path (the dwell at the first point, where the
    contact is made, is excluded); ``force_fluctuation_pct``: that over ``F_d``
    in percent, as the paper reports it (1.5 N at 4 N is 37.5 %);
    ``force_error_rms_N`` over the same window; ``efficiency_cm2_per_s``: the
    patch area the wheel covers (patch area times the path's coverage with the
    wheel's radius) over the grinding time of all passes, the paper's definition
    (600 cm^2 / 672 s for 20 passes); ``ground_area_cm2``: the cells actually
    cut (with milling marks, at first only the cusps);
    ``residual_mark_height_um`` after the last pass; ``removal_depth_mean_um``
    and ``removal_depth_std_um`` over the ground area; ``real_time_factor``.
    """
    sc = r.scenario
    f_d = sc.controller.f_d
    t0 = sc.path.dwell
    moving = (r.t >= t0) & (r.progress < 1.0 - 1e-9)
    err = r.force[moving] - f_d
    m = {"f_d_N": f_d, "passes": sc.passes, "path_length_m": float(sum(r.plan.pass_lengths)),
         "taught_points": int(len(r.plan.X_WT_all)),
         "path_coverage": float(r.plan.path.coverage(WHEEL_OUTER_RADIUS, r.plan.patch)),
         "samples": int(r.t.size),
         "t_end_s": float(r.t[-1]) if r.t.size else 0.0}
    if err.size:
        m["force_fluctuation_max_N"] = float(np.abs(err).max())
        m["force_fluctuation_pct"] = float(100.0 * np.abs(err).max() / abs(f_d))
        m["force_error_rms_N"] = float(np.sqrt(np.mean(err**2)))
        m["force_mean_N"] = float(np.mean(r.force[moving]))
        m["contact_lost_samples"] = int(np.count_nonzero(r.force[moving] <= 0.0))
    else:
        m.update(force_fluctuation_max_N=None, force_fluctuation_pct=None,
                 force_error_rms_N=None, force_mean_N=None, contact_lost_samples=None)
    rm = r.removal_map
    if rm is not None:
        area = rm.ground_area()
        m["ground_area_cm2"] = 1e4 * area
        x0, y0, w, h = r.plan.patch
        covered = w * h * m["path_coverage"]
        m["covered_area_cm2"] = 1e4 * covered
        m["efficiency_cm2_per_s"] = (1e4 * covered / grinding_time_s) if grinding_time_s > 0 \
            else None
        m["residual_mark_height_um"] = float(r.residual_history_um[-1]) \
            if r.residual_history_um else None
        m["initial_mark_height_um"] = float(r.residual_history_um[0]) \
            if r.residual_history_um else None
        depth = np.asarray(rm.removal_depth)
        ground = depth[depth > 1e-7]  # the map's default ground threshold, 0.1 um
        m["removal_depth_mean_um"] = 1e6 * float(ground.mean()) if ground.size else 0.0
        m["removal_depth_std_um"] = 1e6 * float(ground.std()) if ground.size else 0.0
        m["removal_uniformity_cv"] = float(rm.uniformity().cv) if ground.size else None
        m["overgrind_depth_um"] = 1e6 * float(rm.overgrind_depth())
        m["removed_volume_mm3"] = 1e9 * float(rm.removed_volume)
    m["grinding_time_s"] = float(grinding_time_s)
    if wall_time_s:
        m["wall_time_s"] = float(wall_time_s)
        m["real_time_factor"] = float(r.t[-1] / wall_time_s) if r.t.size else None
    else:
        m["wall_time_s"] = m["real_time_factor"] = None
    return m


def _removal_of(cell, context):
    try:
        sys = cell.subsystem("removal")
    except RuntimeError:
        return None
    return sys.GetMyContextFromRoot(context).get_abstract_state(0).get_value()


def run_job(scenario: JobScenario, *, progress: Callable[[float], None] | None = None,
            meshcat_html: str | Path | None = None, chunk_s: float = 0.5,
            identification=None) -> JobResult:
    """Run a grinding job (all passes) and collect its logs, removal map and metrics.

    Interrupting it (KeyboardInterrupt) or a failure keeps what was computed:
    the result has ``completed=False`` and ``error`` says where it stopped.
    """
    meshcat = None
    if meshcat_html is not None:
        from pydrake.geometry import Meshcat

        meshcat = Meshcat()
    cell, plan = MakeGrindingJob(scenario, meshcat=meshcat, identification=identification)
    target = cell.subsystem("target")
    t_end = target.timing.end_time + 0.2
    pass_time = plan.pass_lengths[0] / scenario.path.feed_speed
    pass_ends = [scenario.path.dwell + (k + 1) * pass_time for k in range(scenario.passes)]
    sim = Simulator(cell.diagram)
    ctx = sim.get_mutable_context()
    cell.set_initial_state(ctx)
    if cell.visualizer is not None:
        cell.visualizer.StartRecording(set_transforms_while_recording=False)
    history = []
    state = {"has_marks": False}

    def start():
        rm0 = _removal_of(cell, ctx)
        state["has_marks"] = rm0 is not None and rm0.marks is not None
        if state["has_marks"]:
            history.append(1e6 * rm0.residual_mark_height())

    def stop(t):
        if state["has_marks"] and any(abs(t - pe) < 1e-9 for pe in pass_ends):
            history.append(1e6 * _removal_of(cell, ctx).residual_mark_height())
        if progress is not None:
            progress(min(t / t_end, 1.0))

    outcome = advance_keeping_partial(sim, chunk_stops(t_end, chunk_s, pass_ends),
                                      on_start=start, on_stop=stop)
    completed, error, wall = outcome.completed, outcome.error, outcome.wall_time_s
    if cell.visualizer is not None:
        save_meshcat_recording(cell.visualizer, meshcat, meshcat_html)

    names = ["force", "force_measured", "position", "command", "estimates", "index",
             "progress", "compensation", "tcp_position"]
    logs = {n: cell.subsystem(f"log_{n}").FindLog(ctx) for n in names}
    n = min(log.sample_times().size for log in logs.values())
    d = {k: log.data()[:, :n] for k, log in logs.items()}
    rm = _removal_of(cell, ctx)
    rm = rm.copy() if rm is not None else None
    result = JobResult(
        scenario=scenario, plan=plan, t=logs["force"].sample_times()[:n].copy(),
        force=d["force"][0].copy(), force_measured=d["force_measured"][0].copy(),
        position=d["position"][0].copy(), command=d["command"][0].copy(),
        k_e_hat=d["estimates"][0].copy(), x_e_hat=d["estimates"][1].copy(),
        index=d["index"][0].copy(), progress=d["progress"][0].copy(),
        compensation=d["compensation"].T.copy(), tcp_position=d["tcp_position"].T.copy(),
        taught_W=np.array([X.translation() for X in plan.X_WT_all]), removal_map=rm,
        residual_history_um=history, pass_end_times=pass_ends, metrics={},
        completed=completed, error=error)
    t_last = float(result.t[-1]) if result.t.size else 0.0
    grinding = max(0.0, min(t_last, target.timing.end_time) - scenario.path.dwell)
    result.metrics = job_metrics(result, wall, grinding)
    result.metrics["completed"] = completed
    if cell.identification is not None:
        from drake_grind.cell.simulation import identification_report

        result.metrics.update(identification_report(cell))
    result.identification = cell.identification
    return result


def write_job_outputs(result: JobResult, out, *, fmt: str = "csv") -> list[Path]:
    """Write a job's plots, signals and ``metrics.json`` to the folder ``out``.

    Files: ``force.png`` (force along the path), ``removal.png`` (removal depth
    map), ``residual_marks.png`` (residual mark height per pass), ``path.png``
    (the path on the blade's curvature zones), ``signals.csv``/``.npz``,
    ``metrics.json``, ``scenario.yaml``.
    """
    import json

    from drake_grind.models.removal_map import plot_removal, plot_residual_marks
    from drake_grind.models.workpiece import plot_zones
    from drake_grind.plotting import plot_job_force
    from drake_grind.scenarios import scenario_to_yaml

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []

    def save(fig, name):
        p = out / name
        fig.savefig(p, dpi=110)
        written.append(p)

    save(plot_job_force(result), "force.png")
    if result.removal_map is not None:
        save(plot_removal(result.removal_map,
                          title=f"Removal depth after {len(result.residual_history_um) - 1} "
                                f"pass(es)"), "removal.png")
        if result.residual_history_um:
            save(plot_residual_marks(result.residual_history_um), "residual_marks.png")
    save(plot_zones(result.plan.surface, patch=result.plan.patch,
                    path_xy=result.plan.path.xy), "path.png")
    arrays = result.arrays()
    if fmt == "npz":
        p = out / "signals.npz"
        np.savez(p, **arrays)
    else:
        p = out / "signals.csv"
        cols, names = [], []
        for k, a in arrays.items():
            if k == "taught_W":
                continue
            a2 = a.reshape(a.shape[0], -1)
            for j in range(a2.shape[1]):
                cols.append(a2[:, j])
                names.append(k if a2.shape[1] == 1 else f"{k}_{j}")
        np.savetxt(p, np.column_stack(cols), delimiter=",", header=",".join(names),
                   comments="", fmt="%.9g")
    written.append(p)
    (out / "taught_points.csv").write_text(
        "x_m,y_m,z_m\n" + "\n".join(",".join(f"{v:.6f}" for v in row)
                                    for row in result.taught_W) + "\n")
    written.append(out / "taught_points.csv")
    (out / "scenario.yaml").write_text(scenario_to_yaml(result.scenario))
    written.append(out / "scenario.yaml")
    (out / "metrics.json").write_text(json.dumps(result.metrics, indent=2) + "\n")
    written.append(out / "metrics.json")
    return written


def run_experiment(scenario: JobScenario, forces=(4.0, 8.0, 12.0, 16.0), *,
                   progress: Callable[[str, float], None] | None = None) -> list[dict]:
    """The constant-force experiment: each force with the adaptive and the fixed impedance.

    The same disturbances (part offset and tilt, sensor noise and seed, marks)
    for every run; the fixed-impedance controller uses the reference
    ``x_d = F_d / k_nominal`` along the tool axis from the taught point, plus
    the trajectory manager's compensation of the next point. (That reference is
    not zero-error even on the nominal part: the wheel is tilted by theta_min,
    so its rim reaches deeper than the TCP; the compensation learns this with
    the part's offset. Nothing is learnt before the first taught point is
    passed, so the fixed controller's maximum fluctuation is its start-up.)
    The tool is identified once and reused.

    Returns
    -------
    list of dict
        One row per force: the paper's figures and both controllers' metrics.
    """
    rows = []
    identification = None
    for f_d in forces:
        row = {"f_d_N": float(f_d)}
        paper = PAPER_EXPERIMENT.get(float(f_d))
        row["paper_fluctuation_max_N"] = paper[0] if paper else None
        row["paper_fluctuation_pct"] = paper[1] if paper else None
        for label, adaptive in (("adaptive", True), ("fixed", False)):
            sc = copy.deepcopy(scenario)
            sc.controller.f_d = float(f_d)
            sc.controller.adaptation.enabled = adaptive
            sc.controller.x_d = float(f_d) / sc.path.k_nominal
            cb = None if progress is None else (lambda x, lab=f"{f_d:g} N {label}":
                                                progress(lab, x))
            r = run_job(sc, progress=cb, identification=identification)
            if identification is None:
                identification = r.identification
            m = r.metrics
            for key in ("force_fluctuation_max_N", "force_fluctuation_pct", "force_error_rms_N",
                        "efficiency_cm2_per_s", "residual_mark_height_um", "completed"):
                row[f"{label}_{key}"] = m.get(key)
        rows.append(row)
    return rows

