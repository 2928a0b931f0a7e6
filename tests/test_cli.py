"""The drake-grind command line: outputs written, keys present, errors on one line."""

import json

import numpy as np
import pytest

from drake_grind.cli import main

METRIC_KEYS = {
    "peak_force_N", "settling_time_contact_s", "settling_time_step_s", "steady_state_error_N",
    "k_e_hat_final_N_per_m", "x_e_hat_final_m", "contact_lost", "real_time_factor",
}


def test_simulate_writes_plot_signals_and_metrics(tmp_path, capsys):
    out = tmp_path / "ps"
    rc = main(["simulate", "position-step", "--out", str(out), "--set", "duration=3.0",
               "--format", "csv"])
    assert rc == 0
    for name in ("response.png", "signals.csv", "metrics.json", "scenario.yaml"):
        assert (out / name).is_file(), name
    m = json.loads((out / "metrics.json").read_text())
    assert METRIC_KEYS <= set(m)
    assert m["settling_time_step_s"] <= 0.5 and abs(m["steady_state_error_N"]) < 1e-3
    data = np.genfromtxt(out / "signals.csv", delimiter=",", names=True)
    assert data.size == 3001
    np.testing.assert_allclose(data["force_N"][-1], 5.0, atol=1e-3)
    assert "settling" in capsys.readouterr().out


def test_simulate_writes_npz_by_default_with_units_in_every_name(tmp_path):
    out = tmp_path / "ss"
    assert main(["simulate", "stiffness-step", "--out", str(out), "--set", "duration=0.5"]) == 0
    with np.load(out / "signals.npz") as z:
        assert z["t_s"].size == 501 and z["force_N"].shape == z["t_s"].shape
        assert {"k_e_hat_N_per_m", "x_e_hat_m", "command_m", "status_mode"} <= set(z.files)
    assert not (out / "signals.csv").exists()


def test_show_prints_every_key(capsys):
    assert main(["show", "stiffness-step", "--set", "controller.f_d=8"]) == 0
    text = capsys.readouterr().out
    for key in ("f_d: 8.0", "r1:", "contact_force_threshold:", "k_e_steps:", "model: ideal"):
        assert key in text


def test_paper_reports_requirement_table(tmp_path, capsys):
    assert main(["paper", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert text.count(" met") >= 2 and "NOT met" not in text
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [row["scenario"] for row in summary] == ["position-step", "stiffness-step"]
    assert all(row["requirement_met"] for row in summary)


SMALL_PATCH = ["--set", "workpiece.patch_mm=[800, 300, 60, 40]", "--set",
               "compensation.mode=model"]


def test_run_main_job_writes_its_outputs(tmp_path, capsys):
    assert main(["run", "--out", str(tmp_path), "--no-meshcat", *SMALL_PATCH]) == 0
    out = tmp_path / "blade-patch"
    for name in ("force.png", "removal.png", "residual_marks.png", "path.png", "signals.npz",
                 "metrics.json", "taught_points.csv", "scenario.yaml", "removal_map.npz"):
        assert (out / name).is_file(), name
    m = json.loads((out / "metrics.json").read_text())
    for key in ("force_fluctuation_max_N", "force_fluctuation_pct", "force_error_rms_N",
                "efficiency_cm2_per_s", "efficiency_20_passes_cm2_per_s",
                "residual_mark_height_um", "initial_mark_height_um", "removal_depth_mean_um",
                "removal_depth_std_um", "real_time_factor", "passes_completed"):
        assert m[key] is not None, key
    # The configured 50 um marks are what the map measures before grinding.
    np.testing.assert_allclose(m["initial_mark_height_um"], 50.0, rtol=1e-9)
    # 16 N held within a few newtons on the moving path; some material removed.
    assert abs(m["force_mean_N"] - 16.0) < 1.0 and m["force_fluctuation_max_N"] < 4.0
    assert m["removal_depth_mean_um"] > 0.0
    assert "max fluctuation" in capsys.readouterr().out


def test_experiment_table(tmp_path, capsys):
    assert main(["experiment", "--forces", "8", "--out", str(tmp_path), *SMALL_PATCH]) == 0
    rows = json.loads((tmp_path / "experiment.json").read_text())
    assert len(rows) == 1 and rows[0]["paper_fluctuation_max_N"] == 1.5
    # The adaptive law beats the fixed impedance on the same displaced part.
    assert rows[0]["adaptive_force_error_rms_N"] < rows[0]["fixed_force_error_rms_N"]
    # Beside the paper's 0.89 cm2/s for 20 passes: this path's measure for 20 passes, the
    # one pass's covered area over 20 pass times (a timed pass runs from rest to rest, its
    # reversal inside it): with one pass run, a twentieth of the pass's own efficiency.
    assert rows[0]["paper_efficiency_cm2_per_s"] == 0.89
    assert rows[0]["adaptive_passes_completed"] == 1
    np.testing.assert_allclose(rows[0]["adaptive_efficiency_20_passes_cm2_per_s"],
                               rows[0]["adaptive_efficiency_cm2_per_s"] / 20, rtol=1e-9)
    assert "paper efficiency" in capsys.readouterr().out


@pytest.mark.parametrize("argv, match", [
    (["simulate", "no-such"], "no scenario named 'no-such'"),
    (["simulate", "position-step", "--set", "controller.impedance.k_dd=1"],
     "unknown key 'controller.impedance.k_dd'"),
    (["simulate", "position-step", "--set", "controller.impedance.m_d=-3"],
     "controller.impedance.m_d must be > 0 kg"),
    (["show", "position-step", "--set", "environment.k_e=0"], "environment.k_e must be > 0"),
])
def test_errors_are_one_line(argv, match, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("drake-grind: error: ") and match in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_a_stop_writes_every_output_and_exits_3(tmp_path, capsys):
    out = tmp_path / "stop"
    rc = main(["simulate", "position-step", "--out", str(out), "--set", "duration=2.0",
               "--set", "faults=[{kind: stiffness_step, start: 1.0, duration: 0, factor: 10}]"])
    assert rc == 3
    for name in ("response.png", "signals.npz", "metrics.json", "scenario.yaml"):
        assert (out / name).is_file(), name
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"].startswith("stopped: force limit exceeded")
    assert m["safety_events"] >= 2 and m["completed"] is False
    # x10 in contact: the force jumps to 50 N at 1.0 s; the run ends after the retract
    assert 1.0 < m["t_end_s"] < 1.5
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "stopped: force limit" in err[0]


def test_faults_command_writes_the_table(tmp_path, capsys):
    out = tmp_path / "faults"
    rc = main(["faults", "position-step", "--classes", "small_spike", "stiffness_step",
               "--out", str(out)])
    assert rc == 0
    rows = json.loads((out / "faults.json").read_text())
    assert [(r["fault"], r["supervisor"]) for r in rows] == [
        ("small_spike", True), ("small_spike", False), ("stiffness_step", True),
        ("stiffness_step", False)]
    assert set(rows[0]) >= {"fault", "supervisor", "peak_true_force_N", "time_above_limit_s",
                            "nan", "outcome", "recovery_time_s"}
    assert rows[0]["outcome"] == "completed" and rows[0]["peak_true_force_N"] <= 22.0
    assert rows[2]["outcome"].startswith("stopped") and rows[2]["bound_N"] == pytest.approx(
        rows[2]["peak_true_force_N"], rel=1e-3)
    assert (out / "faults.png").stat().st_size > 10_000 and (out / "faults.md").is_file()
    assert "| small_spike | on |" in capsys.readouterr().out


def test_faults_command_names_an_unknown_class(capsys):
    assert main(["faults", "position-step", "--classes", "spikes"]) == 2
    assert "unknown fault class(es) spikes" in capsys.readouterr().err


def test_progress_off_a_terminal_reports_elapsed_and_eta_less_often(caplog):
    import logging

    from drake_grind.cli import Progress

    caplog.set_level(logging.INFO, logger="drake_grind")
    bar = Progress("job", report_s=3600.0)
    bar(0.25)  # too soon after the start: nothing
    bar(1.0)  # the end is always reported
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 1 and lines[0].startswith("job: 100 % after 0:0")
    assert "to go" in lines[0]


def test_quiet_counts_before_and_after_the_command(tmp_path, capsys):
    assert main(["simulate", "position-step", "--out", str(tmp_path / "a")]) == 0
    assert "settling" in capsys.readouterr().out  # the summary
    for argv in (["-q", "simulate", "position-step"], ["simulate", "position-step", "-q"]):
        assert main([*argv, "--out", str(tmp_path / argv[0])]) == 0
        out = capsys.readouterr()
        # -q: the results (the summary, the files) and errors only: no progress, no notes
        assert out.out.startswith("position-step: completed\n") and "wrote" in out.out
        assert out.err == ""


def test_no_plots_writes_the_data_and_no_figure(tmp_path):
    assert main(["simulate", "position-step", "--no-plots", "-q", "--out", str(tmp_path)]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert {"signals.npz", "metrics.json", "scenario.yaml"} <= names
    assert not any(n.endswith(".png") for n in names)


def test_compare_writes_the_table_the_analysis_and_the_plots(tmp_path, capsys):
    from drake_grind.controller_comparison import comparison_scenario
    from drake_grind.line.simulation import simulate_line

    out = tmp_path / "compare"
    rc = main(["compare", "--controllers", "pi-force", "fixed", "--scenarios",
               "stiffness-step", "--jobs", "1", "--out", str(out)])
    assert rc == 0
    data = json.loads((out / "compare.json").read_text())  # strict JSON: no NaN
    rows = data["rows"]
    assert [(r["controller"], r["scenario"]) for r in rows] == [
        ("pi-force", "stiffness-step"), ("fixed", "stiffness-step")]
    # each row is the run's own metrics
    direct = simulate_line(comparison_scenario("stiffness-step", "pi-force")).metrics
    for key in ("settling_time_step_s", "steady_state_error_N", "force_error_rms_N"):
        assert rows[0][key] == direct[key], key
    assert rows[0]["k_e_hat_final_N_per_m"] is None  # pi-force estimates nothing
    assert rows[1]["k_e_stable_max_N_per_m"] == pytest.approx(1.3e7, rel=0.01)
    assert {a["controller"] for a in data["analysis"]} == {"pi-force", "fixed"}
    for name in ("compare_force.png", "compare_bode.png"):
        assert (out / name).stat().st_size > 10_000, name
    printed = capsys.readouterr().out
    assert "| pi-force | stiffness-step | completed |" in printed
    assert "milling marks at 283 rad/s" in printed
    with pytest.raises(SystemExit) as bad:  # argparse: an invalid choice, exit status 2
        main(["compare", "--controllers", "pid"])
    assert bad.value.code == 2
