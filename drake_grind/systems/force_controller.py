"""The force-controller contract, and the shipped controllers by ``controller.kind``.

Every loop of the package (the 1-D loop, the grinding cell, the job) closes around one
system named ``controller``. Any Drake ``System`` (a LeafSystem or a Diagram) that honours
this contract can take its place (``MakeLineLoop(scenario, controller=...)``,
``MakeGrindingCell(scenario, controller=...)``, ``MakeGrindingJob(scenario,
controller=...)``), and each builder can leave the place empty (``open_loop=True``) and
export its ports (named ``controller.<port>``, :data:`OPEN_PREFIX`), so that a user wires a
diagram of their own, as with Drake's ``MakeHardwareStation`` (:func:`ConnectController`).

Ports (by name; sizes in brackets; sign convention of EQUATIONS.md, SI units)::

    input   force_measured     [1]  N   measured normal force, compression positive (after
                                        the sensor, the compensation and the supervisor)
    input   position_measured  [1]  m   measured tool position along the tool axis, into
                                        the part positive (1-D: the robot's position)
    input   reference_offset   [1]  m   optional; 0 when unconnected: the trajectory
                                        manager's compensation of the next taught point
    input   engaged            [1]  -   optional; engaged when unconnected: 1 while the
                                        controller drives the tool (the safety supervisor's
                                        force mode), 0 while the supervisor does
    output  position_command   [1]  m   the commanded tool position along the tool axis
    output  estimates          [2]  N/m, m  optional: [k^_e, x^_e] if the law estimates them
    output  reference          [1]  m   optional: the position the law regulates around

Behaviour:

- sampled: the command is updated by a periodic event every ``controller.period`` and
  does NOT depend directly on ``force_measured`` or ``position_measured`` (no direct
  feedthrough; the loops close through the robot and the environment, which are direct
  feedthroughs, so a feedthrough here would be an algebraic loop). It may depend directly
  on ``reference_offset``;
- at t = 0 the command is the tool's initial position (:func:`initial_position`): the
  robot starts at rest where it is;
- while ``engaged`` is 0 the command tracks ``position_measured`` and the law's
  integrators and estimators are frozen or re-initialised there (bumpless transfer): when
  ``engaged`` rises, the first command is where the tool is. A command that jumps more
  than ``safety.max_command_step`` in a period, or lies farther than
  ``safety.max_command_offset`` from the tool, stops the run;
- to be linearised (:mod:`drake_grind.analysis`), it must convert to AutoDiffXd (a
  ``TemplateSystem``) and should name its state (``discrete_state_names()``).

:func:`check_force_controller` checks the ports and the feedthrough of a system;
:func:`MakeForceController` builds the shipped law of a ``ControllerConfig``:

================== =================================================================
``kind``           system
================== =================================================================
fixed              :class:`AdaptiveImpedanceController` with a fixed reference ``x_d``
paper-adaptive     :class:`AdaptiveImpedanceController` (the paper's estimator)
rls                :class:`RlsImpedanceController`
variable-impedance :class:`VariableImpedanceController`
pi-force           :class:`PiForceController`
================== =================================================================
"""

from __future__ import annotations

from drake_grind.config import ArmScenario, ControllerConfig, JobScenario, LineScenario
from drake_grind.models.faults import apply_estimator_faults
from drake_grind.systems.adaptive_impedance import (
    AdaptiveImpedanceController,
    CompiledAdaptiveImpedanceController,
)
from drake_grind.systems.pi_force import CompiledPiForceController, PiForceController
from drake_grind.systems.rls_impedance import RlsImpedanceController
from drake_grind.systems.variable_impedance import VariableImpedanceController

__all__ = ["COMPILED_SYSTEMS", "CONTROLLER_INPUTS", "CONTROLLER_OUTPUTS", "CONTROLLER_SYSTEMS",
           "OPEN_PREFIX",
           "check_force_controller", "MakeForceController", "MakeScenarioController",
           "initial_position", "optional_controller_output", "ConnectController"]

#: Input ports of the contract: name -> (size, required).
CONTROLLER_INPUTS = {"force_measured": (1, True), "position_measured": (1, True),
                     "reference_offset": (1, False), "engaged": (1, False)}
#: Output ports of the contract: name -> (size, required).
CONTROLLER_OUTPUTS = {"position_command": (1, True), "estimates": (2, False),
                      "reference": (1, False)}
#: An open loop (``open_loop=True``) exports the controller's place as its contract's ports
#: with this prefix: the input ``controller.position_command`` and the outputs
#: ``controller.force_measured``, ``controller.position_measured``, ``controller.engaged``
#: and, in a job, ``controller.reference_offset`` (:func:`ConnectController` wires them).
OPEN_PREFIX = "controller."
#: The shipped law of each ``controller.kind``.
CONTROLLER_SYSTEMS = {"fixed": AdaptiveImpedanceController,
                      "paper-adaptive": AdaptiveImpedanceController,
                      "rls": RlsImpedanceController,
                      "variable-impedance": VariableImpedanceController,
                      "pi-force": PiForceController}
#: The kinds whose law also exists compiled (C++, no Python callback): a Diagram with the
#: same ports (``MakeForceController(..., connected_inputs=...)``).
COMPILED_SYSTEMS = {"fixed": CompiledAdaptiveImpedanceController,
                    "paper-adaptive": CompiledAdaptiveImpedanceController,
                    "pi-force": CompiledPiForceController}


def check_force_controller(system) -> None:
    """Raise ``ValueError`` unless ``system`` has the contract's ports (names and sizes)
    and its ``position_command`` has no direct feedthrough from the measurements; the
    message names the port."""
    name = system.get_name() or type(system).__name__
    for direction, spec, has, get in (
            ("input", CONTROLLER_INPUTS, system.HasInputPort, system.GetInputPort),
            ("output", CONTROLLER_OUTPUTS, system.HasOutputPort, system.GetOutputPort)):
        for port, (size, required) in spec.items():
            if not has(port):
                if required:
                    raise ValueError(
                        f"controller {name!r} has no {direction} port {port!r}; a force "
                        f"controller needs inputs force_measured, position_measured and the "
                        f"output position_command (drake_grind.systems.force_controller)")
                continue
            p = get(port)
            if p.size() != size:
                raise ValueError(f"controller {name!r}: {direction} port {port!r} has size "
                                 f"{p.size()}, the contract's is {size}")
    out = system.GetOutputPort("position_command").get_index()
    for port in ("force_measured", "position_measured"):
        i = system.GetInputPort(port).get_index()
        if system.HasDirectFeedthrough(i, out):
            raise ValueError(f"controller {name!r}: position_command depends directly on "
                             f"{port}; a force controller must be sampled (its command a "
                             "function of its state), or the loop is algebraic")


def MakeForceController(config: ControllerConfig, initial_position: float = 0.0, *,
                        connected_inputs=None):
    """The shipped controller of ``config.kind`` (resolved), its first command at
    ``initial_position`` (m along the tool axis).

    With ``connected_inputs`` (the optional inputs, ``reference_offset`` and ``engaged``,
    that the caller will connect), a law that has a compiled form is returned compiled
    (:data:`COMPILED_SYSTEMS`: the same law, ports and numbers, evaluated in C++); the
    optional inputs not listed are
    not exported and are held at their unconnected values. Without it (``None``), or for
    the other kinds, the LeafSystem, whose optional inputs may stay unconnected.
    """
    config.validate()
    kind = config.resolved_kind
    if connected_inputs is not None and kind in COMPILED_SYSTEMS:
        return COMPILED_SYSTEMS[kind](config, initial_position,
                                      connected_inputs=connected_inputs)
    return CONTROLLER_SYSTEMS[kind](config, initial_position)


def initial_position(scenario) -> float:
    """Where the tool is at t = 0 along the tool axis, m: the controller's first command.

    1-D: ``robot.x0``; arm: 0 (the nominal start pose); job: ``-path.approach_mm`` (the
    stand-off above the first taught point)."""
    if isinstance(scenario, LineScenario):
        return float(scenario.robot.x0)
    if isinstance(scenario, JobScenario):
        return -1e-3 * scenario.path.approach_mm
    if isinstance(scenario, ArmScenario):
        return 0.0
    raise ValueError(f"not a scenario: {type(scenario).__name__}")


def MakeScenarioController(scenario):
    """The scenario's own controller (``controller.kind``, with its estimator faults
    applied), starting where the tool is."""
    return MakeForceController(apply_estimator_faults(scenario.controller, scenario.faults),
                               initial_position(scenario))


def optional_controller_output(builder, controller, port: str, size: int):
    """The controller's output ``port``, or, for a law without it, a constant NaN source
    named ``controller_<port>`` in its place (so that the loggers and the exported outputs
    are the same for every controller)."""
    if controller.HasOutputPort(port):
        return controller.GetOutputPort(port)
    import numpy as np
    from pydrake.systems.primitives import ConstantVectorSource

    src = builder.AddNamedSystem(f"controller_{port}",
                                 ConstantVectorSource(np.full(size, np.nan)))
    return src.get_output_port()


def ConnectController(builder, loop, controller) -> None:
    """Wire ``controller`` into an open ``loop`` (both already added to ``builder``): each
    ``controller.<port>`` the loop exports to the controller's port of that name, and the
    controller's ``position_command`` back (the contract is checked first).

    Examples
    --------
    >>> from pydrake.systems.framework import DiagramBuilder
    >>> from drake_grind.line.loop import MakeLineLoop
    >>> from drake_grind.scenarios import load_scenario
    >>> scenario = load_scenario("position-step", ["controller.kind=pi-force"])
    >>> builder = DiagramBuilder()
    >>> loop = builder.AddSystem(MakeLineLoop(scenario, open_loop=True, logging=False))
    >>> mine = builder.AddSystem(MakeForceController(scenario.controller, scenario.robot.x0))
    >>> ConnectController(builder, loop, mine)
    >>> diagram = builder.Build()
    """
    check_force_controller(controller)
    for port in ("force_measured", "position_measured", "engaged", "reference_offset"):
        name = OPEN_PREFIX + port
        if loop.HasOutputPort(name) and controller.HasInputPort(port):
            builder.Connect(loop.GetOutputPort(name), controller.GetInputPort(port))
    builder.Connect(controller.GetOutputPort("position_command"),
                    loop.GetInputPort(OPEN_PREFIX + "position_command"))
