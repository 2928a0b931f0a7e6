"""The plots of a sweep: heat maps of metrics over two varied keys, with the discrete
law's Jury limit in ``k_e`` drawn over them where one exists, and the failure map."""

from __future__ import annotations

import logging
import math
from pathlib import Path

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from drake_grind.sweep.stability import STIFFNESS_KEYS, limit_along
from drake_grind.sweep.table import OUTCOMES

__all__ = ["as_columns", "default_metrics", "plot_metric_map", "plot_failure_map",
           "plot_sweep_heatmaps", "write_sweep_plots", "OUTCOME_COLOURS", "axis_label"]

#: One colour per outcome: greens done, amber not settled, purples contact, blues and
#: browns the supervisor's stops by reason, red only a divergence, black a set that failed.
OUTCOME_COLOURS = {"settled": "#2ca02c", "completed": "#8fd18f", "not settled": "#ff9f1c",
                   "contact lost": "#9467bd", "stopped: no contact": "#c5b0d5",
                   "stopped: sensor saturated": "#17becf", "stopped: sensor lost": "#9edae5",
                   "stopped: position command": "#1f77b4", "stopped: force limit": "#8c564b",
                   "stopped": "#c49c94", "unstable": "#d62728", "failed": "#222222"}
_DEFAULT_METRICS = {
    "line": ("settling_time_contact_s", "settling_time_step_s", "impact_peak_N",
             "force_error_rms_N"),
    "arm": ("settling_time_contact_s", "settling_time_step_s", "impact_peak_N",
            "force_error_rms_N"),
    "job": ("force_fluctuation_max_N", "efficiency_cm2_per_s", "force_error_rms_N"),
}


def as_columns(table) -> dict[str, np.ndarray]:
    """Rows (a list of dicts) or columns (:func:`~drake_grind.sweep.table.read_table`) as
    columns of NumPy arrays."""
    if isinstance(table, dict):
        return table
    keys = []
    for row in table:
        keys += [k for k in row if k not in keys]
    out = {}
    for k in keys:
        vals = [row.get(k) for row in table]
        if all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))
               for v in vals):
            out[k] = np.array([np.nan if v is None else float(v) for v in vals])
        else:
            arr = np.empty(len(vals), dtype=object)
            arr[:] = vals
            out[k] = arr
    return out


def default_metrics(kind: str, columns: dict) -> list[str]:
    """The metrics a sweep's heat map shows by default: those of its kind that have a
    value in at least one set."""
    out = []
    for m in _DEFAULT_METRICS.get(kind, ()):
        col = columns.get(m)
        if col is not None and col.dtype.kind == "f" and np.isfinite(col).any():
            out.append(m)
    return out


def _numeric(col) -> bool:
    return np.asarray(col).dtype.kind in "fiu"


def _axis_values(col):
    vals = np.unique(np.asarray(col, dtype=float))
    return vals[np.isfinite(vals)]


def _is_log(vals) -> bool:
    vals = np.asarray(vals, dtype=float)
    if vals.size < 3 or np.any(vals <= 0):
        return False
    r = vals[1:] / vals[:-1]
    return bool(np.allclose(r, r[0], rtol=1e-6) and r[0] > 1.5)


def _edges(vals, log: bool):
    """Cell edges around grid values (geometric midpoints on a log axis)."""
    v = np.asarray(vals, dtype=float)
    if v.size == 1:
        return np.array([v[0] * 0.9, v[0] * 1.1]) if log else np.array([v[0] - 0.5,
                                                                          v[0] + 0.5])
    if log:
        lv = np.log(v)
        mid = np.exp(0.5 * (lv[1:] + lv[:-1]))
        return np.concatenate([[v[0] ** 2 / mid[0]], mid, [v[-1] ** 2 / mid[-1]]])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def _grid(columns, x, y, values, reduce):
    """``values`` on the (x, y) grid, reduced over the sets of each cell."""
    xs, ys = _axis_values(columns[x]), _axis_values(columns[y])
    xi = np.searchsorted(xs, np.asarray(columns[x], dtype=float))
    yi = np.searchsorted(ys, np.asarray(columns[y], dtype=float))
    grid = np.full((ys.size, xs.size), np.nan)
    for j in range(ys.size):
        for i in range(xs.size):
            sel = (xi == i) & (yi == j)
            if sel.any():
                grid[j, i] = reduce(np.asarray(values)[sel])
    return xs, ys, grid


def _draw_limit(ax, base, kind, x, y, xs, ys, log_x, log_y):
    """The Jury limit in k_e over the plane, if one axis is the stiffness."""
    k_key = STIFFNESS_KEYS.get(kind)
    if base is None or k_key not in (x, y):
        return False
    other = y if x == k_key else x
    other_vals = ys if x == k_key else xs
    dense = (np.geomspace(other_vals.min(), other_vals.max(), 200)
             if (log_y if x == k_key else log_x) and other_vals.min() > 0
             else np.linspace(other_vals.min(), other_vals.max(), 200))
    limit = limit_along(base, other, dense)
    label = "Jury limit in k_e (one sample of delay)"
    k_range = xs if x == k_key else ys
    if limit.min() > k_range.max() or limit.max() < k_range.min():
        # off the plot: say where it is
        ax.plot([], [], "k--", lw=1.3, label=f"Jury limit in k_e: {limit.min():.3g}"
                + (f" to {limit.max():.3g}" if limit.max() > limit.min() * 1.001 else "")
                + " N/m, off the plot")
        return True
    if x == k_key:
        ax.plot(limit, dense, "w-", lw=2.5, zorder=5)
        ax.plot(limit, dense, "k--", lw=1.3, zorder=6, label=label)
    else:
        ax.plot(dense, limit, "w-", lw=2.5, zorder=5)
        ax.plot(dense, limit, "k--", lw=1.3, zorder=6, label=label)
    return True
#: A metric's unit from the end of its name (the longest match first).
_METRIC_UNITS = (("_cm2_per_s", "cm²/s"), ("_mm_per_s", "mm/s"), ("_N_per_m", "N/m"),
                 ("_mm3", "mm³"), ("_cm2", "cm²"), ("_Nm", "N m"), ("_um", "µm"),
                 ("_mm", "mm"), ("_pct", "%"), ("_N", "N"), ("_s", "s"), ("_m", "m"))
#: The units of the scenario keys sweeps vary most (SI, as a scenario holds them).
_KEY_UNITS = {"controller.f_d": "N", "path.feed_speed": "m/s", "environment.k_e": "N/m",
              "controller.impedance.b_d": "N s/m", "controller.impedance.m_d": "kg",
              "controller.impedance.k_d": "N/m", "duration": "s",
              "safety.force_limit": "N", "environment.x_e": "m"}


def axis_label(name: str) -> str:
    """The label of a varied key or a metric, with its unit: ``controller.f_d (N)``,
    ``force fluctuation max (N)``; a name with no known unit as it is."""
    if name in _KEY_UNITS:
        return f"{name} ({_KEY_UNITS[name]})"
    if "." not in name:
        for suffix, unit in _METRIC_UNITS:
            if name.endswith(suffix) and len(name) > len(suffix):
                words = ["RMS" if w == "rms" else w for w in name[:-len(suffix)].split("_")]
                return f"{' '.join(words)} ({unit})"
    return name


def _setup_axes(ax, x, y, log_x, log_y, xs, ys):
    if log_x:
        ax.set_xscale("log")
    if log_y:
        ax.set_yscale("log")
    ex, ey = _edges(xs, log_x), _edges(ys, log_y)
    ax.set_xlim(ex[0], ex[-1])
    ax.set_ylim(ey[0], ey[-1])
    ax.set_xlabel(axis_label(x))
    ax.set_ylabel(axis_label(y))


def plot_metric_map(table, x: str, y: str, metric: str, *, ax=None, base=None,
                    kind: str = "line", grid: bool = True, title: str | None = None):
    """A metric over two varied keys (mean over any other varied key), the Jury limit in
    ``k_e`` drawn over it when one axis is the stiffness. Only completed sets are
    coloured: a set the supervisor stopped, one that failed, or one without a value (not
    settled) is a grey cell. ``grid=False`` (sampled sweeps): a scatter.

    Returns the figure (a new one unless ``ax`` is given)."""
    cols = as_columns(table)
    fig = None
    if ax is None:
        fig = Figure(figsize=(6.4, 4.8), layout="constrained")
        ax = fig.subplots()
    vals = np.asarray(cols[metric], dtype=float)
    if "status" in cols:  # a stopped or failed set's metric is of a run cut short
        vals = np.where(np.asarray(cols["status"]) == "completed", vals, np.nan)
    xs, ys = _axis_values(cols[x]), _axis_values(cols[y])
    log_x, log_y = _is_log(xs), _is_log(ys)
    if grid:
        xs, ys, g = _grid(cols, x, y, vals,
                          lambda v: np.nanmean(v) if np.isfinite(v).any() else np.nan)
        ax.set_facecolor("0.8")
        mesh = ax.pcolormesh(_edges(xs, log_x), _edges(ys, log_y), np.ma.masked_invalid(g),
                             cmap="viridis", shading="flat")
    else:
        ax.scatter(cols[x], cols[y], c="0.75", s=12, marker="x")
        ok = np.isfinite(vals)
        mesh = ax.scatter(np.asarray(cols[x], float)[ok], np.asarray(cols[y], float)[ok],
                          c=vals[ok], cmap="viridis", s=22)
    (fig or ax.figure).colorbar(mesh, ax=ax, label=axis_label(metric))
    _setup_axes(ax, x, y, log_x, log_y, xs, ys)
    if _draw_limit(ax, base, kind, x, y, xs, ys, log_x, log_y):
        ax.legend(loc="best", fontsize=8)
    ax.set_title(title if title is not None else
                 f"{axis_label(metric)} (grey: stopped, failed or none)")
    return fig if fig is not None else ax.figure


def plot_failure_map(table, x: str, y: str | None = None, *, ax=None, base=None,
                     kind: str = "line", grid: bool = True, title: str | None = None):
    """Each set's outcome (:data:`~drake_grind.sweep.table.OUTCOMES`: settled, not settled,
    contact lost, stopped by reason, unstable, failed) over one or two varied keys (the
    worst over any other varied key), with the Jury limit in ``k_e`` when one axis is the
    stiffness."""
    cols = as_columns(table)
    fig = None
    if ax is None:
        fig = Figure(figsize=(8.0, 4.8 if y is not None else 2.4), layout="constrained")
        ax = fig.subplots()
    code = np.array([OUTCOMES.index(o) if o in OUTCOMES else len(OUTCOMES) - 1
                     for o in cols["outcome"]], dtype=float)
    cmap = ListedColormap([OUTCOME_COLOURS[o] for o in OUTCOMES])
    norm = BoundaryNorm(np.arange(len(OUTCOMES) + 1) - 0.5, cmap.N)
    if y is None:
        xs = _axis_values(cols[x])
        log_x = _is_log(xs)
        xi = np.searchsorted(xs, np.asarray(cols[x], dtype=float))
        worst = np.array([code[xi == i].max() for i in range(xs.size)])
        ax.pcolormesh(_edges(xs, log_x), [0, 1], worst[None, :], cmap=cmap, norm=norm)
        if log_x:
            ax.set_xscale("log")
        ax.set_yticks([])
        ax.set_xlabel(axis_label(x))
    else:
        xs, ys = _axis_values(cols[x]), _axis_values(cols[y])
        log_x, log_y = _is_log(xs), _is_log(ys)
        if grid:
            xs, ys, g = _grid(cols, x, y, code, np.max)
            ax.pcolormesh(_edges(xs, log_x), _edges(ys, log_y), np.ma.masked_invalid(g),
                          cmap=cmap, norm=norm, shading="flat")
        else:
            ax.scatter(cols[x], cols[y], c=code, cmap=cmap, norm=norm, s=22)
        _setup_axes(ax, x, y, log_x, log_y, xs, ys)
        _draw_limit(ax, base, kind, x, y, xs, ys, log_x, log_y)
    present = [o for o in OUTCOMES if (np.asarray(cols["outcome"]) == o).any()]
    handles = [Patch(color=OUTCOME_COLOURS[o], label=f"{o} ({int(np.sum(cols['outcome'] == o))})")
               for o in present]
    handles += list(ax.get_legend_handles_labels()[0])
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0,
              fontsize=8)  # beside the map, never over a set
    n = len(cols["outcome"])
    ax.set_title(title if title is not None else f"outcome of each set ({n} sets)")
    return fig if fig is not None else ax.figure


def _plot_axes(plan, cols) -> tuple[str, str | None]:
    """The two (or one) varied numeric keys with more than one value."""
    keys = [k for k in plan.keys if _numeric(cols[k]) and _axis_values(cols[k]).size > 1]
    if not keys:
        keys = [k for k in plan.keys if _numeric(cols[k])]
    if not keys:
        return None, None
    return keys[0], (keys[1] if len(keys) > 1 else None)


def plot_sweep_heatmaps(table, plan, metrics: list[str] | None = None) -> Figure | None:
    """One panel per metric over the sweep's first two varied keys (a curve against the
    key for a one-key sweep)."""
    cols = as_columns(table)
    x, y = _plot_axes(plan, cols)
    metrics = [m for m in (metrics or default_metrics(plan.kind, cols)) if m in cols]
    if x is None or not metrics:
        return None
    n = len(metrics)
    ncol = min(n, 2)
    nrow = math.ceil(n / ncol)
    fig = Figure(figsize=(6.2 * ncol, 4.6 * nrow), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrow, ncol)).ravel()
    grid = plan.spec.samples is None
    for ax, m in zip(axes, metrics, strict=False):
        if y is None:
            xv = np.asarray(cols[x], dtype=float)
            order = np.argsort(xv)
            yv = np.asarray(cols[m], dtype=float)
            if "status" in cols:
                yv = np.where(np.asarray(cols["status"]) == "completed", yv, np.nan)
            ax.plot(xv[order], yv[order], "o-")
            ax.set_xlabel(axis_label(x))
            ax.set_ylabel(axis_label(m))
            if _is_log(_axis_values(xv)):
                ax.set_xscale("log")
            ax.grid(True, alpha=0.3)
        else:
            plot_metric_map(cols, x, y, m, ax=ax, base=plan.base, kind=plan.kind, grid=grid)
    for ax in axes[n:]:
        ax.set_visible(False)
    others = [k for k in plan.keys if k not in (x, y)]
    fig.suptitle(f"{plan.spec.scenario}: {plan.size} sets, {plan.engine} engine" +
                 (f" (mean over {', '.join(others)})" if others else ""))
    return fig


def write_sweep_plots(rows, plan, out, *, metrics=None) -> list[Path]:
    """``heatmap.png`` and ``failure_map.png`` into ``out``; returns the files."""
    out = Path(out)
    cols = as_columns(rows)
    written = []
    unknown = [m for m in (metrics or []) if m not in cols]
    if unknown:
        logging.getLogger("drake_grind").warning(
            "drake-grind: warning: --metric %s: not a metric of this sweep's rows (see the "
            "table's columns)", ", ".join(unknown))
    fig = plot_sweep_heatmaps(cols, plan, metrics)
    if fig is not None:
        fig.savefig(out / "heatmap.png", dpi=110)
        written.append(out / "heatmap.png")
    x, y = _plot_axes(plan, cols)
    if x is not None:
        fig = plot_failure_map(cols, x, y, base=plan.base, kind=plan.kind,
                               grid=plan.spec.samples is None)
        fig.savefig(out / "failure_map.png", dpi=110)
        written.append(out / "failure_map.png")
    return written
