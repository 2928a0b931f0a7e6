"""The closed 1-D adaptive impedance loop as a Drake diagram."""

from __future__ import annotations

from pydrake.common import RandomDistribution
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, RandomSource

from drake_grind.config import LineScenario
from drake_grind.models.faults import sensor_faults
from drake_grind.systems.environment_spring import EnvironmentSpring
from drake_grind.systems.force_controller import (
    OPEN_PREFIX,
    MakeScenarioController,
    check_force_controller,
    optional_controller_output,
)
from drake_grind.systems.force_sensor import ForceSensor
from drake_grind.systems.robot_position_loop import RobotPositionLoop
from drake_grind.systems.safety_supervisor import SafetySupervisor

__all__ = ["MakeLineLoop", "LOGGED_SIGNALS", "SUPERVISOR_LOGGED_SIGNALS"]

#: Logged signals: name -> (system name, output port name).
LOGGED_SIGNALS = {
    "force": ("environment", "force"),
    "position": ("robot", "position"),
    "command": ("controller", "position_command"),
    "estimates": ("controller", "estimates"),
    "reference": ("controller", "reference"),
    "surface": ("environment", "surface"),
}
#: Logged in addition when the supervisor is in the loop (``command`` is then what the
#: robot receives, ``force_measured`` what the controller sees).
SUPERVISOR_LOGGED_SIGNALS = {
    "command": ("supervisor", "position_command"),
    "force_measured": ("supervisor", "force_filtered"),
    "status": ("supervisor", "status"),
}
def MakeLineLoop(scenario: LineScenario, controller=None, *, open_loop: bool = False,
                 export_surface_offset: bool = False, logging: bool = True,
                 supervisor: bool | None = None, sensor: bool | None = None) -> Diagram:
    """Build the closed 1-D loop: controller -> supervisor -> robot position loop ->
    environment spring -> force sensor -> supervisor -> controller.

    ::

        surface_offset (optional) ──┐
              ┌────────────┐  ┌────────────┐  ┌───────┐  ┌─────────────┐  ┌────────┐
         ┌──▶ │ controller │─▶│ supervisor │─▶│ robot │─▶│ environment │─▶│ sensor │─┐
         │    └────────────┘  └────────────┘  └───────┘  └─────────────┘  └────────┘ │
         │       ▲ engaged, filtered force ◀──── supervisor ◀── measured force ◀──────┘
         └── position (and velocity) ───────────────────┘

    Parameters
    ----------
    scenario : LineScenario
        Controller, environment, robot loop, sensor, approach, safety and faults
        (validated here). Estimator faults change the controller's gains from the start.
    controller : System, optional
        The force controller (any System honouring the contract of
        :mod:`drake_grind.systems.force_controller`, checked here; its first command must
        be ``robot.x0``). Default: the scenario's own, ``controller.kind``.
    open_loop : bool
        Build the loop without a controller and export its place instead (as Drake's
        ``MakeHardwareStation`` does): the input ``controller.position_command`` and the
        outputs ``controller.force_measured``, ``controller.position_measured`` and
        ``controller.engaged`` (the supervisor's, or a constant 1 without it), for the user
        to wire a controller in a diagram of their own
        (:func:`~drake_grind.systems.force_controller.ConnectController`). The
        controller's own signals are then not logged nor exported.
    export_surface_offset : bool
        Export the environment's ``surface_offset`` input (m, added to ``x_e``)
        as the diagram input ``surface_offset``, e.g. for ``Linearize``.
        Otherwise it is left unconnected and taken as 0.
    logging : bool
        Add a ``VectorLogSink`` named ``log_<signal>`` for each entry of
        :data:`LOGGED_SIGNALS` (and :data:`SUPERVISOR_LOGGED_SIGNALS`), sampling at
        the controller period.
    supervisor : bool, optional
        Put the :class:`SafetySupervisor` in the loop (default: ``safety.enabled``).
        The linearisation leaves it out: it is a pass-through while no limit acts.
    sensor : bool, optional
        Put the :class:`ForceSensor` on the force signal (default: when the sensor is
        not ideal or a sensor fault is injected); otherwise the controller measures the
        spring's force as it is.

    Returns
    -------
    Diagram
        Named subsystems ``controller``, ``robot``, ``environment`` (and
        ``supervisor``, ``sensor``); exported outputs ``force``, ``position``,
        ``velocity``, ``position_command``, ``estimates``, ``reference``, ``surface``
        (and ``status``). A controller without ``estimates`` or ``reference`` outputs
        has NaN in their place.
    """
    scenario.validate()
    period = scenario.controller.period
    faults = scenario.faults
    use_supervisor = scenario.safety.enabled if supervisor is None else bool(supervisor)
    use_sensor = ((not scenario.sensor.ideal or bool(sensor_faults(faults)))
                  if sensor is None else bool(sensor))
    if scenario.approach.mode == "guarded" and not use_supervisor:
        raise ValueError("approach.mode 'guarded' needs the safety supervisor "
                         "(safety.enabled: true); use approach.mode: controller without it")
    if open_loop and controller is not None:
        raise ValueError("MakeLineLoop: give a controller or open_loop=True, not both")
    builder = DiagramBuilder()
    systems = {}
    if not open_loop:  # first: the linearisation's states are the controller's, then the robot's
        if controller is None:
            controller = MakeScenarioController(scenario)
        else:
            check_force_controller(controller)
        systems["controller"] = controller = builder.AddNamedSystem("controller", controller)
    robot = builder.AddNamedSystem("robot", RobotPositionLoop(scenario.robot, period))
    env = builder.AddNamedSystem("environment",
                                 EnvironmentSpring(scenario.environment, faults))
    systems.update(robot=robot, environment=env)

    builder.Connect(robot.get_position_output_port(), env.get_position_input_port())
    builder.Connect(robot.get_velocity_output_port(), env.get_velocity_input_port())
    position = robot.get_position_output_port()
    force = env.get_force_output_port()
    if use_sensor:
        sensor_sys = builder.AddNamedSystem(
            "sensor", ForceSensor(scenario.sensor, period=period, faults=faults))
        builder.Connect(force, sensor_sys.get_force_true_input_port())
        if scenario.sensor.force_noise_std_N > 0.0 or any(f.kind == "noise" for f in faults):
            noise = builder.AddNamedSystem(
                "sensor_noise", RandomSource(RandomDistribution.kGaussian, 1, period))
            builder.Connect(noise.get_output_port(), sensor_sys.get_noise_input_port())
        force = sensor_sys.get_force_measured_output_port()
        systems["sensor"] = sensor_sys
    engaged = None
    if use_supervisor:
        sup = builder.AddNamedSystem("supervisor", SafetySupervisor(
            scenario.safety, scenario.approach, period=period,
            initial_position=scenario.robot.x0, program_end=scenario.duration,
            value_stale_check=use_sensor and scenario.sensor.force_noise_std_N > 0.0,
            noise_std=scenario.sensor.force_noise_std_N if use_sensor else 0.0,
            # the supervisor's touch-down only when it approaches (guarded)
            f_d=scenario.controller.f_d if scenario.approach.mode == "guarded" else None,
            surface_hint=scenario.environment.x_e))
        systems["supervisor"] = sup
        builder.Connect(force, sup.get_force_measured_input_port())
        if use_sensor:
            builder.Connect(sensor_sys.get_saturated_output_port(),
                            sup.get_saturated_input_port())
            builder.Connect(sensor_sys.get_sample_counter_output_port(),
                            sup.get_sample_counter_input_port())
        builder.Connect(position, sup.get_position_measured_input_port())
        builder.Connect(sup.get_position_command_output_port(),
                        robot.get_position_command_input_port())
        builder.ExportOutput(sup.get_status_output_port(), "status")
        force = sup.get_force_filtered_output_port()
        command_in = sup.get_position_command_input_port()
        engaged = sup.get_engaged_output_port()
        command = sup.get_position_command_output_port()
    else:
        command_in = robot.get_position_command_input_port()
        command = None
    if open_loop:
        builder.ExportInput(command_in, OPEN_PREFIX + "position_command")
        builder.ExportOutput(force, OPEN_PREFIX + "force_measured")
        builder.ExportOutput(position, OPEN_PREFIX + "position_measured")
        if engaged is None:
            engaged = builder.AddNamedSystem(
                "engaged_source", ConstantVectorSource([1.0])).get_output_port()
        builder.ExportOutput(engaged, OPEN_PREFIX + "engaged")
    else:
        builder.Connect(position, controller.GetInputPort("position_measured"))
        builder.Connect(force, controller.GetInputPort("force_measured"))
        builder.Connect(controller.GetOutputPort("position_command"), command_in)
        if engaged is not None and controller.HasInputPort("engaged"):
            builder.Connect(engaged, controller.GetInputPort("engaged"))
        if command is None:
            command = controller.GetOutputPort("position_command")
    if export_surface_offset:
        builder.ExportInput(env.get_surface_offset_input_port(), "surface_offset")

    builder.ExportOutput(env.get_force_output_port(), "force")
    builder.ExportOutput(robot.get_position_output_port(), "position")
    builder.ExportOutput(robot.get_velocity_output_port(), "velocity")
    ports = {}
    if not open_loop:
        ports = {"estimates": optional_controller_output(builder, controller, "estimates", 2),
                 "reference": optional_controller_output(builder, controller, "reference", 1)}
        builder.ExportOutput(command, "position_command")
        builder.ExportOutput(ports["estimates"], "estimates")
        builder.ExportOutput(ports["reference"], "reference")
    builder.ExportOutput(env.get_surface_output_port(), "surface")

    if logging:
        logs = dict(LOGGED_SIGNALS)
        if use_supervisor:
            logs.update(SUPERVISOR_LOGGED_SIGNALS)
        for signal, (system, port) in logs.items():
            if system == "controller":
                if open_loop:
                    continue
                source = ports[port] if port in ports else controller.GetOutputPort(port)
            else:
                source = systems[system].GetOutputPort(port)
            logger = LogVectorOutput(source, builder, period)
            logger.set_name(f"log_{signal}")
    diagram = builder.Build()
    diagram.set_name(f"line_loop[{scenario.name}]")
    return diagram
