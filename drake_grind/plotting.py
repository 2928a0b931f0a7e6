"""Plots in the style of the paper's Fig. 14 / 15 (SI inside, mm at the axes)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from drake_grind.models.removal_map import RemovalMap
from drake_grind.validation import check_empty_figure, check_finite, check_finite_array

__all__ = ["plot_line_result", "plot_line_comparison", "plot_cell_result", "plot_job_force",
           "plot_arm_vs_line", "plot_removal", "plot_residual_marks"]


def plot_line_result(result, *, title: str | None = None) -> Figure:
    """Force with F_d; position with x_e and x^_e; k^_e with k_e.

    Parameters
    ----------
    result : drake_grind.line.simulation.LineResult
        A finished (or partial) run.
    title : str, optional
        Figure title; defaults to the scenario's description.

    Returns
    -------
    matplotlib.figure.Figure
        Three stacked axes sharing the time axis (no pyplot state is touched).
    """
    fig = Figure(figsize=(8, 8), layout="constrained")
    ax_f, ax_x, ax_k = fig.subplots(3, 1, sharex=True)
    f_d = result.scenario.controller.f_d
    ax_f.plot(result.t, result.force, label="contact force f")
    ax_f.axhline(f_d, color="k", ls="--", lw=1, label=f"F_d = {f_d:g} N")
    band = result.scenario.settle_band * abs(f_d)
    ax_f.axhspan(f_d - band, f_d + band, color="0.85", zorder=0,
                 label=f"±{100 * result.scenario.settle_band:g} % band")
    ax_f.set_ylabel("force [N]")
    ax_f.legend(loc="upper right")
    ax_f.grid(True, alpha=0.3)

    ax_x.plot(result.t, 1e3 * result.position, label="tool position x")
    ax_x.plot(result.t, 1e3 * result.x_e, "k--", lw=1, label="surface x_e")
    ax_x.plot(result.t, 1e3 * result.x_e_hat, label="estimate x̂_e")
    ax_x.plot(result.t, 1e3 * result.reference, ":", label="reference x̂_d")
    ax_x.set_ylabel("position along normal [mm]")
    ax_x.legend(loc="lower right")
    ax_x.grid(True, alpha=0.3)

    ax_k.plot(result.t, result.k_e_hat, label="estimate k̂_e")
    ax_k.plot(result.t, result.k_e, "k--", lw=1, label="true k_e")
    ax_k.set_ylabel("stiffness [N/m]")
    ax_k.set_xlabel("time [s]")
    ax_k.legend(loc="center right")
    ax_k.grid(True, alpha=0.3)
    fig.suptitle(title if title is not None else result.scenario.description)
    return fig


def plot_line_comparison(results: dict, *, title: str = "") -> Figure:
    """Force traces of several runs on one axis (e.g. printed vs corrected Eq. 38).

    Parameters
    ----------
    results : dict of str -> LineResult
        Label -> run.
    title : str
        Axes title.
    """
    fig = Figure(figsize=(8, 4), layout="constrained")
    ax = fig.subplots()
    f_d = None
    for label, r in results.items():
        ax.plot(r.t, r.force, label=label)
        f_d = r.scenario.controller.f_d
    if f_d is not None:
        ax.axhline(f_d, color="k", ls="--", lw=1, label=f"F_d = {f_d:g} N")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def plot_cell_result(result, *, title: str | None = None) -> Figure:
    """The grinding cell: force, the sensor raw vs compensated vs true, the TCP correction.

    Parameters
    ----------
    result : drake_grind.cell.simulation.CellResult
        A finished (or partial) run.
    title : str, optional
        Figure title; defaults to the scenario's description.

    Returns
    -------
    matplotlib.figure.Figure
        Four stacked axes sharing the time axis.
    """
    import numpy as np

    fig = Figure(figsize=(9, 10), layout="constrained")
    ax_f, ax_s, ax_x, ax_a = fig.subplots(4, 1, sharex=True)
    sc = result.scenario
    f_d = sc.controller.f_d
    t = result.t
    ax_f.plot(t, result.force, label="true normal force (environment)")
    ax_f.plot(t, result.force_measured, "--", lw=1, label="compensated sensor (controller input)")
    ax_f.axhline(f_d, color="k", ls=":", lw=1, label=f"F_d = {f_d:g} N")
    band = sc.settle_band * abs(f_d)
    ax_f.axhspan(f_d - band, f_d + band, color="0.85", zorder=0)
    ax_f.set_ylabel("normal force [N]")
    ax_f.legend(loc="upper right", fontsize=8)
    ax_f.grid(True, alpha=0.3)

    raw = result.wrench_raw[:, :3]
    comp = result.wrench_compensated[:, :3]
    true = result.contact_force_S
    for j, axis in enumerate("xyz"):
        ax_s.plot(t, raw[:, j], lw=1, color=f"C{j}", alpha=0.45, label=f"raw F{axis}")
        ax_s.plot(t, comp[:, j], lw=1.2, color=f"C{j}", label=f"compensated F{axis}")
        ax_s.plot(t, true[:, j], "k:", lw=0.8, label="true contact" if j == 0 else None)
    ax_s.set_ylabel("sensor force in S [N]")
    ax_s.legend(loc="upper right", fontsize=7, ncol=3)
    ax_s.grid(True, alpha=0.3)

    ax_x.plot(t, 1e3 * result.command, label="correction x_c (command)")
    ax_x.plot(t, 1e3 * result.position, "--", lw=1, label="TCP along tool axis x")
    ax_x.plot(t, 1e3 * result.x_e, "k:", lw=1, label="surface x_e")
    ax_x.plot(t, 1e3 * result.x_e_hat, lw=1, label="estimate x̂_e")
    ax_x.set_ylabel("along tool axis [mm]")
    ax_x.legend(loc="lower right", fontsize=8)
    ax_x.grid(True, alpha=0.3)

    abc = np.degrees(np.unwrap(result.sensor_abc, axis=0)) if result.sensor_abc.size else None
    if abc is not None:
        for j, name in enumerate("ABC"):
            ax_a.plot(t, abc[:, j] - abc[0, j], label=f"{name} (from {abc[0, j]:.1f}°)")
    ax_a.set_ylabel("sensor A, B, C change [deg]")
    ax_a.set_xlabel("time [s]")
    ax_a.legend(loc="upper left", fontsize=8)
    ax_a.grid(True, alpha=0.3)
    fig.suptitle(title if title is not None else sc.description)
    return fig


def plot_job_force(result, *, title: str | None = None) -> Figure:
    """Force along the grinding path: true and measured normal force, F_d, pass ends,
    and the compensation applied to the taught points.

    Parameters
    ----------
    result : drake_grind.job.run.JobResult
    title : str, optional
    """
    fig = Figure(figsize=(10, 6.5), layout="constrained")
    ax_f, ax_c = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
    sc = result.scenario
    f_d = sc.controller.f_d
    s = 1e3 * result.progress * sum(result.plan.pass_lengths)
    moving = result.t >= result.motion_start_s
    band = sc.settle_band * abs(f_d)
    ax_f.axhspan(f_d - band, f_d + band, color="C2", alpha=0.18, zorder=0,
                 label=f"±{100 * sc.settle_band:g} % of F_d")
    ax_f.plot(s[moving], result.force_measured[moving], color="C1", lw=0.6, alpha=0.7,
              label="compensated sensor (controller input)")
    ax_f.plot(s[moving], result.force[moving], color="C0", lw=1.0, label="true normal force")
    ax_f.axhline(f_d, color="k", ls="--", lw=1, label=f"F_d = {f_d:g} N")
    m = result.metrics
    if m.get("force_fluctuation_max_N") is not None:
        fl = m["force_fluctuation_max_N"]
        for y in (f_d - fl, f_d + fl):
            ax_f.axhline(y, color="C3", ls=":", lw=0.9,
                         label=(f"max fluctuation ±{fl:.2f} N ({m['force_fluctuation_pct']:.1f} %)"
                                if y < f_d else None))
    total = sum(result.plan.pass_lengths)
    for k in range(1, sc.passes):
        ax_f.axvline(1e3 * total * k / sc.passes, color="0.6", lw=0.8)
    ax_f.set_ylabel("normal force [N]")
    ax_f.legend(loc="upper right", fontsize=8)
    ax_f.grid(True, alpha=0.3)
    if not sc.controller.estimates_environment and sc.path.compensate_next:
        ax_c.plot(s[moving], 1e3 * result.compensation[moving, 1],
                  label="learnt offset of the next point (feeds the fixed reference)")
    else:
        ax_c.plot(s[moving], 1e3 * result.x_e_hat[moving], lw=0.8,
                  label="estimate x̂_e (the adaptive law's surface offset)")
    ax_c.plot(s[moving], 1e3 * result.command[moving], lw=0.8,
              label="correction x_c along the tool axis")
    ax_c.set_ylabel("[mm]")
    ax_c.set_xlabel("distance along the path [mm]")
    ax_c.legend(loc="upper right", fontsize=8)
    ax_c.grid(True, alpha=0.3)
    fig.suptitle(title if title is not None else sc.description)
    return fig


def plot_arm_vs_line(arm_result, line_result, *, t_step: float | None = None,
                     title: str | None = None) -> Figure:
    """True normal force through the arm against the 1-D model, with a zoom on the step.

    ``t_step`` (s) defaults to the arm scenario's first surface step; without one the
    zoom shows the first contact.
    """
    sc = arm_result.scenario
    if t_step is None:
        steps = sc.surface.step_times()
        t_step = min(steps) if steps else arm_result.metrics.get("t_first_contact_s") or 0.0
    fig = Figure(figsize=(12, 3.6), layout="constrained")
    ax, ax_zoom = fig.subplots(1, 2, gridspec_kw={"width_ratios": [2, 1]})
    for a in (ax, ax_zoom):
        a.plot(arm_result.t, arm_result.force, label="arm: true normal force")
        a.plot(line_result.t, line_result.force, "--", label="1-D model")
        a.axhline(sc.controller.f_d, color="k", ls=":", lw=1, label="F_d")
        a.grid(True, alpha=0.3)
        a.set_xlabel("time [s]")
    ax.set_ylabel("normal force [N]")
    ax.set_title(title or f"{sc.name} vs {line_result.scenario.name}")
    ax.legend(fontsize=8)
    ax_zoom.set_xlim(t_step - 0.1, t_step + 0.5)
    near = [r.force[r.t > t_step - 0.1] for r in (arm_result, line_result)]
    near = [f for f in near if f.size]
    if near:
        ax_zoom.set_ylim(min(f.min() for f in near) - 0.5, max(f.max() for f in near) + 0.5)
    ax_zoom.set_title(f"around t = {t_step:g} s")
    return fig


def plot_removal(removal_map: RemovalMap, *, title: str | None = None, cmap: str = "viridis",
                 fig=None):
    """Removal depth map (µm) over the patch (mm).

    Parameters
    ----------
    removal_map : RemovalMap
        The map to draw.
    title : str, optional
        Axes title; default states the removed volume and the deepest over-grind.
    cmap : str, optional
        Matplotlib colour map. Default "viridis".
    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into. Default: a new 6 x 4.5 in figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(removal_map, RemovalMap):
        raise ValueError(f"removal_map must be a RemovalMap, got {type(removal_map).__name__}")
    fig = check_empty_figure(fig, (6.0, 4.5))
    ax = fig.subplots()
    x0, y0, w, h = removal_map.patch
    extent_mm = [x0 * 1e3, (x0 + w) * 1e3, y0 * 1e3, (y0 + h) * 1e3]
    im = ax.imshow(removal_map.removal_depth * 1e6, origin="lower", extent=extent_mm,
                   cmap=cmap, aspect="equal", interpolation="nearest")
    fig.colorbar(im, ax=ax, label="removal depth (µm)")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    if title is None:
        title = (f"removed {removal_map.removed_volume * 1e9:.3g} mm³, "
                 f"over-grind {removal_map.overgrind_depth() * 1e6:.3g} µm")
    ax.set_title(title)
    return fig


def plot_residual_marks(residual_heights_um, *, target_um: float | None = None,
                        title: str = "Residual milling-mark height", fig=None):
    """Residual mark height (µm) against pass number.

    Parameters
    ----------
    residual_heights_um : array_like
        Residual peak-to-valley after each pass, um; entry 0 is before the
        first pass.
    target_um : float, optional
        A horizontal reference line, um (e.g. a roughness target).
    title : str, optional
        Axes title.
    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into. Default: a new 6 x 3.5 in figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    r = check_finite_array("residual_heights_um", residual_heights_um)
    if r.ndim != 1 or r.size == 0:
        raise ValueError(f"residual_heights_um must be a non-empty 1-D array, got shape {r.shape}")
    fig = check_empty_figure(fig, (6.0, 3.5))
    ax = fig.subplots()
    ax.plot(np.arange(r.size), r, "o-", color="C0", ms=4)
    if target_um is not None:
        ax.axhline(check_finite("target_um", target_um), color="0.5", ls="--", lw=1.0)
    ax.set_xlabel("pass (0: before the first)")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel("residual mark height (µm)")
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.set_title(title)
    return fig


def plot_path_speed(timing, *, title: str | None = None) -> Figure:
    """The timed path's speed: along the path, and over the path in plan view.

    Top: the planned speed against the distance along the path (mm/s over mm) with the
    programmed feed speed, the blends' zones shaded; bottom: the TCP path seen from above
    (x, y in the robot base, mm), coloured by the speed, the taught points and the exact
    stops marked. Only corners turning by more than 30 degrees are shaded (on a curved
    part every taught point along a track is a gentle bend, blended too).

    Parameters
    ----------
    timing : drake_grind.systems.trajectory_manager.PathTiming
    title : str, optional
    """
    t = np.linspace(timing.start_time, timing.end_time, 8001)
    s = timing.s_at(t)
    v = 1e3 * timing.profile.speed(t)
    p = 1e3 * timing.path.position(s)
    v_p = 1e3 * timing.feed_speed
    fig = Figure(figsize=(10, 8), layout="constrained")
    ax_v, ax_p = fig.subplots(2, 1, height_ratios=[1, 1.6])
    corner = np.radians(30.0)  # shade the corners, not the gentle bends along a track
    for pc in timing.path.pieces:
        if pc.kind == "blend" and timing.path.turning_angle[pc.corner] > corner:
            ax_v.axvspan(1e3 * pc.s0, 1e3 * pc.s1, color="C1", alpha=0.25, lw=0)
    ax_v.plot(1e3 * s, v, color="C0", lw=1.0, label="planned speed")
    ax_v.axhline(v_p, color="k", ls="--", lw=0.9, label=f"programmed {v_p:g} mm/s")
    ax_v.axvspan(np.nan, np.nan, color="C1", alpha=0.25, label="corner blends (> 30°)")
    ax_v.set_xlabel("distance along the path (mm)")
    ax_v.set_ylabel("speed (mm/s)")
    ax_v.set_ylim(0, 1.15 * max(v_p, float(v.max())))
    ax_v.set_xlim(0, 1e3 * timing.length)
    ax_v.legend(loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=3, fontsize=8,
                frameon=False)
    ax_v.grid(True, alpha=0.3)
    sc = ax_p.scatter(p[:, 0], p[:, 1], c=v, s=2, cmap="viridis", vmin=0, vmax=v_p)
    taught = 1e3 * timing.path.points
    ax_p.plot(taught[:, 0], taught[:, 1], "+", color="0.5", ms=5, label="taught points")
    stops = [i for i in timing.stops if 0 < i < len(taught) - 1]
    if stops:
        ax_p.plot(taught[stops, 0], taught[stops, 1], "s", mfc="none", color="C3", ms=7,
                  label="exact stops")
    ax_p.set_aspect("equal", adjustable="datalim")
    ax_p.set_xlabel("x (mm)")
    ax_p.set_ylabel("y (mm)")
    fig.colorbar(sc, ax=ax_p, label="speed (mm/s)", fraction=0.04, pad=0.01)
    ax_p.legend(loc="upper right", fontsize=8)
    ax_p.grid(True, alpha=0.3)
    m = getattr(timing, "moment_estimate", None)
    default = (f"Planned speed: {1e3 * timing.length:.0f} mm in "
               f"{timing.end_time - timing.start_time:.1f} s")
    if m is not None:
        default += f", tool moment planned ≤ {m.peak_Nm:.1f} N m"
    fig.suptitle(title if title is not None else default)
    return fig
