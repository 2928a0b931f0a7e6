"""The notebook explorer's callback: what it draws is what ``simulate_line`` computes.

Tolerances: the explorer runs the plain-Python reference, which repeats the Drake
diagram's floating-point operations in the same order (equal to the last bit measured,
tests/line/test_reference.py), or the batched engine (likewise, tests/line/test_batch.py).
What is drawn is that signal in the plotted unit (mm: the same ``1e3 *`` on both sides),
so 1e-9 N, 1e-9 mm and 1e-9 N/m leave room only for a libm difference: any change of
parameter mapping or of the law moves a trace by orders of magnitude more (the changed
values below move the force by more than 0.1 N from Table 1's).
"""

import numpy as np
import pytest

from drake_grind.line.explorer import (
    EXPLORER_PARAMETERS,
    LineExplorer,
    explore_line,
    explorer_scenario,
    plot_explorer_view,
    table1_values,
)
from drake_grind.line.simulation import simulate_line

ATOL_N = 1e-9  # N
ATOL_MM = 1e-9  # mm (the plotted unit)
ATOL_N_PER_M = 1e-9  # N/m

#: Every slider moved away from Table 1 (SI), and still a loop that settles.
CHANGED = {"m_d": 2.0, "b_d": 700.0, "k_d": 25000.0, "r1": 15.0, "r2": 35.0,
           "k_e": 12000.0, "x_e_step": -0.8e-3}


def _traces(fig) -> dict:
    """gid -> (x, y) of every line drawn in the figure."""
    out = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            if line.get_gid():
                out[line.get_gid()] = (np.asarray(line.get_xdata()),
                                       np.asarray(line.get_ydata()))
    return out


def _assert_drawn_equals_drake(fig, run):
    drawn = _traces(fig)
    for gid, y_drake, atol in (("force", run.force, ATOL_N),
                               ("position", 1e3 * run.position, ATOL_MM),
                               ("x_e", 1e3 * run.x_e, ATOL_MM),
                               ("x_e_hat", 1e3 * run.x_e_hat, ATOL_MM),
                               ("reference", 1e3 * run.reference, ATOL_MM),
                               ("k_e_hat", run.k_e_hat, ATOL_N_PER_M),
                               ("k_e", run.k_e, ATOL_N_PER_M)):
        x, y = drawn[gid]
        np.testing.assert_array_equal(x, run.t, err_msg=gid)
        np.testing.assert_allclose(y, y_drake, rtol=0, atol=atol, err_msg=gid)


def _assert_metrics_equal(view, run):
    for key in ("settling_time_contact_s", "settling_time_step_s", "impact_peak_N",
                "t_first_contact_s", "steady_state_error_N"):
        mine, theirs = view.metrics[key], run.metrics[key]
        assert (mine is None) == (theirs is None), key
        if mine is not None:
            np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-12, err_msg=key)


def _assert_poles_equal_drake(view):
    """Against the Drake linearisation (AutoDiffXd through the diagram at the same time):
    both exact derivatives, so the eigenvalues agree to rounding (1e-9 is loose; the
    closest two poles are 0.05 apart)."""
    from drake_grind.analysis.linear import linearize_line_loop, loop_poles

    lin = linearize_line_loop(view.scenario)
    assert lin.t_lin == view.t_lin
    theirs = loop_poles(lin)
    np.testing.assert_allclose(np.sort_complex(view.poles), np.sort_complex(theirs),
                               rtol=0, atol=1e-9)


def test_callback_draws_what_simulate_line_computes():
    view = explore_line("fig14", **CHANGED)
    s = view.scenario
    assert (s.controller.impedance.m_d, s.controller.impedance.b_d,
            s.controller.impedance.k_d) == (2.0, 700.0, 25000.0)
    assert (s.controller.adaptation.r1, s.controller.adaptation.r2) == (15.0, 35.0)
    assert s.environment.k_e == 12000.0
    np.testing.assert_allclose(s.environment.x_e_steps[0].value, s.environment.x_e - 0.8e-3,
                               rtol=0, atol=1e-15)
    fig = plot_explorer_view(view, reference=explore_line("fig14"))
    run = simulate_line(s)
    assert run.metrics["status"] == "completed" and not view.notes
    _assert_drawn_equals_drake(fig, run)
    _assert_metrics_equal(view, run)
    _assert_poles_equal_drake(view)
    drawn_poles = _traces(fig)["poles"]
    np.testing.assert_array_equal(drawn_poles[0] + 1j * drawn_poles[1], view.poles)
    table1 = explore_line("fig14")
    assert np.abs(view.signals["force"] - table1.signals["force"]).max() > 0.1


def test_widget_slider_runs_the_callback():
    """A slider moved in the widget reruns the loop with that value, and the figure it
    shows is simulate_line's response (the stiffness step, Fig. 15)."""
    pytest.importorskip("ipywidgets")
    ex = LineExplorer()
    ex.widget()
    controls = ex.controls
    controls["figure"].value = "fig15"
    controls["sliders"]["r2"].value = 40.0  # shown 1/s = SI
    controls["sliders"]["k_e_step"].value = -50.0  # shown %
    view = ex.view
    assert view.figure == "fig15"
    assert view.values["r2"] == 40.0 and view.values["k_e_step"] == -0.5
    s = view.scenario
    assert s.controller.adaptation.r2 == 40.0
    assert s.environment.k_e_steps[0].value == 0.5 * s.environment.k_e
    _assert_drawn_equals_drake(ex.fig, simulate_line(s))
    assert controls["sliders"]["x_e_step"].layout.display == "none"


def test_with_the_supervisor_the_batch_engine_stops_as_drake_does():
    view = explore_line("fig14", supervisor=True, b_d=250.0)
    run = simulate_line(view.scenario)
    assert view.engine == "batch"
    assert run.metrics["status"].startswith("stopped: force limit")
    assert view.metrics["status"] == run.metrics["status"]
    assert view.poles is None and any("stopped" in n for n in view.notes)
    _assert_drawn_equals_drake(plot_explorer_view(view), run)


def test_reference_says_where_the_supervisor_would_act():
    """Without the supervisor the reference runs on past its force limit, and says so;
    Drake with the supervisor does stop there."""
    view = explore_line("fig14", b_d=250.0)
    assert view.engine == "reference"
    assert len(view.notes) == 1 and "22 N limit" in view.notes[0]
    over = view.signals["t"][np.argmax(view.signals["force"] > 22.0)]
    assert f"t = {over:.3f} s" in view.notes[0]
    run = simulate_line(view.scenario)
    assert run.metrics["status"].startswith("stopped: force limit")


def test_parameters_map_to_their_keys_and_refuse_unknown_names():
    from drake_grind.scenario_keys import get_value

    values = table1_values()
    assert values == {"m_d": 3.0, "b_d": 500.0, "k_d": 20000.0, "r1": 10.0, "r2": 20.0,
                      "k_e": 15000.0, "x_e_step": pytest.approx(-1e-3, abs=1e-15),
                      "k_e_step": pytest.approx(-1 / 3, abs=1e-15)}
    for name, p in EXPLORER_PARAMETERS.items():
        if p.key is not None:
            assert get_value(explorer_scenario(**{name: 7.0}), p.key) == 7.0
    with pytest.raises(TypeError, match="unknown explorer parameter"):
        explore_line(b_e=3.0)
    with pytest.raises(ValueError, match="m_d"):
        explorer_scenario(m_d=-1.0)


def test_static_figures_without_a_kernel():
    ex = LineExplorer()
    figs = ex.static_figures()
    assert len(figs) == 4
    for fig in figs.values():
        assert {"force", "position", "k_e_hat", "poles"} <= set(_traces(fig))
