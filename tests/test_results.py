"""One writer and one reader for every result: SI units in every column, provenance,
strict JSON, a folder that never mixes two runs, destinations checked before a run."""

import json

import numpy as np
import pytest

from drake_grind.cli import main
from drake_grind.line.simulation import simulate_line
from drake_grind.results import (
    OutputDirError,
    load_result,
    prepare_output_dir,
    signal_columns,
    write_result,
)
from drake_grind.scenarios import load_scenario


@pytest.fixture(scope="module")
def line_run():
    return simulate_line(load_scenario("position-step", ["duration=0.6"]))


def test_every_column_names_its_unit(line_run):
    cols = signal_columns(line_run)
    assert {"t_s", "force_N", "position_m", "k_e_hat_N_per_m", "x_e_hat_m",
            "force_measured_N", "status_mode", "status_in_contact"} <= set(cols)
    assert all(c.shape == (601,) for c in cols.values())


@pytest.mark.parametrize("fmt", ["npz", "csv"])
def test_a_run_reads_back_as_it_was_written(line_run, tmp_path, fmt):
    write_result(line_run, tmp_path, fmt=fmt, plots=False)
    back = load_result(tmp_path)
    assert back.kind == "line" and back.completed
    np.testing.assert_allclose(back.t, line_run.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(back.force, line_run.force, rtol=1e-9, atol=1e-9)
    assert back.status.shape == (601, 6)
    assert back.scenario.controller == line_run.scenario.controller
    assert back.metrics["settling_time_contact_s"] == line_run.metrics["settling_time_contact_s"]


def test_metrics_carry_their_provenance_and_are_strict_json(line_run, tmp_path):
    line_run.metrics["a_non_finite_value"] = float("inf")
    try:
        write_result(line_run, tmp_path, plots=False)
    finally:
        del line_run.metrics["a_non_finite_value"]
    text = (tmp_path / "metrics.json").read_text()
    m = json.loads(text)  # strict: no Infinity / NaN tokens
    assert "Infinity" not in text and m["a_non_finite_value"] is None
    prov = m["provenance"]
    assert prov["drake_grind_version"] and prov["drake_version"].startswith("1.")
    assert len(prov["scenario_sha256"]) == 64 and prov["seed"] == 1
    assert prov["time_utc"].endswith("+00:00")


def test_a_folder_holding_a_run_is_refused_then_replaced_with_overwrite(tmp_path):
    (tmp_path / "metrics.json").write_text("{}")
    (tmp_path / "signals.csv").write_text("t_s\n0\n")
    (tmp_path / "my_notes.txt").write_text("keep me")
    with pytest.raises(OutputDirError, match=r"already holds a run \(metrics.json, "
                                             r"signals.csv\); pass --overwrite"):
        prepare_output_dir(tmp_path)
    prepare_output_dir(tmp_path, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["my_notes.txt"]


def test_a_destination_that_is_a_file_is_refused_before_the_run(tmp_path, capsys):
    f = tmp_path / "a_file"
    f.write_text("")
    assert main(["simulate", "position-step", "--out", str(f)]) == 2
    assert "--out" in capsys.readouterr().err and f.read_text() == ""
    assert main(["experiment", "--out", str(f)]) == 2  # before computing any job
    assert "is a file, not a folder" in capsys.readouterr().err


def test_a_reused_out_folder_is_refused_without_overwrite(tmp_path, capsys):
    out = tmp_path / "r"
    args = ["simulate", "position-step", "--out", str(out), "--set", "duration=0.2"]
    assert main(args) == 0
    assert main(args) == 2
    assert "already holds a run" in capsys.readouterr().err
    assert main(args + ["--overwrite", "--format", "csv"]) == 0
    assert (out / "signals.csv").is_file() and not (out / "signals.npz").exists()


def test_meshcat_html_destination_is_checked_first(tmp_path, capsys):
    assert main(["simulate", "arm-position-step", "--out", str(tmp_path / "o"),
                 "--meshcat-html", str(tmp_path)]) == 2
    assert "--meshcat-html" in capsys.readouterr().err


def test_version_from_the_package_metadata(capsys):
    import importlib.metadata

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip() == \
        f"drake-grind {importlib.metadata.version('drake_grind')}"


def test_python_dash_m_runs_the_command_line():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "drake_grind", "list"], check=True,
                         capture_output=True, text=True).stdout
    assert "blade-patch" in out and "arm-position-step" in out


# ---------------------------------------------------------------------------------------
# load_result: the files' own names, named status columns, damaged folders, redrawing.
# ---------------------------------------------------------------------------------------

def test_loaded_signals_keep_the_files_column_names(line_run, tmp_path):
    from drake_grind.results import VECTOR_LABELS

    write_result(line_run, tmp_path, plots=False)
    back = load_result(tmp_path)
    with np.load(tmp_path / "signals.npz") as z:
        assert set(back.signals) == set(z.files)
    np.testing.assert_allclose(back.signals["force_N"], line_run.force, rtol=0, atol=1e-12)
    np.testing.assert_allclose(back.signals["t_s"], line_run.t, rtol=0, atol=1e-12)
    # the supervisor's status under named columns; the attribute keeps the run's (N, 6)
    for j, label in enumerate(VECTOR_LABELS["status"]):
        np.testing.assert_array_equal(back.signals[f"status_{label}"], line_run.status[:, j])
    np.testing.assert_array_equal(back.status, line_run.status)
    with pytest.raises(AttributeError, match=r"'forces': no such signal in .*force_N"):
        back.forces  # noqa: B018


def _damage_zip(folder):
    data = (folder / "signals.npz").read_bytes()
    (folder / "signals.npz").write_bytes(data[: len(data) // 2])


@pytest.mark.parametrize("damage, match", [
    (lambda d: _damage_zip(d), r"signals.npz: cannot be read as NumPy arrays"),
    (lambda d: (d / "metrics.json").write_text('{"status": "comp'),
     r"metrics.json: cannot be read as JSON"),
    (lambda d: (d / "scenario.yaml").unlink(), r"scenario.yaml: missing"),
    (lambda d: (d / "signals.npz").unlink(), r"signals.npz: missing \(nor signals.csv\)"),
    (lambda d: (d / "scenario.yaml").write_text("controller: {f_d: -1}\n"),
     r"scenario.yaml: cannot be read as a scenario .*controller.f_d must be in \(0, 22\) N"),
])
def test_a_damaged_folder_is_one_line_naming_the_file(line_run, tmp_path, damage, match):
    from drake_grind.results import ResultFolderError

    write_result(line_run, tmp_path, plots=False)
    damage(tmp_path)
    with pytest.raises(ResultFolderError, match=match) as e:
        load_result(tmp_path)
    assert "\n" not in str(e.value) and str(tmp_path) in str(e.value)


def _lines(fig):
    """Every line's (x, y) of a figure, axes by axes."""
    return [[(np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float))
             for ln in ax.get_lines()] for ax in fig.axes]


def _assert_same_drawing(fig_a, fig_b):
    a, b = _lines(fig_a), _lines(fig_b)
    assert [len(x) for x in a] == [len(x) for x in b] and sum(map(len, a)) > 0
    for axis_a, axis_b in zip(a, b, strict=True):
        for (xa, ya), (xb, yb) in zip(axis_a, axis_b, strict=True):
            np.testing.assert_allclose(xb, xa, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(yb, ya, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("fmt", ["npz", "csv"])
def test_a_loaded_line_run_redraws_as_the_run(line_run, tmp_path, fmt):
    from drake_grind.plotting import plot_line_result

    write_result(line_run, tmp_path, fmt=fmt, plots=False)
    _assert_same_drawing(plot_line_result(line_run), plot_line_result(load_result(tmp_path)))


def test_a_loaded_arm_run_redraws_as_the_run(tmp_path):
    from drake_grind.cell.simulation import simulate_cell
    from drake_grind.plotting import plot_cell_result

    arm = simulate_cell(load_scenario("arm-position-step", ["duration=0.3"]))
    write_result(arm, tmp_path, plots=False)
    back = load_result(tmp_path)
    assert back.kind == "arm" and back.wrench_raw.shape == (arm.t.size, 6)
    _assert_same_drawing(plot_cell_result(arm), plot_cell_result(back))


def test_a_loaded_job_redraws_its_force_removal_and_marks(tmp_path):
    from drake_grind.job.run import run_job
    from drake_grind.plotting import plot_job_force, plot_removal, plot_residual_marks

    job = run_job(load_scenario("blade-patch", ["workpiece.patch_mm=[800, 300, 60, 40]",
                                                "compensation.mode=model"]))
    write_result(job, tmp_path, plots=False)
    back = load_result(tmp_path)
    assert back.kind == "job" and back.motion_start_s == job.motion_start_s
    assert back.plan.pass_lengths == job.plan.pass_lengths
    _assert_same_drawing(plot_job_force(job), plot_job_force(back))
    _assert_same_drawing(plot_residual_marks(job.residual_history_um),
                         plot_residual_marks(back.residual_history_um))
    img = plot_removal(back.removal_map).axes[0].images[0].get_array()
    np.testing.assert_allclose(img, job.removal_map.removal_depth * 1e6, rtol=0, atol=1e-9)
    assert plot_removal(back.removal_map).get_suptitle() == \
        plot_removal(job.removal_map).get_suptitle()


def test_provenance_command_line_splits_back_into_the_arguments(monkeypatch):
    """An argument with spaces or quotes survives: ``shlex.split`` of the recorded line
    is the argument list the run was given."""
    import shlex
    import sys

    from drake_grind.results import provenance
    from drake_grind.scenarios import load_scenario

    argv = ["drake-grind", "run", "blade-patch", "--set",
            "workpiece.patch_mm=[470, 320, 60, 40]", "--set", "description=it's mine"]
    monkeypatch.setattr(sys, "argv", argv)
    prov = provenance(load_scenario("position-step"))
    assert shlex.split(prov["command_line"]) == argv
    assert prov["command_line"].startswith("drake-grind run blade-patch --set ")
    monkeypatch.setattr(sys, "argv", ["/x/drake_grind/__main__.py", "sweep", "a b"])
    assert provenance(load_scenario("position-step"))["command_line"] == \
        "drake-grind sweep 'a b'"
