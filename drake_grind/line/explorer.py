"""Explore the 1-D loop by hand: sliders over the paper's Fig. 14 / Fig. 15 (notebook 02).

:func:`explore_line` is the explorer's callback: the impedance ``m_d``, ``b_d``, ``k_d``,
the adaptation gains ``r1``, ``r2``, the environment's stiffness ``k_e`` and the size of
the step in, the response, its metrics (settling times, impact peak) and the poles of the
loop linearised just before the step out. It runs the plain-Python reference of the loop
(:mod:`drake_grind.line.reference`, about 10 ms for the paper's 5 s) and linearises the
same law in plain Python (:func:`~drake_grind.line.reference.linearise_reference`), so
that a slider move costs no Drake diagram. The reference is the paper's loop: the safety
supervisor is not in it, and where the response passes one of its limits the view says
so; ``supervisor=True`` runs the batched engine instead (:mod:`drake_grind.line.batch`,
the supervised Drake loop sample for sample, about 0.5 s).

:func:`plot_explorer_view` draws a view; :class:`LineExplorer` holds the sliders
(ipywidgets, imported only when the widget is built) and redraws on every change, or,
without a live kernel, shows the same figure at a few settings as static figures.

Units: SI in every argument and result; the sliders show mm and % where named so.
"""

from __future__ import annotations

import copy
import dataclasses as dc
import functools
import math
import time

import numpy as np
from matplotlib.figure import Figure

from drake_grind.config import LineScenario
from drake_grind.line.batch import LineBatch, simulate_line_batch
from drake_grind.line.reference import (
    linearise_reference,
    reference_state,
    simulate_line_reference,
)
from drake_grind.metrics import line_metrics
from drake_grind.scenario_keys import get_value, set_value
from drake_grind.scenarios import load_scenario

__all__ = ["EXPLORER_FIGURES", "EXPLORER_PARAMETERS", "STATIC_SETTINGS", "ExplorerView",
           "explorer_scenario", "explore_line", "plot_explorer_view", "LineExplorer",
           "in_live_kernel"]

#: The two responses: figure -> (shipped scenario, what steps at 2.5 s).
EXPLORER_FIGURES = {
    "fig14": ("position-step", "Fig. 14: the surface steps"),
    "fig15": ("stiffness-step", "Fig. 15: the stiffness steps"),
}


@dc.dataclass(frozen=True)
class ExplorerParameter:
    """One slider: the scenario key it sets, its unit, and how the slider shows it."""

    key: str | None  # dotted scenario key (None: the step, set by explorer_scenario)
    label: str  # slider label, with the unit it shows
    scale: float  # shown value = scale * SI value
    minimum: float  # shown units
    maximum: float  # shown units
    log: bool = False  # a logarithmic slider
    figure: str | None = None  # only for this figure


#: The explorer's parameters, in slider order. ``x_e_step`` is the change of the surface
#: position at the step (m, negative: towards the tool; the paper's -1 mm), used by
#: Fig. 14; ``k_e_step`` the relative change of the stiffness (the paper's 15000 ->
#: 10000 N/m is -1/3), used by Fig. 15.
EXPLORER_PARAMETERS = {
    "m_d": ExplorerParameter("controller.impedance.m_d", "m_d [kg]", 1.0, 0.3, 30.0, True),
    "b_d": ExplorerParameter("controller.impedance.b_d", "b_d [N s/m]", 1.0, 50.0, 5000.0,
                             True),
    "k_d": ExplorerParameter("controller.impedance.k_d", "k_d [N/m]", 1.0, 2e3, 2e5, True),
    "r1": ExplorerParameter("controller.adaptation.r1", "r1", 1.0, 0.1, 1e5, True),
    "r2": ExplorerParameter("controller.adaptation.r2", "r2 [1/s]", 1.0, 1.0, 1e3, True),
    "k_e": ExplorerParameter("environment.k_e", "k_e [N/m]", 1.0, 2e3, 2e5, True),
    "x_e_step": ExplorerParameter(None, "surface step [mm]", 1e3, -3.0, 1.0, False, "fig14"),
    "k_e_step": ExplorerParameter(None, "k_e step [%]", 100.0, -80.0, 100.0, False, "fig15"),
}

#: What the static figures show when no kernel is live: label -> changes from Table 1.
STATIC_SETTINGS = {
    "Table 1, Fig. 14": {"figure": "fig14"},
    "Table 1, Fig. 15": {"figure": "fig15"},
    "r2 = 56 1/s (the fastest of notebook 09's sweep)": {"figure": "fig14", "r2": 56.0},
    "b_d = 250 N s/m (half of Table 1)": {"figure": "fig14", "b_d": 250.0},
}


@functools.cache
def _base(figure: str) -> LineScenario:
    """The shipped scenario of ``figure`` (shared: copy it before changing it)."""
    if figure not in EXPLORER_FIGURES:
        raise ValueError(f"figure must be one of {sorted(EXPLORER_FIGURES)}, got {figure!r}")
    return load_scenario(EXPLORER_FIGURES[figure][0])


def table1_values(figure: str = "fig14") -> dict[str, float]:
    """The explorer's parameters as shipped (the paper's Table 1 and its steps), SI."""
    base = _base(figure)
    values = {n: float(get_value(base, p.key)) for n, p in EXPLORER_PARAMETERS.items()
              if p.key is not None}
    x_base = _base("fig14").environment
    k_base = _base("fig15").environment
    values["x_e_step"] = float(x_base.x_e_steps[0].value - x_base.x_e)
    values["k_e_step"] = float(k_base.k_e_steps[0].value / k_base.k_e - 1.0)
    return values


def _check_names(values: dict) -> None:
    unknown = sorted(set(values) - set(EXPLORER_PARAMETERS))
    if unknown:
        raise TypeError(f"unknown explorer parameter(s) {unknown}; the parameters are "
                        f"{list(EXPLORER_PARAMETERS)}")


def explorer_scenario(figure: str = "fig14", **values) -> LineScenario:
    """The shipped Fig. 14 or Fig. 15 scenario with the explorer's ``values`` (SI).

    Parameters
    ----------
    figure : {"fig14", "fig15"}
        ``position-step`` (the surface steps at 2.5 s) or ``stiffness-step`` (``k_e`` steps).
    **values
        Any of :data:`EXPLORER_PARAMETERS`: ``m_d`` (kg), ``b_d`` (N s/m), ``k_d`` (N/m),
        ``r1``, ``r2`` (1/s), ``k_e`` (N/m, before the step), ``x_e_step`` (m, the surface's
        change at the step; Fig. 14), ``k_e_step`` (relative change of ``k_e`` at the step;
        Fig. 15). Missing ones keep the shipped value.

    Returns
    -------
    LineScenario
        Validated (a value out of range raises ValueError naming the key).
    """
    _check_names(values)
    s = copy.deepcopy(_base(figure))
    for name, v in values.items():
        key = EXPLORER_PARAMETERS[name].key
        if key is not None:
            set_value(s, key, float(v))
    env = s.environment
    if figure == "fig14":
        if "x_e_step" in values:
            env.x_e_steps[0].value = env.x_e + float(values["x_e_step"])
    elif "k_e_step" in values or "k_e" in values:
        rel = values.get("k_e_step", table1_values()["k_e_step"])
        env.k_e_steps[0].value = env.k_e * (1.0 + float(rel))
    s.validate()
    return s


@dc.dataclass
class ExplorerView:
    """What one call of :func:`explore_line` computed.

    Attributes
    ----------
    figure : str
        ``fig14`` or ``fig15``.
    values : dict
        Every explorer parameter used, SI.
    scenario : LineScenario
        The scenario that was run (``simulate_line(view.scenario)`` runs it in Drake).
    signals : dict of str to ndarray
        ``t`` (s), ``force`` (N), ``position``, ``reference``, ``x_e_hat``, ``x_e`` (m),
        ``k_e_hat``, ``k_e`` (N/m), one value per controller period.
    metrics : dict
        :func:`drake_grind.metrics.line_metrics` of the run (``settling_time_contact_s``,
        ``settling_time_step_s``, ``impact_peak_N``, ...); with the supervisor, the batch
        engine's (``status`` too).
    poles : ndarray of complex or None
        Eigenvalues of the loop linearised at ``t_lin``, by decreasing magnitude (None if
        the run ended before it).
    t_lin : float
        When the loop was linearised, s (one period before the step, as
        :func:`drake_grind.analysis.linear.linearize_line_loop` does).
    engine : str
        ``reference`` (the plain-Python loop, no supervisor) or ``batch`` (the supervised
        loop).
    notes : list of str
        What the reader should know: a supervisor limit passed, no equilibrium at ``t_lin``.
    wall_time_s : float
        Time the run and the linearisation took, s.
    """

    figure: str
    values: dict
    scenario: LineScenario
    signals: dict
    metrics: dict
    poles: np.ndarray | None
    t_lin: float
    engine: str
    notes: list
    wall_time_s: float


def _t_lin(scenario: LineScenario) -> float:
    T = scenario.controller.period
    steps = scenario.environment.step_times()
    t_end = min(steps) if steps else scenario.duration
    return float(T * np.floor((t_end - T) / T + 1e-9))


def _limit_notes(scenario: LineScenario, sig: dict) -> list[str]:
    """Where the unsupervised response first passes something the supervisor acts on (its
    force limit, spike filter, contact-loss watch and command checks), as notes: from
    there on ``simulate_line`` (which has the supervisor) differs from the reference."""
    sf = scenario.safety
    if not sf.enabled:
        return []
    t, f, c, x = sig["t"], sig["force"], sig["command"], sig["position"]
    T = scenario.controller.period
    found = []

    def first(mask, what):
        idx = np.flatnonzero(mask)
        if idx.size:
            found.append((float(t[idx[0]]), what))

    first(f > sf.force_limit, f"the force passes the supervisor's {sf.force_limit:g} N "
          f"limit ({f.max():.1f} N): the supervisor stops the run")
    first(np.r_[False, np.abs(np.diff(f)) > sf.spike_step],
          f"the force jumps by more than {sf.spike_step:g} N in one period: the supervisor "
          "takes it for a spike")
    first(np.r_[False, np.abs(np.diff(c)) > sf.max_command_step],
          f"the command steps by more than {1e3 * sf.max_command_step:g} mm in one period: "
          "the supervisor stops the run")
    first(np.abs(c - x) > sf.max_command_offset,
          f"the command is more than {1e3 * sf.max_command_offset:g} mm from the tool: the "
          "supervisor stops the run")
    touched = np.flatnonzero(f > scenario.approach.contact_force)
    if touched.size:
        low = np.r_[np.zeros(touched[0], bool), f[touched[0]:] < sf.contact_loss_force]
        n = max(1, int(round(sf.contact_loss_time / T)))
        runs = np.convolve(low.astype(int), np.ones(n, int), "full")[:low.size] >= n
        first(runs, "the force stays below the contact-loss level: the supervisor "
              "re-approaches")
    return [f"at t = {when:.3f} s {what} (tick the supervisor to see what it does)"
            for when, what in sorted(found)[:1]]


def explore_line(figure: str = "fig14", *, supervisor: bool = False,
                 **values) -> ExplorerView:
    """The explorer's callback: run the loop with ``values`` and linearise it before the step.

    Parameters
    ----------
    figure : {"fig14", "fig15"}
        Which response (see :func:`explorer_scenario`).
    supervisor : bool
        False: the plain-Python reference (the paper's loop, ~10 ms); True: the batched
        engine, the shipped scenario's safety supervisor included (~0.5 s).
    **values
        Explorer parameters (SI), see :data:`EXPLORER_PARAMETERS`.

    Returns
    -------
    ExplorerView
        Its signals and metrics equal ``simulate_line(view.scenario)``'s wherever the
        supervisor does not act (the reference), or always (``supervisor=True``).

    Examples
    --------
    >>> view = explore_line("fig14", b_d=800.0)
    >>> round(view.metrics["settling_time_step_s"], 3), view.engine
    (0.206, 'reference')
    >>> round(float(abs(view.poles[0])), 6)
    1.0
    """
    t0 = time.perf_counter()
    scenario = explorer_scenario(figure, **values)
    used = {**table1_values(figure), **{k: float(v) for k, v in values.items()}}
    cfg = scenario.controller
    notes = []
    if supervisor:
        res = simulate_line_batch(LineBatch(scenario, {}), traces=True)
        sig = res.trace(0)
        metrics = res.metrics(0)
        engine = "batch"
        if metrics["status"] != "completed":
            notes.append(f"{metrics['status']} (at t = {metrics['t_end_s']:.3f} s)")
    else:
        sig = simulate_line_reference(scenario)
        metrics = line_metrics(sig["t"], sig["force"], sig["k_e_hat"], sig["x_e_hat"],
                               f_d=cfg.f_d, band=scenario.settle_band,
                               step_times=scenario.environment.step_times())
        engine = "reference"
        notes += _limit_notes(scenario, sig)
    sig = {k: np.asarray(sig[k]) for k in ("t", "force", "position", "command", "reference",
                                            "k_e_hat", "x_e_hat", "k_e", "x_e")}
    t_lin = _t_lin(scenario)
    k = int(round(t_lin / cfg.period))
    poles = None
    if k + 1 < sig["t"].size and np.isclose(sig["t"][k], t_lin):
        state = reference_state(sig, k)
        A = linearise_reference(scenario, state, t=t_lin)[0]
        poles = np.linalg.eigvals(A)
        poles = poles[np.argsort(-np.abs(poles))]
        drift = np.abs(reference_state(sig, k + 1) - state).max()
        if drift > 1e-6:
            notes.append(f"not at rest at t = {t_lin:.3f} s (the state still moves by "
                         f"{drift:.2g} a period): the poles are those of the update there")
    else:
        notes.append(f"the run ended before t = {t_lin:.3f} s: no linearisation")
    return ExplorerView(figure=figure, values=used, scenario=scenario, signals=sig,
                        metrics=metrics, poles=poles, t_lin=t_lin, engine=engine,
                        notes=notes, wall_time_s=time.perf_counter() - t0)


def _fmt_s(v) -> str:
    return "did not settle" if v is None or (isinstance(v, float) and math.isnan(v)) \
        else f"{v:.3f} s"


def plot_explorer_view(view: ExplorerView, *, reference: ExplorerView | None = None,
                       title: str | None = None) -> Figure:
    """The response (force, position, stiffness: the paper's Fig. 14/15), the poles and
    the metrics of one view; ``reference`` (e.g. Table 1) is drawn in grey beneath.

    Every trace carries its signal's name as its ``gid`` (``force``, ``position``,
    ``x_e``, ``x_e_hat``, ``reference``, ``k_e_hat``, ``k_e``; ``poles``), in the
    signal's plotted unit (N, mm, N/m), so a test can read back what was drawn.
    """
    s, sig = view.scenario, view.signals
    f_d = s.controller.f_d
    # A fixed layout: constrained layout would double the time a redraw takes.
    fig = Figure(figsize=(12, 7.2))
    gs = fig.add_gridspec(3, 2, width_ratios=(2.1, 1.0), left=0.07, right=0.98, bottom=0.07,
                          top=0.91, wspace=0.18, hspace=0.28)
    ax_f = fig.add_subplot(gs[0, 0])
    ax_x = fig.add_subplot(gs[1, 0], sharex=ax_f)
    ax_k = fig.add_subplot(gs[2, 0], sharex=ax_f)
    right = gs[:, 1].subgridspec(3, 1, height_ratios=(1.0, 1.0, 0.9), hspace=0.32)
    ax_z = fig.add_subplot(right[0])
    ax_zoom = fig.add_subplot(right[1])
    ax_t = fig.add_subplot(right[2])
    t = sig["t"]
    if reference is not None:
        r = reference.signals
        ax_f.plot(r["t"], r["force"], color="0.75", lw=1, label="Table 1")
        ax_x.plot(r["t"], 1e3 * r["position"], color="0.75", lw=1)
        ax_k.plot(r["t"], r["k_e_hat"], color="0.75", lw=1)
    ax_f.plot(t, sig["force"], color="C0", gid="force", label="contact force f")
    ax_f.axhline(f_d, color="k", ls="--", lw=1, label=f"F_d = {f_d:g} N")
    band = s.settle_band * abs(f_d)
    ax_f.axhspan(f_d - band, f_d + band, color="0.85", zorder=0,
                 label=f"±{100 * s.settle_band:g} % band")
    if s.safety.enabled:
        ax_f.axhline(s.safety.force_limit, color="C3", ls=":", lw=1,
                     label=f"supervisor's limit {s.safety.force_limit:g} N")
    ax_f.set_ylabel("force [N]")
    ax_f.set_ylim(bottom=min(0.0, float(np.nanmin(sig["force"]))) - 0.5,
                  top=max(1.5 * f_d, min(float(np.nanmax(sig["force"])) * 1.05,
                                         s.safety.force_limit * 2)))
    ax_f.legend(loc="upper right", fontsize=8)
    ax_x.plot(t, 1e3 * sig["position"], color="C0", gid="position", label="tool position x")
    ax_x.plot(t, 1e3 * sig["x_e"], "k--", lw=1, gid="x_e", label="surface x_e")
    ax_x.plot(t, 1e3 * sig["x_e_hat"], color="C1", gid="x_e_hat", label="estimate x̂_e")
    ax_x.plot(t, 1e3 * sig["reference"], ":", color="C2", gid="reference",
              label="reference x̂_d")
    ax_x.set_ylabel("position along normal [mm]")
    ax_x.legend(loc="lower right", fontsize=8)
    ax_k.plot(t, sig["k_e_hat"], color="C1", gid="k_e_hat", label="estimate k̂_e")
    ax_k.plot(t, sig["k_e"], "k--", lw=1, gid="k_e", label="true k_e")
    ax_k.set_ylabel("stiffness [N/m]")
    ax_k.set_xlabel("time [s]")
    ax_k.legend(loc="center right", fontsize=8)
    for a in (ax_f, ax_x, ax_k):
        a.grid(True, alpha=0.3)

    # The z-plane: the unit circle, Table 1's poles in grey, this view's in red; below, the
    # neighbourhood of z = 1, where the impedance and the estimator's poles sit.
    phi = np.linspace(0.0, 2 * np.pi, 721)
    for ax in (ax_z, ax_zoom):
        ax.plot(np.cos(phi), np.sin(phi), color="k", lw=0.8)
        if reference is not None and reference.poles is not None:
            ax.plot(reference.poles.real, reference.poles.imag, "x", color="0.6", ms=9,
                    label="Table 1")
        if view.poles is not None:
            ax.plot(view.poles.real, view.poles.imag, "x", color="C3", ms=10, mew=2,
                    gid="poles" if ax is ax_z else "poles_zoom",
                    label=f"linearised at t = {view.t_lin:g} s")
        ax.grid(True, alpha=0.3)
    lim = 1.15
    if view.poles is not None:
        lim = max(lim, 1.05 * float(np.abs(view.poles).max()))
    ax_z.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal", ylabel="Im z",
             title="poles of the linearised loop")
    if ax_z.get_legend_handles_labels()[0]:
        ax_z.legend(loc="lower left", fontsize=7)
    near = (view.poles[np.abs(view.poles - 1.0) < 0.5] if view.poles is not None
            else np.array([1.0]))
    half = max(0.02, 1.2 * float(np.abs(near - 1.0).max()) if near.size else 0.1)
    tall = max(0.65 * half, 1.2 * float(np.abs(near.imag).max()) if near.size else 0.0)
    ax_zoom.set(xlim=(1.0 - half, 1.0 + 0.3 * half), ylim=(-tall, tall),
                xlabel="Re z", ylabel="Im z", title="near z = 1")
    m = view.metrics
    lines = [f"settling within ±{100 * s.settle_band:g} % of F_d:",
             f"   after contact   {_fmt_s(m.get('settling_time_contact_s'))}",
             f"   after the step  {_fmt_s(m.get('settling_time_step_s'))}   (paper: 0.5 s)",
             f"impact peak {m.get('impact_peak_N') or 0.0:.2f} N"
             f" (paper: about 15 N)"]
    if view.poles is not None:
        a = np.abs(view.poles)
        inside = [p for p, r in zip(view.poles, a, strict=True) if r < 1 - 1e-9]
        slow = max(inside, key=abs) if inside else None
        lines.append(f"largest |z| {a.max():.6f}" + (
            "" if slow is None else f"; slowest decaying {abs(slow):.4f}"
            f" (time constant {-s.controller.period / math.log(abs(slow)):.3f} s)"
            if abs(slow) > 0 else ""))
    engine = ("plain-Python reference (no supervisor)" if view.engine == "reference"
              else "batched engine, supervisor in the loop")
    lines.append(f"{engine}: {1e3 * view.wall_time_s:.0f} ms")
    lines += [f"note: {n}" for n in view.notes]
    ax_t.axis("off")
    ax_t.text(0.0, 1.0, "\n".join(_wrap(line) for line in lines), va="top", ha="left",
              family="monospace", fontsize=8, transform=ax_t.transAxes)
    name = EXPLORER_FIGURES[view.figure][1]
    shown = ", ".join(f"{n} = {_shown(n, v)}" for n, v in view.values.items()
                      if EXPLORER_PARAMETERS[n].figure in (None, view.figure))
    fig.suptitle(title or f"{name}: {shown}", fontsize=10)
    return fig


def _wrap(line: str, width: int = 50) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(line, width, subsequent_indent="   ")) or line


def _shown(name: str, value: float) -> str:
    p = EXPLORER_PARAMETERS[name]
    unit = p.label.split("[")[-1].rstrip("]") if "[" in p.label else ""
    v = p.scale * value
    return (f"{v:.0f}" if abs(v) >= 1000 else f"{v:.3g}") + (f" {unit}" if unit else "")


def in_live_kernel() -> bool:
    """True inside a Jupyter kernel (an IPython ``ZMQInteractiveShell``) with ipywidgets
    importable, i.e. where sliders can work (manipulation's ``running_as_notebook``)."""
    try:
        import ipywidgets  # noqa: F401
        from IPython import get_ipython
    except ImportError:
        return False
    ip = get_ipython()
    return ip is not None and hasattr(ip, "kernel")


class LineExplorer:
    """The explorer's sliders and figure (notebook 02).

    ``update(**changes)`` is the widget's callback: it applies the changes to the current
    values, runs :func:`explore_line`, draws :func:`plot_explorer_view` (Table 1 in grey
    beneath) and keeps both (``view``, ``fig``). ``widget()`` builds the ipywidgets box
    (sliders in the units they name, log sliders for the gains and stiffnesses, the
    figure and the supervisor switch); ``show()`` displays it in a live kernel and the
    static figures of :data:`STATIC_SETTINGS` otherwise.

    Examples
    --------
    >>> ex = LineExplorer()
    >>> view = ex.update(r2=56.0)
    >>> round(view.metrics["settling_time_step_s"], 3)
    0.064
    """

    def __init__(self, figure: str = "fig14"):
        _base(figure)
        self.figure = figure
        self.supervisor = False
        self.values = table1_values(figure)
        self.view: ExplorerView | None = None
        self.fig: Figure | None = None
        self._table1 = {f: explore_line(f) for f in EXPLORER_FIGURES}
        self._widgets = None

    def update(self, *, figure: str | None = None, supervisor: bool | None = None,
               **changes) -> ExplorerView:
        """Apply ``changes`` (SI, see :data:`EXPLORER_PARAMETERS`), rerun and redraw."""
        _check_names(changes)
        if figure is not None:
            _base(figure)
            self.figure = figure
        if supervisor is not None:
            self.supervisor = bool(supervisor)
        self.values.update({k: float(v) for k, v in changes.items()})
        used = {n: v for n, v in self.values.items()
                if EXPLORER_PARAMETERS[n].figure in (None, self.figure)}
        self.view = explore_line(self.figure, supervisor=self.supervisor, **used)
        self.fig = plot_explorer_view(self.view, reference=self._table1[self.figure])
        return self.view

    def static_figures(self) -> dict[str, Figure]:
        """:data:`STATIC_SETTINGS` drawn, label -> figure (what shows without a kernel)."""
        out = {}
        for label, change in STATIC_SETTINGS.items():
            change = dict(change)
            figure = change.pop("figure", "fig14")
            view = explore_line(figure, **change)
            out[label] = plot_explorer_view(view, reference=self._table1[figure],
                                            title=f"{EXPLORER_FIGURES[figure][1]}: {label}")
        return out

    def widget(self):
        """The sliders, the figure switch and the output, as one ipywidgets ``VBox``."""
        import ipywidgets as w
        from IPython.display import display

        sliders = {}
        for name, p in EXPLORER_PARAMETERS.items():
            shown = p.scale * self.values[name]
            common = dict(description=p.label, continuous_update=False,
                          style={"description_width": "120px"},
                          layout=w.Layout(width="420px"))
            if p.log:
                sliders[name] = w.FloatLogSlider(
                    value=shown, base=10, min=math.log10(p.minimum),
                    max=math.log10(p.maximum), step=0.01, readout_format=".3g", **common)
            else:
                sliders[name] = w.FloatSlider(value=shown, min=p.minimum, max=p.maximum,
                                              step=(p.maximum - p.minimum) / 200,
                                              readout_format=".3g", **common)
        figure = w.ToggleButtons(options=[(v[1], k) for k, v in EXPLORER_FIGURES.items()],
                                 value=self.figure)
        supervisor = w.Checkbox(value=self.supervisor,
                                description="safety supervisor (batched engine, ~0.5 s)")
        reset = w.Button(description="Table 1")
        out = w.Output()

        def visible():
            for name, p in EXPLORER_PARAMETERS.items():
                show = p.figure in (None, figure.value)
                sliders[name].layout.display = None if show else "none"

        busy = [False]  # set while the reset moves every slider: one redraw, not eight

        def redraw(_change=None):
            if busy[0]:
                return
            visible()
            changes = {n: sl.value / EXPLORER_PARAMETERS[n].scale for n, sl in sliders.items()}
            try:
                self.update(figure=figure.value, supervisor=supervisor.value, **changes)
            except ValueError as e:  # a combination the scenario refuses
                with out:
                    out.clear_output(wait=True)
                    print(e)
                return
            with out:
                out.clear_output(wait=True)
                display(self.fig)

        def to_table1(_button):
            table1 = table1_values(figure.value)
            busy[0] = True
            try:
                for n, sl in sliders.items():
                    sl.value = EXPLORER_PARAMETERS[n].scale * table1[n]
            finally:
                busy[0] = False
            redraw()

        for sl in sliders.values():
            sl.observe(redraw, names="value")
        figure.observe(redraw, names="value")
        supervisor.observe(redraw, names="value")
        reset.on_click(to_table1)
        redraw()
        box = w.VBox([w.HBox([figure, reset, supervisor]),
                      w.HBox([w.VBox(list(sliders.values())[:4]),
                              w.VBox(list(sliders.values())[4:])]), out])
        self._widgets = {"sliders": sliders, "figure": figure, "supervisor": supervisor,
                         "reset": reset, "output": out, "box": box}
        return box

    @property
    def controls(self) -> dict:
        """The widgets of the last :meth:`widget` (``sliders`` by parameter name, ...)."""
        if self._widgets is None:
            raise RuntimeError("build the widget first: LineExplorer.widget()")
        return self._widgets

    def show(self, interactive: bool | None = None) -> None:
        """Display the sliders (a live kernel) or the static figures (anything else).

        ``interactive`` None decides by :func:`in_live_kernel`; True without ipywidgets
        says how to install it and shows the static figures.
        """
        from IPython.display import display

        if interactive is None:
            interactive = in_live_kernel()
        if interactive:
            try:
                display(self.widget())
                return
            except ImportError:
                print("ipywidgets is not installed (pip install -e \".[notebooks]\"): "
                      "static figures instead")
        for fig in self.static_figures().values():
            display(fig)
