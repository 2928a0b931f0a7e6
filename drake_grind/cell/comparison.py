"""The arm against the 1-D model: the same controller, surface and steps, through the cell
and along an ideal normal, side by side."""

from __future__ import annotations

import copy
import dataclasses as dc

from drake_grind.cell.simulation import CellResult, simulate_cell
from drake_grind.config import ArmScenario, EnvironmentConfig, LineScenario, RobotLoopConfig
from drake_grind.line.simulation import LineResult, simulate_line
from drake_grind.metrics import approach_speed
from drake_grind.tables import format_table

__all__ = ["COMPARISON_METRICS", "ArmLineComparison", "line_counterpart", "compare_with_line",
           "comparison_report"]

#: The metrics shown side by side (keys of both runs' ``metrics``), then the approach speed.
COMPARISON_METRICS = ("t_first_contact_s", "peak_force_N", "settling_time_contact_s",
                      "settling_time_step_s", "peak_force_after_step_N", "steady_state_error_N",
                      "force_error_rms_N", "approach_mm_per_s")


def line_counterpart(arm: ArmScenario) -> LineScenario:
    """The 1-D scenario of an arm scenario: its controller, duration and settling band, a
    spring with the surface's stiffness, position, damping and steps, and an ideal inner
    position loop starting at rest at ``x = 0`` (the TCP's start; the surface is ``x_e``
    ahead of it in both).

    Raises
    ------
    ValueError
        For a scenario that sweeps the tool over a curved surface (no 1-D counterpart).
    """
    if arm.sweep.enabled:
        raise ValueError(f"'{arm.name}' sweeps the tool (sweep.enabled); only a tool pressing "
                         "along a fixed axis has a 1-D counterpart")
    s = arm.surface
    return LineScenario(
        name=f"{arm.name}-1d", description=f"1-D counterpart of {arm.name}",
        duration=arm.duration, settle_band=arm.settle_band,
        controller=copy.deepcopy(arm.controller),
        environment=EnvironmentConfig(k_e=s.k_e, x_e=s.x_e, b_e=s.b_e,
                                      k_e_steps=copy.deepcopy(s.k_e_steps),
                                      x_e_steps=copy.deepcopy(s.x_e_steps)),
        robot=RobotLoopConfig(model="ideal", x0=0.0))


@dc.dataclass
class ArmLineComparison:
    """Both runs and their metrics side by side (``rows``: label -> metric -> value)."""

    arm: CellResult
    line: LineResult
    rows: dict


def _row(result) -> dict:
    row = {k: result.metrics.get(k) for k in COMPARISON_METRICS[:-1]}
    v = approach_speed(result.t, result.position, result.force)
    row["approach_mm_per_s"] = None if v is None else 1e3 * v
    return row


def compare_with_line(arm: ArmScenario, *, cell=None, progress=None) -> ArmLineComparison:
    """Run an arm scenario and its :func:`line_counterpart`; tabulate
    :data:`COMPARISON_METRICS` for both (the arm's on its true contact force).

    ``cell`` reuses a built :class:`~drake_grind.cell.grinding_cell.GrindingCell` (and
    its identification); ``progress`` is passed to :func:`simulate_cell`.
    """
    arm_run = simulate_cell(arm, cell=cell, progress=progress)
    line_run = simulate_line(line_counterpart(arm))
    return ArmLineComparison(arm=arm_run, line=line_run,
                             rows={"arm (true force)": _row(arm_run), "1-D model": _row(line_run)})


def comparison_report(cmp: ArmLineComparison) -> str:
    """The comparison as text: both runs' :data:`COMPARISON_METRICS` (two tables), then what
    the arm adds: the command - TCP gap along the tool axis at the end (the arm's
    compliance under the contact force, um), the compensated sensor's error, the gravity
    residual in free space, the interface's rate-limited cycles and the real-time factors."""
    arm_run, line_run = cmp.arm, cmp.line
    sc = arm_run.scenario
    steps = sc.surface.step_times()
    cols = list(COMPARISON_METRICS)
    out = [f"duration {sc.duration:g} s" + (f", step at {min(steps):g} s" if steps else "")]
    if not arm_run.completed:
        out.append(f"arm run stopped early: {arm_run.error}")
    for part in (cols[:4], cols[4:]):
        out += [format_table({k: {c: v[c] for c in part} for k, v in cmp.rows.items()}, part),
                ""]
    m = arm_run.metrics
    lag = 1e6 * (arm_run.command[-1] - arm_run.position[-1])
    out.append(f"arm at the end: command - TCP along the tool axis {lag:+.2f} um at "
               f"{arm_run.force[-1]:.3f} N (the arm's compliance under the contact force)")
    out.append(f"arm: compensated sensor - true force at the end "
               f"{m['measured_force_error_N']:+.2e} N, gravity residual in free space "
               f"{m['gravity_residual_max_N']:.2e} N, interface rate-limited cycles "
               f"{m['interface_limited_cycles']}, real-time factor {m['real_time_factor']:.2f} "
               f"(1-D: {line_run.metrics['real_time_factor']:.1f})")
    return "\n".join(out)
