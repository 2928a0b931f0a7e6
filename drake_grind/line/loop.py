"""The closed 1-D adaptive impedance loop as a Drake diagram."""

from __future__ import annotations

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_grind.config import LineScenario
from drake_grind.systems.adaptive_impedance import AdaptiveImpedanceController
from drake_grind.systems.environment_spring import EnvironmentSpring
from drake_grind.systems.robot_position_loop import RobotPositionLoop

__all__ = ["MakeLineLoop", "LOGGED_SIGNALS"]

#: Logged signals: name -> (system name, output port name).
LOGGED_SIGNALS = {
    "force": ("environment", "force"),
    "position": ("robot", "position"),
    "command": ("controller", "position_command"),
    "estimates": ("controller", "estimates"),
    "reference": ("controller", "reference"),
    "surface": ("environment", "surface"),
}


def MakeLineLoop(scenario: LineScenario, *, export_surface_offset: bool = False,
                 logging: bool = True) -> Diagram:
    """Build the closed 1-D loop: controller -> robot position loop -> environment spring.

    ::

        surface_offset (optional) ──┐
              ┌────────────┐   ┌───────┐   ┌─────────────┐
         ┌──▶ │ controller │──▶│ robot │──▶│ environment │──┐ force
         │    └────────────┘   └───────┘   └─────────────┘  │
         │        ▲  position ─────┘  (and velocity) ──┘      │
         └────────┴───────────────────────────────────────────┘

    Parameters
    ----------
    scenario : LineScenario
        Controller, environment and robot-loop configuration (validated here).
    export_surface_offset : bool
        Export the environment's ``surface_offset`` input (m, added to ``x_e``)
        as the diagram input ``surface_offset``, e.g. for ``Linearize``.
        Otherwise it is left unconnected and taken as 0.
    logging : bool
        Add a ``VectorLogSink`` named ``log_<signal>`` for each entry of
        :data:`LOGGED_SIGNALS`, sampling at the controller period.

    Returns
    -------
    Diagram
        Named subsystems ``controller``, ``robot``, ``environment``; exported
        outputs ``force``, ``position``, ``velocity``, ``position_command``,
        ``estimates``, ``reference``, ``surface``.
    """
    scenario.validate()
    period = scenario.controller.period
    builder = DiagramBuilder()
    controller = builder.AddNamedSystem(
        "controller", AdaptiveImpedanceController(scenario.controller, scenario.robot.x0))
    robot = builder.AddNamedSystem("robot", RobotPositionLoop(scenario.robot, period))
    env = builder.AddNamedSystem("environment", EnvironmentSpring(scenario.environment))

    builder.Connect(controller.get_position_command_output_port(),
                    robot.get_position_command_input_port())
    builder.Connect(robot.get_position_output_port(), env.get_position_input_port())
    builder.Connect(robot.get_velocity_output_port(), env.get_velocity_input_port())
    builder.Connect(env.get_force_output_port(), controller.get_force_measured_input_port())
    builder.Connect(robot.get_position_output_port(),
                    controller.get_position_measured_input_port())
    if export_surface_offset:
        builder.ExportInput(env.get_surface_offset_input_port(), "surface_offset")

    builder.ExportOutput(env.get_force_output_port(), "force")
    builder.ExportOutput(robot.get_position_output_port(), "position")
    builder.ExportOutput(robot.get_velocity_output_port(), "velocity")
    builder.ExportOutput(controller.get_position_command_output_port(), "position_command")
    builder.ExportOutput(controller.get_estimates_output_port(), "estimates")
    builder.ExportOutput(controller.get_reference_output_port(), "reference")
    builder.ExportOutput(env.get_surface_output_port(), "surface")

    if logging:
        systems = {"controller": controller, "robot": robot, "environment": env}
        for signal, (system, port) in LOGGED_SIGNALS.items():
            logger = LogVectorOutput(systems[system].GetOutputPort(port), builder, period)
            logger.set_name(f"log_{signal}")
    diagram = builder.Build()
    diagram.set_name(f"line_loop[{scenario.name}]")
    return diagram
