"""Plots in the style of the paper's Fig. 14 / 15 (SI inside, mm at the axes)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from drake_grind.models.removal_map import RemovalMap
from drake_grind.validation import check_empty_figure, check_finite, check_finite_array

__all__ = ["plot_line_result", "plot_line_comparison", "plot_cell_result", "plot_job_force",
           "plot_arm_vs_line", "plot_removal", "plot_residual_marks", "plot_job_path"]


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


def _grinding_limits(values, f_d=None, band=0.0, extra=(), pad=0.15):
    """Axis limits that show ``values`` (the grinding phase), the band around ``f_d`` and
    the ``extra`` lines, with ``pad`` of the span either side."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    pts = list(v[[0, -1]] if v.size else [])
    if v.size:
        pts += [np.percentile(v, 0.1), np.percentile(v, 99.9)]
    if f_d is not None:
        pts += [f_d - band, f_d + band]
    pts += [x for x in extra if x is not None and np.isfinite(x)]
    if not pts:
        return None
    lo, hi = min(pts), max(pts)
    span = max(hi - lo, 1e-9)
    return lo - pad * span, hi + pad * span


def plot_job_force(result, *, title: str | None = None) -> Figure:
    """Force along the grinding path: true and measured normal force against ``F_d`` with
    its settling band, and the correction applied along the tool axis.

    The force axis is scaled to the grinding phase (the path between first contact and
    its end), so the ±band around ``F_d`` is readable; the approach and the retract,
    which would set it to 0 N, are marked at the ends of the path (their times and the
    impact peak in the labels) and drawn outside it. Legends sit beside the axes.

    Parameters
    ----------
    result : drake_grind.job.run.JobResult
    title : str, optional
        Figure title; defaults to the run's facts (scenario name, path kind, path length,
        passes, F_d).
    """
    fig = Figure(figsize=(11, 6.5), layout="constrained")
    ax_f, ax_c = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
    sc = result.scenario
    f_d = sc.controller.f_d
    total = sum(result.plan.pass_lengths)
    s = 1e3 * result.progress * total
    moving = result.t >= result.motion_start_s
    grinding = moving & (result.progress < 1.0)  # after the path's end: the retract
    if not grinding.any():
        grinding = moving
    band = sc.settle_band * abs(f_d)
    m = result.metrics
    ax_f.axhspan(f_d - band, f_d + band, color="C2", alpha=0.25, zorder=0,
                 label=f"F_d ± {100 * sc.settle_band:g} % (± {band:.2g} N)")
    ax_f.plot(s[moving], result.force_measured[moving], color="C1", lw=0.6, alpha=0.7,
              label="compensated sensor (controller input)")
    ax_f.plot(s[moving], result.force[moving], color="C0", lw=1.0, label="true normal force")
    ax_f.axhline(f_d, color="k", ls="--", lw=1, label=f"F_d = {f_d:g} N")
    fl = m.get("force_fluctuation_max_N")
    if fl is not None:
        for y in (f_d - fl, f_d + fl):
            ax_f.axhline(y, color="C3", ls=":", lw=0.9,
                         label=(f"max fluctuation ± {fl:.2f} N "
                                f"({m['force_fluctuation_pct']:.1f} %)" if y < f_d else None))
    for k in range(1, sc.passes):
        ax_f.axvline(1e3 * total * k / sc.passes, color="0.6", lw=0.8)
    # the ends of the path: the approach before it, the retract after it
    t_contact, impact = m.get("t_first_contact_s"), m.get("impact_peak_N")
    approach = "approach" + (f": contact at {t_contact:.2f} s" if t_contact is not None
                             else "") + (f", impact {impact:.3g} N" if impact is not None
                                         else "")
    ax_f.axvline(0.0, color="0.35", lw=1.2, ls="-.", label=approach)
    retract = ~grinding & moving & (result.progress >= 1.0)
    if retract.any():
        t_r = float(result.t[retract][0])
        ax_f.axvline(1e3 * total, color="0.35", lw=1.2, ls=(0, (1, 1)),
                     label=f"retract from {t_r:.2f} s (force to 0 N, off the axis)")
    lim = _grinding_limits(np.concatenate([result.force[grinding],
                                           result.force_measured[grinding]]),
                           f_d, band, extra=[f_d - fl, f_d + fl] if fl is not None else ())
    if lim is not None:
        ax_f.set_ylim(*lim)
    ax_f.set_ylabel("normal force (N)")
    ax_f.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0, fontsize=8)
    ax_f.grid(True, alpha=0.3)
    if not sc.controller.estimates_environment and sc.path.compensate_next:
        lower = 1e3 * result.compensation[:, 1]
        lower_label = "learnt offset of the next point (feeds the fixed reference)"
    else:
        lower = 1e3 * result.x_e_hat
        lower_label = "estimate x̂_e (the adaptive law's surface offset)"
    command = 1e3 * result.command
    ax_c.plot(s[moving], lower[moving], lw=0.8, label=lower_label)
    ax_c.plot(s[moving], command[moving], lw=0.8, label="correction x_c along the tool axis")
    lim = _grinding_limits(np.concatenate([lower[grinding], command[grinding]]))
    if lim is not None:
        ax_c.set_ylim(*lim)
    ax_c.set_ylabel("along the tool axis (mm)")
    ax_c.set_xlabel("distance along the path (mm)")
    ax_c.set_xlim(-0.02 * 1e3 * total, 1.02 * 1e3 * total)
    ax_c.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0, fontsize=8)
    ax_c.grid(True, alpha=0.3)
    if title is None:
        # From what was run, not the scenario's description: a patch or pass count
        # overridden on the command line must not leave the figure naming the shipped one.
        title = (f"{sc.name}: {sc.path.kind}, {1e3 * total:.0f} mm of path in {sc.passes} "
                 f"pass{'es' if sc.passes != 1 else ''} at F_d = {f_d:g} N")
        if result.metrics.get("engine") == "reduced":
            title += " (reduced engine: no arm dynamics)"
    fig.suptitle(title)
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
    """Removal depth map (µm) over the patch (mm), and its profile across the feed.

    The map is drawn with an anti-aliasing filter (no moiré where the screen's pixels and
    the map's cells do not line up, as with the 2 mm milling cusps at 0.5 mm cells), in
    axes shaped like the patch; beside it the depth across ``y`` (mean over ``x``, with
    its range), drawn cell by cell at the map's own resolution, so every cusp and the
    tracks' overlaps read as they are.

    Parameters
    ----------
    removal_map : RemovalMap
        The map to draw.
    title : str, optional
        Figure title; default states the removed volume and the deepest over-grind.
    cmap : str, optional
        Matplotlib colour map. Default "viridis".
    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into. Default: a new figure shaped like the patch.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(removal_map, RemovalMap):
        raise ValueError(f"removal_map must be a RemovalMap, got {type(removal_map).__name__}")
    x0, y0, w, h = removal_map.patch
    aspect = h / w
    map_w = 5.2
    fig = check_empty_figure(fig, (map_w + 2.6, min(max(map_w * aspect + 1.9, 3.2), 9.5)))
    ax, ax_p = fig.subplots(1, 2, sharey=True, width_ratios=[map_w, 1.8])
    depth_um = removal_map.removal_depth * 1e6
    extent_mm = [x0 * 1e3, (x0 + w) * 1e3, y0 * 1e3, (y0 + h) * 1e3]
    im = ax.imshow(depth_um, origin="lower", extent=extent_mm, cmap=cmap, aspect="equal",
                   interpolation="antialiased", interpolation_stage="rgba")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    fig.colorbar(im, ax=ax, label="removal depth (µm)", location="bottom", pad=0.02,
                 shrink=0.8, aspect=40)
    ax.margins(0)
    # the cusps across the feed, at the map's resolution (one step per cell row)
    y_mm = np.linspace(y0, y0 + h, depth_um.shape[0] + 1) * 1e3
    mean, lo, hi = depth_um.mean(axis=1), depth_um.min(axis=1), depth_um.max(axis=1)
    ax_p.fill_betweenx(np.repeat(y_mm, 2)[1:-1], np.repeat(lo, 2), np.repeat(hi, 2),
                       color="C0", alpha=0.25, lw=0, label="range over x")
    ax_p.stairs(mean, y_mm, orientation="horizontal", color="C0", lw=1.0,
                label="mean over x")
    ax_p.set_xlabel("removal depth (µm)")
    ax_p.set_xlim(left=0.0)
    ax_p.grid(True, alpha=0.3)
    ax_p.legend(loc="upper left", bbox_to_anchor=(0.0, -0.12), fontsize=7, frameon=False)
    ax_p.tick_params(labelleft=False)
    if title is None:
        title = (f"removed {removal_map.removed_volume * 1e9:.3g} mm³, "
                 f"over-grind {removal_map.overgrind_depth() * 1e6:.3g} µm")
    fig.suptitle(title)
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


def plot_job_path(surface, *, patch, path_xy, nx: int = 200, ny: int = 136, fig=None):
    """The job's path on the part: the surface's radius of curvature (mm) with the zone
    boundaries as labelled contours, and the patch drawn large with the path over it.

    Left, the whole surface: ``R = 1 / max(|k1|, |k2|)`` in mm on a logarithmic colour
    scale (the paper's zones are radius bands: Zone 1 from 303 to 1000 mm, Zone 2 to
    1724 mm, Zone 3 to 6250 mm), the boundaries labelled ``R = ... mm``, the patch as a
    red rectangle. Right, the patch itself, the same radius map behind the path (start
    and end marked), so the tracks and the turns are legible.

    Parameters
    ----------
    surface : GraphSurface
        The part's surface.
    patch : tuple of float
        ``(x0, y0, width, height)`` of the ground patch (m).
    path_xy : array_like
        The tool path, ``(N, 2)`` of ``x, y`` (m).
    nx, ny : int, optional
        Sampling cells of the radius map (:func:`~drake_grind.models.workpiece.zone_map`).
    fig : matplotlib.figure.Figure, optional
        An empty figure to draw into. Default: a new 12 x 5 in figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.colors import LogNorm
    from matplotlib.patches import Rectangle

    from drake_grind.models.workpiece import CURVATURE_ZONES_PER_MM, zone_map

    xy = check_finite_array("path_xy", path_xy)
    if xy.ndim != 2 or xy.shape[1] != 2 or xy.shape[0] < 2:
        raise ValueError(f"path_xy must be (N, 2) with N >= 2, got shape {xy.shape}")
    try:
        px, py, pw, ph = (float(v) for v in patch)
    except (TypeError, ValueError):
        raise ValueError(f"patch must be (x0, y0, width, height) in m, got {patch!r}") from None
    fig = check_empty_figure(fig, (12.0, 5.0))
    ax, ax_z = fig.subplots(1, 2, width_ratios=[1.45, 1.0])
    zm = zone_map(surface, nx, ny)
    xm, ym = zm["x"] * 1e3, zm["y"] * 1e3
    with np.errstate(divide="ignore"):
        r_mm = 1.0 / np.maximum(zm["abs_curvature_per_mm"], 1e-12)
    r_mm = np.minimum(r_mm, 1e5)  # a flat region: beyond the scale (100 m)
    lo = max(float(r_mm.min()), 1.0)
    norm = LogNorm(vmin=lo, vmax=max(float(r_mm.max()), 10.0 * lo))  # a plate: one colour
    levels = np.geomspace(norm.vmin, norm.vmax, 25)
    bounds = sorted({1.0 / b for zone in CURVATURE_ZONES_PER_MM.values() for b in zone})
    inside = [b for b in bounds if r_mm.min() < b < r_mm.max()]
    for a in (ax, ax_z):
        cf = a.contourf(xm, ym, r_mm, levels=levels, norm=norm, cmap="viridis_r")
        if inside:
            cs = a.contour(xm, ym, r_mm, levels=inside, colors="k", linewidths=1.0)
            a.clabel(cs, fmt=lambda v: f"R = {v:.0f} mm", fontsize=8)
        a.set_aspect("equal")
        a.set_xlabel("x (mm)")
        a.set_ylabel("y (mm)")
    cb = fig.colorbar(cf, ax=ax, label="radius of curvature (mm)", location="left", pad=0.02)
    ticks = [v for v in (100, 200, 300, 500, 1000, 2000, 3000, 5000, 10000, 20000, 50000)
             if norm.vmin <= v <= norm.vmax]
    cb.set_ticks(ticks, labels=[f"{v:g}" for v in ticks])
    cb.ax.minorticks_off()
    ax.add_patch(Rectangle((px * 1e3, py * 1e3), pw * 1e3, ph * 1e3, fill=False,
                           edgecolor="r", linewidth=1.8))
    ax.annotate("patch (right)", (1e3 * (px + pw), 1e3 * (py + ph)), xytext=(6, 6),
                textcoords="offset points", color="r", fontsize=9, weight="bold")
    ax.set_title("the part: radius of curvature")
    pad = 0.08 * max(pw, ph) * 1e3
    ax_z.set_xlim(1e3 * px - pad, 1e3 * (px + pw) + pad)
    ax_z.set_ylim(1e3 * py - pad, 1e3 * (py + ph) + pad)
    ax_z.add_patch(Rectangle((px * 1e3, py * 1e3), pw * 1e3, ph * 1e3, fill=False,
                             edgecolor="r", linewidth=1.2, ls="--"))
    ax_z.plot(1e3 * xy[:, 0], 1e3 * xy[:, 1], color="w", lw=2.4)
    ax_z.plot(1e3 * xy[:, 0], 1e3 * xy[:, 1], color="k", lw=1.0, label="tool path")
    ax_z.plot(*(1e3 * xy[0]), "o", color="C2", mec="k", ms=7, label="start")
    ax_z.plot(*(1e3 * xy[-1]), "s", color="C3", mec="k", ms=7, label="end")
    length_mm = 1e3 * float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    ax_z.set_title(f"the patch {1e3 * pw:.0f} x {1e3 * ph:.0f} mm: path {length_mm:.0f} mm")
    ax_z.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0, fontsize=8)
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
