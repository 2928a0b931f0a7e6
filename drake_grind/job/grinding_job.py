"""The cell for a grinding job: the displaced part, its contact with the current surface,
the material removal and the trajectory manager, wired into the grinding cell.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry import Box
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder

from drake_grind.cell.grinding_cell import (
    WireCell,
    solve_start_configuration,
    true_gravity_model,
)
from drake_grind.cell.robot_models import WHEEL_OUTER_RADIUS, add_arm_plant
from drake_grind.config import JobScenario, SurfaceConfig, check_fault_schedule
from drake_grind.job.planning import JobPlan, plan_job
from drake_grind.job.timing import plan_timing
from drake_grind.models.penetration import WorkpieceGeometry, wheel_depth
from drake_grind.models.removal_map import MillingMarks, RemovalMap
from drake_grind.systems.environment_spring_3d import WorkpieceSpring3D
from drake_grind.systems.material_removal import MaterialRemoval
from drake_grind.systems.tool_pose_servo import ToolPoseServo
from drake_grind.systems.trajectory_manager import TrajectoryManager

#: The job engines (:func:`MakeGrindingJob`'s ``engine``).
ENGINES = ("arm", "reduced")

__all__ = ["ENGINES", "JOB_SIGNALS", "JOB_DETAIL_SIGNALS", "job_log_signals", "MakeGrindingJob",
           "motion_start_time"]


#: The job's result signals (:class:`~drake_grind.job.run.JobResult`), logged every
#: ``log.period``: name -> (system name, output port). With the safety supervisor,
#: ``command`` is what the robot receives (the supervisor's) and ``status`` is logged too.
JOB_SIGNALS = {
    "force": ("environment", "normal_force"),
    "force_measured": ("compensator", "normal_force"),
    "position": ("target", "normal_position"),
    "command": ("controller", "position_command"),
    "estimates": ("controller", "estimates"),
    "compensation": ("target", "compensation"),
    "tcp_position": ("target", "tcp_position_W"),
}
#: The sensor chain's detail, logged every ``log.detail_period`` (unless null).
JOB_DETAIL_SIGNALS = {
    "wrench_raw": ("ft_sensor", "wrench_measured"),
    "saturated": ("ft_sensor", "saturated"),
    "wrench_compensated": ("compensator", "wrench_compensated"),
    "sensor_abc": ("target", "sensor_abc"),
    "contact_force_S": ("environment", "contact_force_S"),
    "reference": ("controller", "reference"),
    "limited_cycles": ("robot_interface", "limited_cycles"),
}


def job_log_signals(scenario: JobScenario) -> tuple[dict, dict]:
    """``(result, detail)`` signals of a job, each name -> ``(system, port, period)``."""
    period = scenario.log.period or scenario.controller.period
    main = dict(JOB_SIGNALS)
    detail = dict(JOB_DETAIL_SIGNALS)
    if scenario.safety.enabled:
        main.update(command=("supervisor", "position_command"), status=("supervisor", "status"))
        detail["force_filtered"] = ("supervisor", "force_filtered")
    main = {n: (sys_, port, period) for n, (sys_, port) in main.items()}
    dp = scenario.log.detail_period
    detail = {} if dp is None else {n: (sys_, port, dp) for n, (sys_, port) in detail.items()}
    return main, detail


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


def MakeGrindingJob(scenario: JobScenario, controller=None, meshcat=None, *,
                    open_loop: bool = False, plan: JobPlan | None = None,
                    identification=None, logging: bool = True,
                    identification_progress=None, engine: str = "arm"):
    """Build the cell for a grinding job; returns ``(GrindingCell, JobPlan)``.

    ``engine`` ``"arm"`` (the reference) simulates the arm: its plant, joint servos and
    the robot interface's DiffIK. ``"reduced"`` replaces them by a
    :class:`~drake_grind.systems.tool_pose_servo.ToolPoseServo`: the TCP is exactly where
    the robot interface sends it (the planned path, corrected along the tool axis by the
    force loop); the sensor, compensator, controller, supervisor, trajectory manager,
    contact and removal are the same systems, under the same names. The arm's plant is
    still built (not simulated) for the start pose, the reach check and the tool's
    weight. It has no Meshcat replay, no joint limits or tracking-error stop while it runs
    (every taught point's reach is checked before), and leaves out the arm's compliance
    and the tool's inertial load on the sensor.

    ``controller`` (a System honouring the contract of
    :mod:`drake_grind.systems.force_controller`; its first command must be
    ``-path.approach_mm``, the stand-off) replaces the scenario's own
    (``controller.kind``); ``open_loop`` builds the job without one and exports its place,
    ``controller.reference_offset`` included (see :func:`WireCell`).

    The TCP starts at rest ``path.approach_mm`` above the first taught point (the
    stand-off, along the tool axis); the safety supervisor's guarded approach brings it
    down at ``approach.speed`` until contact, it dwells ``path.dwell`` seconds while the
    contact settles, the :class:`TrajectoryManager` moves it along all passes at
    ``path.feed_speed`` (from :func:`motion_start_time`), and at the path's end the
    supervisor retracts it (``approach.retract``) and ends the run. The path is blended
    and timed by :func:`drake_grind.job.timing.plan_timing`, which refuses (ValueError) a
    path whose planned tool moment would saturate the F/T sensor.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if engine == "reduced" and meshcat is not None:
        raise ValueError("the reduced engine has no arm to show: a Meshcat replay needs "
                         "engine 'arm'")
    plan = plan or plan_job(scenario)
    builder = DiagramBuilder()
    # The reduced engine's plant is built aside (kinematics only, never simulated).
    plant, scene_graph, arm_model = add_arm_plant(
        builder if engine == "arm" else DiagramBuilder(), scenario)
    if engine == "arm":
        _add_part_visual(plant, plan)
    plant.Finalize()
    approach = 1e-3 * scenario.path.approach_mm
    X_first = plan.X_WT_all[0]
    X_start = X_first @ RigidTransform([0.0, 0.0, -approach])
    q0 = solve_start_configuration(plant, arm_model, X_start)
    _check_path_reach(plant, arm_model, plan, q0)
    geometry = WorkpieceGeometry(plan.surface, plan.X_WP_real)
    depth0 = float(wheel_depth(geometry, [X_start], WHEEL_OUTER_RADIUS)[0])
    if depth0 > 0.0:
        raise ValueError(f"the wheel would start {1e3 * depth0:.2f} mm inside the part at the "
                         f"stand-off (path.approach_mm = {scenario.path.approach_mm:g} mm): a "
                         "run starts at rest out of contact; increase path.approach_mm")
    wp = scenario.workpiece
    surface_cfg = SurfaceConfig(kind="plate", k_e=wp.k_e, b_e=wp.b_e, mu=wp.mu, x_e=0.0)
    env = WorkpieceSpring3D(surface_cfg, geometry, arm_model.tool_body.index(), arm_model.X_ST,
                            WHEEL_OUTER_RADIUS, faults=scenario.faults)
    ctrl = scenario.controller
    timing = plan_timing(scenario, plan, plant, arm_model, q0)
    target = TrajectoryManager(
        timing, arm_model.X_ST, arm_model.tool_body.index(), period=ctrl.period,
        k_nominal=scenario.path.k_nominal,
        compensate=scenario.path.compensate_next,
        contact_force_threshold=ctrl.adaptation.contact_force_threshold)
    # a fault after the program's end would never fire (known only once planned)
    check_fault_schedule(scenario.faults, target.timing.end_time,
                         what="the planned program end,")
    robot = None
    if engine == "reduced":
        a = scenario.arm
        robot = ToolPoseServo(
            X_first, arm_model.X_ST, tool_body_index=arm_model.tool_body.index(),
            measuring_joint_index=arm_model.measuring_joint.index(),
            num_bodies=plant.num_bodies(), num_joints=plant.num_joints(),
            gravity=true_gravity_model(arm_model, scenario), period=a.interface_period,
            max_correction_m=1e-3 * a.max_correction_per_cycle_mm,
            max_acceleration=a.max_acceleration, initial_correction=(0.0, 0.0, -approach))
    removal = None
    if scenario.removal.enabled:
        removal = builder.AddNamedSystem("removal", MaterialRemoval(
            _removal_map(scenario, plan), geometry, arm_model.tool_body.index(),
            arm_model.X_ST, period=scenario.removal.update_period))
    main, detail = job_log_signals(scenario)
    cell = WireCell(builder, plant, scene_graph, arm_model, scenario, q0=q0, X_WT0=X_start,
                    environment=env, target=target, initial_position=-approach,
                    meshcat=meshcat, logging=logging, identification=identification,
                    log_signals={**main, **detail}, replay_period=scenario.log.replay_period,
                    before_build=_connect_removal(removal, plant if robot is None else robot),
                    program_end=target.timing.end_time,
                    identification_progress=identification_progress,
                    controller=controller, open_loop=open_loop,
                    surface_hint=0.0, robot=robot)  # the first taught point
    return cell, plan


def motion_start_time(scenario: JobScenario) -> float:
    """When the TCP starts along the path, s: the guarded approach (none when the
    controller approaches itself) plus the dwell ``path.dwell`` at the first taught point.

    The approach is planned on the nominal part: ``path.approach_mm - approach.standoff``
    at ``approach.speed``, the stand-off at ``approach.final_speed``, and the touch-down
    to ``f_t = approach.touchdown_fraction f_d`` into ``path.k_nominal``: its speed
    ``final_speed max(0.25, 1 - f / f_t)`` takes ``(ln 4 + 1) f_t / (k_nominal
    final_speed)``."""
    t = scenario.path.dwell
    ap = scenario.approach
    if scenario.safety.enabled and ap.mode == "guarded":
        d = 1e-3 * scenario.path.approach_mm
        slow = min(ap.standoff, d)
        f_t = ap.touchdown_fraction * scenario.controller.f_d
        t += ((d - slow) / ap.speed + slow / ap.final_speed
              + (math.log(4.0) + 1.0) * f_t / (scenario.path.k_nominal * ap.final_speed))
    return t


def _check_path_reach(plant, arm_model, plan: JobPlan, q_start) -> None:
    """Every taught point of one pass must be reachable (IK within the joint limits)."""
    from drake_grind.job.taught_path import check_reach

    guess = {"q": q_start}

    def reachable(X_WT) -> bool:
        try:
            guess["q"] = solve_start_configuration(plant, arm_model, X_WT, guess["q"])
            return True
        except ValueError:
            return False

    check_reach(plan.taught.X_WT, reachable)


def _connect_removal(removal, bodies):
    """Wire the removal system to the environment and to ``bodies`` (the plant, or the
    reduced engine's servo), which WireCell adds to the builder."""

    def connect(builder):
        if removal is None:
            return
        builder.Connect(bodies.get_body_poses_output_port(), removal.get_body_poses_input_port())
        builder.Connect(bodies.get_body_spatial_velocities_output_port(),
                        removal.get_body_spatial_velocities_input_port())
        env = builder.GetSubsystemByName("environment")
        builder.Connect(env.get_normal_force_output_port(), removal.get_normal_force_input_port())
        builder.Connect(removal.get_removal_map_output_port(), env.get_removal_map_input_port())
    return connect
