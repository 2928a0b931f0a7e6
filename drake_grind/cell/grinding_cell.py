"""The grinding cell: arm, F/T sensor, gravity compensation, environment and the
adaptive impedance loop closed through the arm, wired in one ``DiagramBuilder``.

::

    ┌────────────┐ desired_state ┌────────────────┐ body_poses ┌────────────────────┐
    │ robot_     │──────────────▶│ plant (KR 16 + │───────────▶│ environment (3-D)  │
    │ interface  │               │ grinder)       │◀───────────│ applied_spatial_f. │
    └────────────┘               └────────────────┘            └────────────────────┘
         ▲ X_WT_desired             │ reaction_forces
    ┌────────────┐  position_  ┌─────────────┐  normal_  ┌─────────────┐   ┌──────────┐
    │ target     │◀────────────│ controller  │◀──────────│ compensator │◀──│ ft_sensor│
    │ (tool axis)│  command    │ (adaptive)  │  force    └─────────────┘   └──────────┘
    └────────────┘────────────▶└─────────────┘ normal_position; sensor_abc ──▶ compensator
"""

from __future__ import annotations

import dataclasses as dc
import logging
import math
import shutil
import subprocess

import numpy as np
from pydrake.common import RandomDistribution, RandomGenerator
from pydrake.geometry import Meshcat, MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.plant import MultibodyPlant
from pydrake.solvers import Solve
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, RandomSource

from drake_grind.cell.identification import identify_tool_in_cell
from drake_grind.cell.robot_models import (
    WHEEL_OUTER_RADIUS,
    add_arm_plant,
    add_fixture,
    static_sag,
)
from drake_grind.config import ArmScenario, RobotArmConfig
from drake_grind.models.gravity import ToolGravityModel
from drake_grind.models.penetration import SurfaceGeometry, wheel_points_T
from drake_grind.systems.environment_spring_3d import EnvironmentSpring3D
from drake_grind.systems.force_controller import (
    OPEN_PREFIX,
    MakeForceController,
    check_force_controller,
    optional_controller_output,
)
from drake_grind.systems.ft_sensor import FTSensor
from drake_grind.systems.gravity_compensator import GravityCompensator
from drake_grind.systems.robot_interface import RobotInterface
from drake_grind.systems.safety_supervisor import SafetySupervisor
from drake_grind.systems.tool_axis_target import ToolAxisTarget

__all__ = [
    "GrindingCell",
    "MakeGrindingCell",
    "start_pose",
    "solve_start_configuration",
    "CELL_LOGGED_SIGNALS",
    "CELL_SUPERVISOR_LOGGED_SIGNALS",
    "WireCell",
    "make_robot_interface",
    "true_gravity_model",
    "diagram_graphviz",
    "diagram_port_table",
]

#: Logged signals: name -> (system name, output port name).
CELL_LOGGED_SIGNALS = {
    "wrench_raw": ("ft_sensor", "wrench_measured"),
    "saturated": ("ft_sensor", "saturated"),
    "wrench_compensated": ("compensator", "wrench_compensated"),
    "force_measured": ("compensator", "normal_force"),
    "force": ("environment", "normal_force"),
    "contact_force_S": ("environment", "contact_force_S"),
    "surface": ("environment", "surface"),
    "position": ("target", "normal_position"),
    "sensor_abc": ("target", "sensor_abc"),
    "command": ("controller", "position_command"),
    "estimates": ("controller", "estimates"),
    "reference": ("controller", "reference"),
    "limited_cycles": ("robot_interface", "limited_cycles"),
}


#: Logged in addition when the supervisor is in the loop (``command`` is then what the
#: robot receives, ``force_filtered`` what the controller sees).
CELL_SUPERVISOR_LOGGED_SIGNALS = {
    "command": ("supervisor", "position_command"),
    "force_filtered": ("supervisor", "force_filtered"),
    "status": ("supervisor", "status"),
}


def start_pose(scenario: ArmScenario) -> tuple[RigidTransform, RigidTransform]:
    """The nominal start pose of the TCP: untilted (the surface frame) and tilted (the tool).

    Returns ``(X_WS0, X_WT0)``: ``X_WS0`` from ``arm.tcp_start_xyz`` and the KUKA
    angles ``arm.tcp_start_abc_deg``; ``X_WT0`` is it rotated by ``arm.tilt_deg``
    about its own y axis.
    """
    a, b, c = (math.radians(v) for v in scenario.arm.tcp_start_abc_deg)
    R0 = RollPitchYaw(c, b, a).ToRotationMatrix()
    X0 = RigidTransform(R0, np.asarray(scenario.arm.tcp_start_xyz, dtype=float))
    Xt = RigidTransform(R0 @ RotationMatrix.MakeYRotation(math.radians(scenario.arm.tilt_deg)),
                        X0.translation())
    return X0, Xt


def solve_start_configuration(plant: MultibodyPlant, arm_model, X_WT: RigidTransform,
                              q_guess=None, *, position_tol: float = 1e-6,
                              angle_tol: float = 1e-6) -> np.ndarray:
    """Joint positions (rad) that put the TCP at ``X_WT``; raises if unreachable.

    Raises
    ------
    ValueError
        If inverse kinematics finds no configuration within the joint limits;
        the message gives the pose and its distance from the robot base.
    """
    ik = InverseKinematics(plant)
    q = ik.q()
    tcp = arm_model.tcp_frame
    ik.AddPositionConstraint(tcp, np.zeros(3), plant.world_frame(),
                             X_WT.translation() - position_tol,
                             X_WT.translation() + position_tol)
    ik.AddOrientationConstraint(tcp, RotationMatrix(), plant.world_frame(), X_WT.rotation(),
                                angle_tol)
    guess = arm_model.q_home if q_guess is None else np.asarray(q_guess)
    prog = ik.get_mutable_prog()
    prog.AddQuadraticErrorCost(np.eye(len(guess)) * 1e-3, guess, q)
    # A local solver: also try the wrist turned half a turn (A6, then A4 and A6), which
    # reaches the same tool axis with the tool rotated about it.
    guesses = [guess]
    for dq in ((0, 0, 0, 0, 0, np.pi), (0, 0, 0, 0, 0, -np.pi), (0, 0, 0, np.pi, 0, 0),
               (0, 0, 0, -np.pi, 0, 0)):
        guesses.append(guess + np.asarray(dq))
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    result = None
    for g in guesses:
        prog.SetInitialGuess(q, np.clip(g, lo, hi))
        result = Solve(prog)
        if result.is_success():
            break
    if not result.is_success():
        p = X_WT.translation()
        raise ValueError(
            f"unreachable pose: no joint configuration within the limits puts the TCP at "
            f"p = {np.round(p, 4).tolist()} m with the requested orientation "
            f"({np.linalg.norm(p[:2]):.3f} m from the base axis, {p[2]:.3f} m high); "
            "check arm.tcp_start_xyz / arm.tcp_start_abc_deg")
    return result.GetSolution(q)


@dc.dataclass
class GrindingCell:
    """The built cell and what a user needs to run and inspect it."""

    diagram: Diagram
    plant: MultibodyPlant
    arm_model: object
    scenario: ArmScenario
    q0: np.ndarray  # joint positions at the start, rad (the servo set-point)
    q0_static: np.ndarray  # where the arm rests under the tool's weight, rad
    X_WT0: RigidTransform  # nominal start pose of the TCP
    gravity_model: ToolGravityModel | None  # what the compensator subtracts
    true_gravity_model: ToolGravityModel  # the tool and sensor bias as they are
    identification: object | None  # IdentificationResult when mode is "identified"
    meshcat: Meshcat | None = None
    visualizer: object | None = None  # the MeshcatVisualizer, for recording
    engine: str = "arm"  # "reduced": the plant is not in the diagram (ToolPoseServo is)

    def subsystem(self, name: str):
        return self.diagram.GetSubsystemByName(name)

    def set_initial_state(self, context) -> None:
        """Put the arm at rest at its start configuration, the sensor noise at its seed."""
        if self.engine == "arm":
            plant_ctx = self.plant.GetMyMutableContextFromRoot(context)
            self.plant.SetPositions(plant_ctx, self.q0)
            self.plant.SetVelocities(plant_ctx, np.zeros(self.plant.num_velocities()))
        noise = self.subsystem("ft_noise")
        noise.SetRandomContext(noise.GetMyMutableContextFromRoot(context),
                               RandomGenerator(self.scenario.sensor.seed))


def true_gravity_model(arm_model, scenario: ArmScenario) -> ToolGravityModel:
    """The tool's weight and centre of mass as the plant has them, and the sensor's bias."""
    g = 9.81
    return ToolGravityModel(weight=arm_model.tool_mass * g, com_S=tuple(arm_model.tool_com_S),
                            force_bias_S=tuple(scenario.sensor.force_bias_N),
                            torque_bias_S=tuple(scenario.sensor.torque_bias_Nm))


def MakeGrindingCell(scenario: ArmScenario, controller=None, meshcat: Meshcat | None = None,
                     *, open_loop: bool = False, logging: bool = True, identification=None,
                     identification_progress=None) -> GrindingCell:
    """Build the grinding cell of an arm scenario.

    Parameters
    ----------
    scenario : ArmScenario
        Validated here.
    controller : System, optional
        The force controller: any System that honours the contract of
        :mod:`drake_grind.systems.force_controller` (checked here; its first command must
        be 0, the tool where it starts). Default: the scenario's own,
        ``controller.kind``.
    open_loop : bool
        Build the cell without a controller and export its place (as Drake's
        ``MakeHardwareStation``): the input ``controller.position_command`` and the outputs
        ``controller.force_measured`` (what the controller would read: the supervisor's
        filtered force), ``controller.position_measured`` and ``controller.engaged``; wire
        a controller of your own in a diagram around ``cell.diagram``
        (:func:`~drake_grind.systems.force_controller.ConnectController`).
    meshcat : Meshcat, optional
        If given, a ``MeshcatVisualizer`` is added (for live view or recording).
    logging : bool
        Add a ``VectorLogSink`` ``log_<name>`` per :data:`CELL_LOGGED_SIGNALS`,
        sampled at the controller period.
    identification : IdentificationResult, optional
        Reuse an identification instead of running one (``compensation.mode:
        identified``).
    identification_progress : callable, optional
        Called with the fraction of the identification's static poses done.

    Returns
    -------
    GrindingCell
        Named subsystems ``plant``, ``scene_graph``, ``ft_noise``, ``ft_sensor``,
        ``compensator``, ``controller``, ``target``, ``robot_interface``,
        ``environment``; exported outputs ``normal_force``, ``force_measured``,
        ``wrench_measured``, ``wrench_compensated``, ``position_command``,
        ``estimates``, ``normal_position`` (an open cell: see ``open_loop``).
    """
    scenario.validate()
    builder = DiagramBuilder()
    plant, scene_graph, arm_model = add_arm_plant(builder, scenario)
    X_WS0, X_WT0 = start_pose(scenario)
    z0 = X_WS0.rotation().col(2)
    x0 = X_WS0.rotation().col(0)
    surf = scenario.surface
    if surf.kind == "concave_cylinder" and not surf.radius > WHEEL_OUTER_RADIUS:
        raise ValueError(f"surface.radius = {1e3 * surf.radius:g} mm: the wheel's "
                         f"{2e3 * WHEEL_OUTER_RADIUS:g} mm face does not fit a concave cylinder "
                         f"of that radius (it must be > {1e3 * WHEEL_OUTER_RADIUS:g} mm)")
    geometry = SurfaceGeometry(surf, X_WS0.translation(), x0, z0)
    depth0 = float(geometry.penetration(_wheel_points_W(X_WT0), surf.x_e)[0].max())
    if depth0 > 0.0:
        raise ValueError(f"the wheel would start {1e3 * depth0:.2f} mm inside the surface "
                         f"(surface.x_e = {1e3 * surf.x_e:g} mm, surface.radius = "
                         f"{1e3 * surf.radius:g} mm, arm.tilt_deg = {scenario.arm.tilt_deg:g}): "
                         "a run starts at rest out of contact; increase surface.x_e")
    p_surf, n_surf = geometry.surface_point(surf.x_e)
    if surf.kind == "plate":
        X_WF = RigidTransform(X_WS0.rotation() @ RotationMatrix.MakeXRotation(math.pi), p_surf)
        add_fixture(plant, "plate", X_WF)
    else:
        axis_point = X_WS0.translation() - (surf.radius - surf.x_e) * z0
        # Fixture frame: x along the cylinder axis, z up out of the trough (= -z0).
        R = RotationMatrix(np.column_stack([x0, np.cross(-z0, x0), -z0]))
        add_fixture(plant, "concave_cylinder", RigidTransform(R, axis_point), radius=surf.radius)
    plant.Finalize()

    q0 = solve_start_configuration(plant, arm_model, X_WT0)
    env = EnvironmentSpring3D(surf, geometry, arm_model.tool_body.index(), arm_model.X_ST,
                              WHEEL_OUTER_RADIUS, faults=scenario.faults)
    axis_point = X_WS0.translation() - (surf.radius - surf.x_e) * z0
    target = ToolAxisTarget(X_WT0, arm_model.X_ST, arm_model.tool_body.index(), scenario.sweep,
                            sweep_axis_point=axis_point, sweep_axis=x0)
    return WireCell(builder, plant, scene_graph, arm_model, scenario, q0=q0, X_WT0=X_WT0,
                    environment=env, target=target, initial_position=0.0, meshcat=meshcat,
                    logging=logging, identification=identification,
                    identification_progress=identification_progress,
                    controller=controller, open_loop=open_loop, surface_hint=-depth0)


def _wheel_points_W(X_WT: RigidTransform) -> np.ndarray:
    """The wheel's test points (centre and rim) at the TCP pose ``X_WT``, in W."""
    pts_T = wheel_points_T(WHEEL_OUTER_RADIUS, 24)
    return pts_T @ X_WT.rotation().matrix().T + X_WT.translation()


def make_robot_interface(plant, arm_model, q0, arm: RobotArmConfig,
                         initial_correction=(0.0, 0.0, 0.0), *,
                         closed_form: bool = True) -> RobotInterface:
    """The robot interface of ``arm`` (its rate, correction limits, lag limit; SI).

    ``initial_correction`` (m, in the nominal tool frame) is the correction already
    applied at t = 0, so that the first target is where the tool is. ``closed_form=False``
    solves Drake's DiffIK program on every cycle (the benchmarks' reference).
    """
    return RobotInterface(
        plant, arm_model.arm, arm_model.tcp_frame, q0, period=arm.interface_period,
        max_correction_m=1e-3 * arm.max_correction_per_cycle_mm,
        max_acceleration=arm.max_acceleration,
        tracking_error_limit_m=1e-3 * arm.tracking_error_limit_mm,
        initial_correction=initial_correction, closed_form=closed_form)


def WireCell(builder, plant, scene_graph, arm_model, scenario, *, q0, X_WT0, environment,
             target, initial_position: float, meshcat=None, logging: bool = True,
             identification=None, extra_logs: dict | None = None,
             log_signals: dict | None = None, replay_period: float = 0.02,
             before_build=None, program_end: float | None = None,
             identification_progress=None, controller=None,
             open_loop: bool = False, surface_hint: float | None = None,
             robot=None) -> GrindingCell:
    """Add the sensor, compensation, controller and robot interface, and wire the cell.

    Shared by :func:`MakeGrindingCell` and the grinding job. ``environment`` is an
    :class:`EnvironmentSpring3D` (or subclass) and ``target`` a system with the
    ports of :class:`ToolAxisTarget` (``body_poses`` and ``position_command`` in;
    ``X_WT_nominal``, ``correction_T``, ``normal_position``, ``sensor_abc`` out;
    an optional ``force_measured`` input gets the compensated normal force).
    ``scenario`` supplies ``controller``, ``sensor``, ``compensation`` and ``arm``.
    ``extra_logs`` maps log names to ``(system name, port name)``, logged with the cell's
    own at the controller period; ``log_signals``, if given, replaces both: log name ->
    ``(system name, port name, period)``. ``replay_period`` is the Meshcat publish period
    (a recorded replay's frame period), s. ``before_build(builder)``, if given, is called
    just before ``Build`` (to connect systems added by the caller to the environment or the
    target).

    With ``safety.enabled`` the :class:`SafetySupervisor` sits between the compensated
    force and the controller, and between the controller's command and the target:
    it makes the guarded approach, watches the force and the sensor, and retracts at
    ``program_end`` (s; default the scenario's ``duration``) if ``approach.retract``.
    ``initial_position`` (m along the tool axis from ``X_WT0``) is where the tool is at
    t = 0: the controller's first command and the robot interface's initial correction;
    ``surface_hint`` (m, same axis) is where the surface is taught, for the two-stage
    touch-down (None: the whole approach at ``approach.speed``).

    ``controller`` (a System honouring :mod:`drake_grind.systems.force_controller`'s
    contract; default the scenario's ``controller.kind``) is added as ``controller``;
    with ``open_loop`` there is none, and its place is exported: the input
    ``controller.position_command`` and the outputs ``controller.force_measured``,
    ``controller.position_measured``, ``controller.engaged`` and, when the target has it,
    ``controller.reference_offset``. The log signals of the system ``controller`` are
    then not logged.

    ``robot`` (the reduced job engine's
    :class:`~drake_grind.systems.tool_pose_servo.ToolPoseServo`), if given, replaces the
    plant and the robot interface: it is added as ``robot_interface``, fed the target's
    ``X_WT_nominal`` and ``correction_T`` and the environment's applied force, and its
    body lists and reaction forces feed what the plant's would (``plant`` is then not in
    the diagram; it serves the kinematics of the start and the identification).
    """
    q0_static = static_sag(plant, q0, scenario.arm.joint_kp)
    true_model = true_gravity_model(arm_model, scenario)
    mode = scenario.compensation.mode
    if mode == "model":
        gravity_model = true_model
    elif mode == "identified":
        if identification is None:
            identification = identify_tool_in_cell(scenario, q0,
                                                   progress=identification_progress)
        gravity_model = identification.model
    else:
        gravity_model = None

    env = builder.AddNamedSystem("environment", environment)
    bodies = plant if robot is None else builder.AddNamedSystem("robot_interface", robot)
    noise = builder.AddNamedSystem(
        "ft_noise", RandomSource(RandomDistribution.kGaussian, 6, 1.0 / scenario.sensor.rate_hz))
    inertia = scenario.compensation.inertia and gravity_model is not None
    sensor = builder.AddNamedSystem("ft_sensor", FTSensor(
        scenario.sensor, arm_model.measuring_joint.index(),
        imu_body_index=arm_model.tool_body.index() if inertia else None,
        imu_point_S=gravity_model.com_S if inertia else (0.0, 0.0, 0.0),
        faults=scenario.faults))
    compensator = builder.AddNamedSystem(
        "compensator", GravityCompensator(gravity_model, inertia=inertia))
    if inertia:
        builder.Connect(bodies.get_body_poses_output_port(), sensor.get_body_poses_input_port())
        builder.Connect(bodies.get_body_spatial_velocities_output_port(),
                        sensor.get_body_spatial_velocities_input_port())
        builder.Connect(bodies.get_body_spatial_accelerations_output_port(),
                        sensor.get_body_spatial_accelerations_input_port())
        builder.Connect(sensor.get_acceleration_S_output_port(),
                        compensator.get_tool_acceleration_S_input_port())
    if open_loop and controller is not None:
        raise ValueError("give a controller or open_loop=True, not both")
    if controller is not None:
        check_force_controller(controller)
    target = builder.AddNamedSystem("target", target)
    if robot is None:
        robot = builder.AddNamedSystem("robot_interface", make_robot_interface(
            plant, arm_model, q0, scenario.arm, initial_correction=(0.0, 0.0, initial_position)))
    supervisor = None
    if scenario.safety.enabled:
        end = getattr(scenario, "duration", None) if program_end is None else program_end
        supervisor = builder.AddNamedSystem("supervisor", SafetySupervisor(
            scenario.safety, scenario.approach, period=scenario.controller.period,
            initial_position=initial_position,
            program_end=math.inf if end is None else float(end),
            value_stale_check=scenario.sensor.force_noise_std_N > 0.0,
            noise_std=scenario.sensor.force_noise_std_N, f_d=scenario.controller.f_d,
            surface_hint=surface_hint))
    elif scenario.approach.mode == "guarded":
        raise ValueError("approach.mode 'guarded' needs the safety supervisor "
                         "(safety.enabled: true); use approach.mode: controller without it")

    builder.Connect(bodies.get_body_poses_output_port(), env.get_body_poses_input_port())
    builder.Connect(bodies.get_body_spatial_velocities_output_port(),
                    env.get_body_spatial_velocities_input_port())
    builder.Connect(env.get_applied_spatial_force_output_port(),
                    bodies.get_applied_spatial_force_input_port())
    builder.Connect(bodies.get_reaction_forces_output_port(),
                    sensor.get_reaction_forces_input_port())
    builder.Connect(noise.get_output_port(), sensor.get_noise_input_port())
    builder.Connect(sensor.get_wrench_measured_output_port(),
                    compensator.get_wrench_measured_input_port())
    builder.Connect(bodies.get_body_poses_output_port(), target.get_body_poses_input_port())
    builder.Connect(target.get_sensor_abc_output_port(), compensator.get_sensor_abc_input_port())
    force = compensator.get_normal_force_output_port()
    command_in = target.get_position_command_input_port()
    engaged = None
    if supervisor is not None:
        builder.Connect(force, supervisor.get_force_measured_input_port())
        builder.Connect(sensor.get_saturated_output_port(), supervisor.get_saturated_input_port())
        builder.Connect(sensor.get_sample_counter_output_port(),
                        supervisor.get_sample_counter_input_port())
        builder.Connect(compensator.get_sensor_zero_output_port(),
                        supervisor.get_sensor_zero_input_port())
        builder.Connect(target.get_normal_position_output_port(),
                        supervisor.get_position_measured_input_port())
        builder.Connect(supervisor.get_position_command_output_port(), command_in)
        engaged = supervisor.get_engaged_output_port()
        builder.ExportOutput(supervisor.get_status_output_port(), "status")
        force = supervisor.get_force_filtered_output_port()
        command_in = supervisor.get_position_command_input_port()
    if target.HasInputPort("force_measured"):
        builder.Connect(force, target.GetInputPort("force_measured"))
    offset = (target.GetOutputPort("reference_offset")
              if target.HasOutputPort("reference_offset") else None)
    if open_loop:  # the controller's place is exported
        builder.ExportInput(command_in, OPEN_PREFIX + "position_command")
        builder.ExportOutput(force, OPEN_PREFIX + "force_measured")
        builder.ExportOutput(target.get_normal_position_output_port(),
                             OPEN_PREFIX + "position_measured")
        if engaged is None:
            engaged = builder.AddNamedSystem(
                "engaged_source", ConstantVectorSource([1.0])).get_output_port()
        builder.ExportOutput(engaged, OPEN_PREFIX + "engaged")
        if offset is not None:
            builder.ExportOutput(offset, OPEN_PREFIX + "reference_offset")
    else:
        if controller is None:
            from drake_grind.models.faults import apply_estimator_faults

            # Compiled (C++), told which optional inputs this wiring connects.
            connected = {name for name, port in (("engaged", engaged),
                                                 ("reference_offset", offset))
                         if port is not None}
            controller = MakeForceController(
                apply_estimator_faults(scenario.controller, scenario.faults),
                initial_position, connected_inputs=connected)
        controller = builder.AddNamedSystem("controller", controller)
        builder.Connect(force, controller.GetInputPort("force_measured"))
        builder.Connect(target.get_normal_position_output_port(),
                        controller.GetInputPort("position_measured"))
        builder.Connect(controller.GetOutputPort("position_command"), command_in)
        if engaged is not None and controller.HasInputPort("engaged"):
            builder.Connect(engaged, controller.GetInputPort("engaged"))
        if offset is not None and controller.HasInputPort("reference_offset"):
            builder.Connect(offset, controller.GetInputPort("reference_offset"))
    builder.Connect(target.get_X_WT_nominal_output_port(), robot.get_X_WT_nominal_input_port())
    builder.Connect(target.get_correction_T_output_port(), robot.get_correction_T_input_port())
    if bodies is plant:
        builder.Connect(robot.get_desired_state_output_port(),
                        plant.get_desired_state_input_port(arm_model.arm))
        builder.Connect(robot.get_actuation_feedforward_output_port(),
                        plant.get_actuation_input_port(arm_model.arm))

    builder.ExportOutput(env.get_normal_force_output_port(), "normal_force")
    builder.ExportOutput(compensator.get_normal_force_output_port(), "force_measured")
    builder.ExportOutput(sensor.get_wrench_measured_output_port(), "wrench_measured")
    builder.ExportOutput(compensator.get_wrench_compensated_output_port(), "wrench_compensated")
    controller_ports = {}
    if controller is not None:
        controller_ports = {
            "position_command": controller.GetOutputPort("position_command"),
            "estimates": optional_controller_output(builder, controller, "estimates", 2),
            "reference": optional_controller_output(builder, controller, "reference", 1)}
        builder.ExportOutput(controller_ports["position_command"], "position_command")
        builder.ExportOutput(controller_ports["estimates"], "estimates")
    builder.ExportOutput(target.get_normal_position_output_port(), "normal_position")

    visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat,
            MeshcatVisualizerParams(publish_period=replay_period))
    if logging:
        if log_signals is None:
            period = scenario.controller.period
            logs = dict(CELL_LOGGED_SIGNALS)
            if supervisor is not None:
                logs.update(CELL_SUPERVISOR_LOGGED_SIGNALS)
            logs.update(extra_logs or {})
            log_signals = {n: (system, port, period) for n, (system, port) in logs.items()}
        for signal, (system, port, period) in log_signals.items():
            if system == "controller":
                if controller is None:
                    continue
                source = controller_ports[port] if port in controller_ports else \
                    controller.GetOutputPort(port)
            else:
                source = builder.GetSubsystemByName(system).GetOutputPort(port)
            LogVectorOutput(source, builder, period).set_name(f"log_{signal}")
    if before_build is not None:
        before_build(builder)
    diagram = builder.Build()
    diagram.set_name(f"grinding_cell[{scenario.name}]")
    return GrindingCell(diagram=diagram, plant=plant, arm_model=arm_model, scenario=scenario,
                        q0=q0, q0_static=q0_static, X_WT0=X_WT0, gravity_model=gravity_model,
                        true_gravity_model=true_model, identification=identification,
                        meshcat=meshcat, visualizer=visualizer,
                        engine="arm" if bodies is plant else "reduced")


def diagram_port_table(diagram: Diagram) -> str:
    """The diagram's wiring as text: each subsystem, its input ports with what feeds them,
    and its output ports (readable without Graphviz)."""
    feeds = {}
    for (dst_sys, dst_idx), (src_sys, src_idx) in diagram.connection_map().items():
        feeds[(dst_sys.get_name(), int(dst_idx))] = (
            f"{src_sys.get_name()}.{src_sys.get_output_port(int(src_idx)).get_name()}")
    lines = [f"diagram {diagram.get_name()}"]
    for sys_ in diagram.GetSystems():
        name = sys_.get_name()
        lines.append(f"\n{name} ({type(sys_).__name__})")
        for i in range(sys_.num_input_ports()):
            port = sys_.get_input_port(i)
            lines.append(f"  in  {port.get_name():<28} <- {feeds.get((name, i), '(unconnected)')}")
        for i in range(sys_.num_output_ports()):
            lines.append(f"  out {sys_.get_output_port(i).get_name()}")
    return "\n".join(lines) + "\n"


_told_no_dot = []


def diagram_graphviz(diagram: Diagram, path_stem, *, max_depth: int = 1) -> list:
    """Write the diagram as Graphviz text (``.dot``) and a plain-text port table
    (``_ports.txt``), and as SVG when Graphviz ``dot`` is installed (without it, a warning
    is logged once). Returns the list of files written.
    """
    from pathlib import Path

    stem = Path(path_stem)
    dot_path = stem.with_suffix(".dot")
    dot_path.write_text(diagram.GetGraphvizString(max_depth=max_depth))
    table = stem.with_name(stem.name + "_ports.txt")
    table.write_text(diagram_port_table(diagram))
    written = [dot_path, table]
    if shutil.which("dot"):
        svg = stem.with_suffix(".svg")
        subprocess.run(["dot", "-Tsvg", str(dot_path), "-o", str(svg)], check=True)
        written.append(svg)
    elif not _told_no_dot:
        _told_no_dot.append(True)
        logging.getLogger(__name__).warning(
            "Graphviz 'dot' is not installed (apt-get install graphviz): no diagram.svg; "
            "the wiring is in %s (text) and %s", table.name, dot_path.name)
    return written
