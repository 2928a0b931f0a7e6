"""Plots in the style of the paper's Fig. 14 / 15 (SI inside, mm at the axes)."""

from __future__ import annotations

from matplotlib.figure import Figure

__all__ = ["plot_line_result", "plot_line_comparison"]


def plot_line_result(result, *, title: str | None = None) -> Figure:
    """Force with F_d; position with x_e and x^_e; k^_e with k_e.

    Parameters
    ----------
    result : drake_grind.simulation.LineResult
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
