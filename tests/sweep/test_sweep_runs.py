"""drake-grind sweep: a row per set with its values and metrics, failures as rows, resume,
and the errors a user gets before anything runs."""

import json
import re

import numpy as np
import pytest

import drake_grind.line.batch as batch_module
import drake_grind.sweep.runner as runner
from drake_grind.cli import main
from drake_grind.line.simulation import simulate_line
from drake_grind.scenarios import load_scenario
from drake_grind.sweep import read_table

GRID = ["position-step", "--set", "duration=0.7", "--vary", "environment.k_e=1e4:3e4:3",
        "--vary", "controller.impedance.b_d=300,500,800,1200", "-q"]


def test_a_1d_sweep_writes_a_row_per_set_with_its_values(tmp_path, capsys):
    out = tmp_path / "sw"
    assert main(["sweep", *GRID, "--out", str(out)]) == 0
    for name in ("sweep.parquet", "sweep_rows.jsonl", "sweep.json", "heatmap.png",
                 "failure_map.png"):
        assert (out / name).is_file(), name
    t = read_table(out / "sweep.parquet")
    assert t["set"].tolist() == list(range(12))
    np.testing.assert_allclose(t["environment.k_e"], np.repeat([1e4, 2e4, 3e4], 4), rtol=0)
    np.testing.assert_allclose(t["controller.impedance.b_d"], [300, 500, 800, 1200] * 3,
                               rtol=0)
    assert set(t["engine"]) == {"batch"} and not any(t["error"])
    assert {"settled", "stopped: force limit"} <= set(t["outcome"])  # b_d = 300: impact > 22 N
    # a row holds the set's metrics, as simulate_line gives them for that set
    i = 5  # k_e = 2e4, b_d = 500
    d = simulate_line(load_scenario("position-step", ["duration=0.7", "environment.k_e=2e4",
                                                      "controller.impedance.b_d=500"]))
    for key in ("impact_peak_N", "settling_time_contact_s", "force_error_rms_N",
                "k_e_hat_final_N_per_m", "approach_speed_max_mm_per_s"):
        np.testing.assert_allclose(t[key][i], d.metrics[key], rtol=1e-12, err_msg=key)
    assert t["status"][i] == d.metrics["status"]
    assert json.loads(t["safety_event_log"][i])[0]["message"] == \
        d.metrics["safety_event_log"][0]["message"]
    spec = json.loads((out / "sweep.json").read_text())
    assert spec["fingerprint"]["sets"] == 12 and spec["keys"] == ["environment.k_e",
                                                                   "controller.impedance.b_d"]
    assert "12 of 12 sets" in capsys.readouterr().out


def test_csv_table_reads_back_typed(tmp_path):
    out = tmp_path / "csv"
    assert main(["sweep", "position-step", "--set", "duration=0.3", "--vary",
                 "safety.enabled=true,false", "--vary", "controller.f_d=4,6", "--format", "csv",
                 "--out", str(out), "-q"]) == 0
    t = read_table(out / "sweep.csv")
    assert t["safety.enabled"].tolist() == [True, True, False, False]
    assert t["controller.f_d"].dtype == np.int64 or t["controller.f_d"].dtype == float
    assert t["contact_lost"].dtype == bool and t["samples"].dtype == np.int64
    assert not (out / "sweep.parquet").exists()


def test_a_failing_set_is_a_row_and_the_sweep_goes_on(tmp_path):
    """Through Drake on local processes (the fallback without Dask): set 1 cannot be built
    (a guarded approach needs the supervisor), set 0 runs."""
    out = tmp_path / "fail"
    rc = main(["sweep", "position-step", "--engine", "drake", "--executor", "processes",
               "--workers", "2", "--set", "duration=0.3", "--set", "approach.mode=guarded",
               "--vary", "safety.enabled=true,false", "--out", str(out), "-q"])
    assert rc == 0
    t = read_table(out)
    assert t["set"].tolist() == [0, 1]
    assert t["error"][0] is None and t["outcome"][0] != "failed"
    assert "needs the safety supervisor" in t["error"][1] and t["outcome"][1] == "failed"
    assert np.isnan(t["impact_peak_N"][1]) and np.isfinite(t["impact_peak_N"][0])


def test_an_interrupted_sweep_keeps_its_rows_and_resume_runs_only_the_rest(tmp_path,
                                                                           monkeypatch,
                                                                           capsys):
    out = tmp_path / "resume"
    monkeypatch.setattr(runner, "BATCH_STEP", 5)
    calls = []
    ctrl_c = [True]
    real = batch_module.simulate_line_batch

    def flaky(b, **kw):
        calls.append(b.size)
        if len(calls) == 2 and ctrl_c and ctrl_c.pop():
            raise KeyboardInterrupt  # Ctrl-C during the second chunk, once
        return real(b, **kw)

    monkeypatch.setattr(batch_module, "simulate_line_batch", flaky)
    assert main(["sweep", *GRID, "--out", str(out)]) == 1
    # no folder named --out until every set has its row: the rows are in out.incomplete
    incomplete = tmp_path / "resume.incomplete"
    assert not out.exists() and incomplete.is_dir()
    first = read_table(incomplete)
    assert first["set"].tolist() == [0, 1, 2, 3, 4]
    spec = json.loads((incomplete / "sweep.json").read_text())
    assert spec["completed"] is False
    assert spec["status"] == "incomplete: 5 of 12 sets (interrupted)"
    # the same command without --resume must not mix two sweeps
    assert main(["sweep", *GRID, "--out", str(out)]) == 2
    assert "an interrupted sweep is in" in capsys.readouterr().err
    calls.clear()
    assert main(["sweep", *GRID, "--out", str(out), "--resume"]) == 0
    assert calls == [5, 2]  # only the 7 sets without a row ran
    assert out.is_dir() and not incomplete.exists()
    spec = json.loads((out / "sweep.json").read_text())
    assert spec["completed"] is True and spec["status"] == "completed"
    full = read_table(out)
    assert full["set"].tolist() == list(range(12))
    np.testing.assert_array_equal(full["task_wall_time_s"][:5], first["task_wall_time_s"])
    # a different sweep cannot resume this one
    other = [a.replace("1e4:3e4:3", "1e4:3e4:4") for a in GRID]
    assert main(["sweep", *other, "--out", str(out), "--resume"]) == 2
    # --overwrite keeps the old sweep until the new one has every row, and a user's own
    # file in the folder
    (out / "notes.txt").write_text("mine")
    calls.clear()
    ctrl_c.append(True)
    assert main(["sweep", *GRID, "--out", str(out), "--overwrite"]) == 1
    assert read_table(out)["set"].tolist() == list(range(12)) and incomplete.is_dir()
    assert main(["sweep", *GRID, "--out", str(out), "--overwrite"]) == 0
    assert not incomplete.exists() and (out / "notes.txt").read_text() == "mine"
    assert json.loads((out / "sweep.json").read_text())["completed"] is True


@pytest.mark.parametrize("args, match", [
    (["arm-position-step", "--engine", "batch", "--vary", "controller.f_d=4,6"],
     "--engine batch runs 1-D scenarios only"),
    (["position-step", "--set", "sensor.force_noise_std_N=0.05", "--vary",
      "controller.f_d=4,6"], "sensor.force_noise_std_N = 0.05 in set 0"),
    (["position-step", "--vary", "controller.impedance.m_d=-1,3"],
     r"set 0 \(controller.impedance.m_d=-1.0\): controller.impedance.m_d must be > 0 kg"),
    (["position-step", "--vary", "controller.f_d"], "must look like key=start:stop:num"),
    (["position-step"], "give at least one key"),
    (["position-step", "--vary", "controller.f_d=4,6", "--resume"], "holds no sweep"),
])
def test_bad_inputs_are_one_line_before_anything_runs(args, match, tmp_path, capsys):
    assert main(["sweep", *args, "--out", str(tmp_path / "bad"), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("drake-grind: error: "), err
    assert re.search(match, err[0]), err[0]
    assert not (tmp_path / "bad" / "sweep.json").exists()


def test_the_command_line_refuses_a_billion_sets_at_once_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "big"
    argv = ["sweep", "position-step", "--vary", "environment.k_e=1e4:4e4:1000000000",
            "--out", str(out), "-q"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "the sweep has 1,000,000,000 sets, more than the limit of 10,000,000" in err
    assert main(argv + ["--yes"]) == 2  # --yes does not pass the hard limit
    # above the confirmation threshold only: refused without --yes, naming the estimate
    capsys.readouterr()
    assert main(["sweep", "arm-position-step", "--vary", "controller.f_d=1:20:5000",
                 "--out", str(out), "-q"]) == 2
    assert re.search(r"the sweep is large \(5,000 sets, about [\d.]+ (h|days), .*longer than "
                     r"4.0 h\); give --yes", err := capsys.readouterr().err), err
    assert main(["sweep", "position-step", "--vary", "controller.f_d=4,8", "--scheduler",
                 "tcp://head:8786", "--out", str(out), "-q"]) == 2
    assert "the batch engine runs every set in this process" in capsys.readouterr().err
    assert not out.exists()


def test_strict_exits_3_for_a_stopped_row_1_for_a_failed_one_0_when_all_completed(tmp_path):
    """Without --strict a complete table exits 0 whatever its rows found; with it, the
    exit-code contract of the other campaigns: 1 if a row failed, else 3 if the supervisor
    stopped one, else 0."""
    stopped = ["sweep", "position-step", "--set", "duration=0.7", "--set",
               "environment.k_e=2e4", "--vary", "controller.impedance.b_d=300,800", "-q"]
    assert main([*stopped, "--out", str(tmp_path / "a")]) == 0
    t = read_table(tmp_path / "a")
    assert t["status"][0].startswith("stopped: force limit") and t["status"][1] == "completed"
    assert main([*stopped, "--out", str(tmp_path / "b"), "--strict"]) == 3
    calm = [a.replace("300,800", "800,1200") for a in stopped]
    assert main([*calm, "--out", str(tmp_path / "c"), "--strict"]) == 0
    failed = ["sweep", "position-step", "--engine", "drake", "--executor", "processes",
              "--workers", "1", "--set", "duration=0.3", "--set", "approach.mode=guarded",
              "--vary", "safety.enabled=true,false", "-q"]
    assert main([*failed, "--out", str(tmp_path / "d")]) == 0
    assert main([*failed, "--out", str(tmp_path / "e"), "--strict"]) == 1
