"""A recorded run through the same gravity compensator, safety supervisor and force
controller (with its estimator) as the simulation, in a Drake diagram fed by the log.

::

    ┌───────────┐ wrench, abc ┌────────────────────┐ f ┌────────────┐ f, engaged ┌────────────┐
    │ LogPlayer │────────────▶│ GravityCompensator │──▶│ supervisor │───────────▶│ controller │
    └───────────┘             └────────────────────┘   └────────────┘◀───────────└────────────┘
          │ position, sample_counter ──────────────────────▲  ▲────────────────────────┘
                                                                  position_command

The log's position is what the robot did, so the controller's command goes nowhere: the
replay is the controller's and supervisor's view of the recorded run, with the same
estimates, metrics, plots and fault detections (``status``) as a simulated one. A 1-D
run written as a log replays to its own estimates exactly (tests/io).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_grind.config import ArmScenario, JobScenario, LineScenario
from drake_grind.io.logs import LogError, RecordedLog, check_log
from drake_grind.line.simulation import LineResult
from drake_grind.metrics import line_metrics, program_contact_metrics, safety_metrics
from drake_grind.models.faults import sensor_faults
from drake_grind.models.gravity import ToolGravityModel, rotation_to_kuka_abc
from drake_grind.running import advance_keeping_partial, chunk_stops, final_supervisor_status
from drake_grind.systems.force_controller import (
    MakeScenarioController,
    initial_position,
    optional_controller_output,
)
from drake_grind.systems.gravity_compensator import GravityCompensator
from drake_grind.systems.log_player import LogPlayer
from drake_grind.systems.safety_supervisor import SafetySupervisor

__all__ = ["replay_log", "MakeReplayDiagram", "log_signals"]


def _joint_tcp(log: RecordedLog, scenario) -> tuple[np.ndarray, np.ndarray]:
    """TCP positions and orientations in the world (gravity along -z) from joint positions,
    by the scenario's arm (``arm.model``, its base pose)."""
    from drake_grind.cell.robot_models import add_arm_plant

    if not isinstance(scenario, (ArmScenario, JobScenario)):
        raise LogError(f"{log.source}: joint positions need an arm: a 1-D scenario has none "
                       "(log the position along the tool axis)")
    builder = DiagramBuilder()
    plant, _, arm = add_arm_plant(builder, scenario)
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    if log.joints.shape[1] != plant.num_positions():
        raise LogError(f"{log.source}: {log.joints.shape[1]} joint positions a sample, the arm "
                       f"({scenario.arm.model}) has {plant.num_positions()}")
    p, R = [], []
    for q in log.joints:
        plant.SetPositions(ctx, q)
        X = arm.tcp_frame.CalcPoseInWorld(ctx)
        p.append(X.translation())
        R.append(X.rotation().matrix())
    return np.array(p), np.array(R)


def log_signals(log: RecordedLog, scenario) -> dict[str, np.ndarray]:
    """The player's signals: ``wrench`` (N, 6) in S (a normal force alone becomes
    ``[0, 0, -f, 0, 0, 0]``, the reading of a compensated sensor), ``sensor_abc`` (N, 3),
    ``position`` (N,) along the tool axis from where the controller starts."""
    x0 = initial_position(scenario)
    if log.position is None and log.tcp_xyz is None and log.joints is not None:
        log.tcp_xyz, log.tcp_R = _joint_tcp(log, scenario)
    position = log.tool_axis_position(x0)
    if log.tcp_R is not None:
        abc = np.array([rotation_to_kuka_abc(R) for R in log.tcp_R])
    else:
        abc = np.zeros((log.n, 3))
    if log.wrench is not None:
        wrench = log.wrench
    else:
        wrench = np.zeros((log.n, 6))
        wrench[:, 2] = -log.force
    return {"wrench": wrench, "sensor_abc": abc, "position": position}


def _supervisor(scenario, log: RecordedLog) -> SafetySupervisor:
    """The supervisor as the scenario's own loop builds it (line.loop.MakeLineLoop,
    cell.grinding_cell.WireCell): its noise level, touch-down force and taught surface. The
    taught surface of an arm scenario is ``surface.x_e`` (the cell's is the wheel's depth at
    its start pose, the same for an untilted wheel on a plate); of a job the first taught
    point (0)."""
    c, ap = scenario.controller, scenario.approach
    end = getattr(scenario, "duration", float(log.t[-1]))
    if isinstance(scenario, LineScenario):
        sensor = not scenario.sensor.ideal or bool(sensor_faults(scenario.faults))
        noise = scenario.sensor.force_noise_std_N if sensor else 0.0
        return SafetySupervisor(
            scenario.safety, ap, period=c.period, initial_position=scenario.robot.x0,
            program_end=end, value_stale_check=sensor and noise > 0.0, noise_std=noise,
            f_d=c.f_d if ap.mode == "guarded" else None, surface_hint=scenario.environment.x_e)
    noise = scenario.sensor.force_noise_std_N
    hint = scenario.surface.x_e if isinstance(scenario, ArmScenario) else 0.0
    return SafetySupervisor(
        scenario.safety, ap, period=c.period, initial_position=initial_position(scenario),
        program_end=end, value_stale_check=noise > 0.0, noise_std=noise, f_d=c.f_d,
        surface_hint=hint)


def MakeReplayDiagram(log: RecordedLog, scenario, *, tool: ToolGravityModel | None = None):
    """The diagram that plays ``log`` through the compensator (``tool``: None passes the
    reading through), the supervisor (when ``safety.enabled``) and the scenario's
    controller, with loggers named as the 1-D loop's (``log_force``, ``log_position``,
    ``log_command``, ``log_estimates``, ``log_reference``, ``log_force_measured``,
    ``log_status``)."""
    period = scenario.controller.period
    builder = DiagramBuilder()
    player = builder.AddNamedSystem("player", LogPlayer(log.t, log_signals(log, scenario)))
    comp = builder.AddNamedSystem("compensator", GravityCompensator(tool, inertia=False))
    builder.Connect(player.GetOutputPort("wrench"), comp.get_wrench_measured_input_port())
    builder.Connect(player.GetOutputPort("sensor_abc"), comp.get_sensor_abc_input_port())
    controller = builder.AddNamedSystem("controller", MakeScenarioController(scenario))
    position = player.GetOutputPort("position")
    force = comp.get_normal_force_output_port()
    logs = {"force": force, "position": position}
    builder.Connect(position, controller.GetInputPort("position_measured"))
    if scenario.safety.enabled:
        sup = builder.AddNamedSystem("supervisor", _supervisor(scenario, log))
        builder.Connect(force, sup.get_force_measured_input_port())
        builder.Connect(position, sup.get_position_measured_input_port())
        builder.Connect(player.get_sample_counter_output_port(),
                        sup.get_sample_counter_input_port())
        builder.Connect(controller.GetOutputPort("position_command"),
                        sup.get_position_command_input_port())
        builder.Connect(sup.get_force_filtered_output_port(),
                        controller.GetInputPort("force_measured"))
        if controller.HasInputPort("engaged"):
            builder.Connect(sup.get_engaged_output_port(), controller.GetInputPort("engaged"))
        logs.update(command=sup.get_position_command_output_port(),
                    force_measured=sup.get_force_filtered_output_port(),
                    status=sup.get_status_output_port())
    else:
        builder.Connect(force, controller.GetInputPort("force_measured"))
        logs["command"] = controller.GetOutputPort("position_command")
    logs["estimates"] = optional_controller_output(builder, controller, "estimates", 2)
    logs["reference"] = optional_controller_output(builder, controller, "reference", 1)
    for name, port in logs.items():
        LogVectorOutput(port, builder, period).set_name(f"log_{name}")
    diagram = builder.Build()
    diagram.set_name(f"replay[{scenario.name}]")
    return diagram


def _step_times(scenario) -> list[float]:
    if isinstance(scenario, LineScenario):
        return scenario.environment.step_times()
    if isinstance(scenario, ArmScenario):
        return scenario.surface.step_times()
    return []


def replay_log(log: RecordedLog, scenario, *, tool: ToolGravityModel | None = None,
               progress=None) -> LineResult:
    """Replay ``log`` (checked first) and return its result along the tool axis: the
    logged force and position, the supervisor's command and status, the controller's
    estimates and reference, and the metrics of a 1-D run (:func:`line_metrics`,
    :func:`safety_metrics`, :func:`program_contact_metrics`) plus ``replay_of`` and
    ``replay_samples``.

    Raises
    ------
    LogError
        The log fails :func:`check_log`, or a raw wrench of an arm or job scenario comes
        without the tool's model (``tool``: the ``tool.yaml`` of ``drake-grind calibrate``).
    """
    if not isinstance(scenario, (LineScenario, ArmScenario, JobScenario)):
        raise TypeError(f"scenario must be a drake_grind scenario, got {type(scenario).__name__}")
    scenario.validate()
    cfg = scenario.controller
    check_log(log, f_d=cfg.f_d, period=cfg.period)
    if log.wrench is not None and tool is None and not isinstance(scenario, LineScenario):
        raise LogError(f"{log.source}: a raw F/T wrench needs the tool's weight and centre of "
                       "mass to be compensated: pass --tool TOOL.yaml (the tool.yaml of "
                       "drake-grind calibrate), or log the compensated normal force")
    diagram = MakeReplayDiagram(log, scenario, tool=tool)
    simulator = Simulator(diagram)
    t_end = float(log.t[-1])
    outcome = advance_keeping_partial(
        simulator, chunk_stops(t_end, 0.5),
        on_stop=None if progress is None else (lambda t: progress(min(t / t_end, 1.0))))
    context = simulator.get_context()
    names = [n for n in ("force", "position", "command", "estimates", "reference",
                         "force_measured", "status") if diagram.HasSubsystemNamed(f"log_{n}")]
    logs = {n: diagram.GetSubsystemByName(f"log_{n}").FindLog(context) for n in names}
    n = min(lg.sample_times().size for lg in logs.values())
    t = logs["force"].sample_times()[:n].copy()
    data = {k: lg.data()[:, :n] for k, lg in logs.items()}
    force = data["force"][0].copy()
    est = data["estimates"]
    status = data["status"].T.copy() if "status" in data else None
    end = getattr(scenario, "duration", t_end)
    inside = t <= end + 0.5 * cfg.period
    metrics = line_metrics(t[inside], force[inside], est[0][inside], est[1][inside],
                           f_d=cfg.f_d, band=scenario.settle_band,
                           step_times=_step_times(scenario), wall_time_s=outcome.wall_time_s)
    metrics.update(safety_metrics(t, force, data["position"][0], status,
                                  run_status=outcome.status,
                                  final=final_supervisor_status(diagram, context)))
    metrics.update(program_contact_metrics(
        t, force, metrics, f_d=cfg.f_d, force_limit=scenario.safety.force_limit,
        duration=end, max_out_fraction=scenario.safety.max_out_of_contact_fraction))
    metrics["completed"] = outcome.completed
    metrics["replay_of"] = log.source
    metrics["replay_samples"] = int(log.n)
    nan = np.full(n, np.nan)
    return LineResult(
        scenario=scenario, t=t, force=force, position=data["position"][0].copy(),
        command=data["command"][0].copy(), reference=data["reference"][0].copy(),
        k_e_hat=est[0].copy(), x_e_hat=est[1].copy(), k_e=nan, x_e=nan.copy(),
        metrics=metrics, completed=outcome.completed, error=outcome.error,
        force_measured=data["force_measured"][0].copy() if "force_measured" in data else force,
        status=status)
