"""A job sweep on the reduced job engine (``sweep --engine reduced``): through local
processes and through a 2-worker Dask LocalCluster, every row equals a direct
``run_job(engine="reduced")`` of its set, bit for bit (the same seeds; each task builds
its own diagram); the engine is in every row and in ``sweep.json``, a resume on another
engine is refused, and so is the engine for a scenario that is not a job.

A 20 x 10 mm patch, one track pair, 0.2 s dwell: about 3.5 s a job."""

import json
import re

import pytest

from drake_grind.cli import main
from drake_grind.job.run import run_job
from drake_grind.scenarios import load_scenario
from drake_grind.sweep import SweepSpec, plan_sweep, prepare_sweep_dir, read_table, run_sweep

TINY = ["compensation.mode=model", "workpiece.patch_mm=[800,300,20,10]",
        "path.track_spacing_mm=10", "path.grinding_step_mm=10", "path.feed_step_mm=10",
        "path.dwell=0.2"]
VARY = ["controller.f_d=8,16", "path.feed_speed=0.05"]
#: Row columns that are not the run's metrics (or that differ between runs by nature).
NOT_COMPARED = {"wall_time_s", "real_time_factor", "task_wall_time_s", "worker", "set",
                "engine", "error", "outcome", "status", "controller.f_d", "path.feed_speed"}


@pytest.fixture(scope="module")
def direct():
    """The two sets run directly, in this process: {f_d: metrics}."""
    return {f_d: run_job(load_scenario("blade-patch", [*TINY, f"controller.f_d={f_d}",
                                                       "path.feed_speed=0.05"]),
                         engine="reduced").metrics
            for f_d in (8.0, 16.0)}


def _assert_rows_equal_direct(rows, direct, row_holds_metrics):
    assert sorted(r["controller.f_d"] for r in rows) == [8.0, 16.0]
    for row in rows:
        want = direct[row["controller.f_d"]]
        assert row["error"] is None and row["engine"] == "reduced"
        assert row["status"] == want["status"] == "completed"
        assert want["engine"] == "reduced"
        # exact: the same seed, the same law, each task its own diagram
        compared = row_holds_metrics(row, want, NOT_COMPARED, rtol=0.0)
        assert compared >= 30, compared  # every float metric of the job
    # the two forces are two different jobs (the comparison could tell them apart)
    a, b = (direct[f]["force_mean_N"] for f in (8.0, 16.0))
    assert abs(a - 8.0) < 0.5 and abs(b - 16.0) < 0.5


def test_the_local_processes_runner_gives_the_direct_rows_and_records_the_engine(
        tmp_path, direct, capsys, row_holds_metrics):
    out = tmp_path / "proc"
    argv = ["sweep", "blade-patch", "--engine", "reduced", "--executor", "processes",
            "--workers", "2", *sum((["--set", s] for s in TINY), []),
            *sum((["--vary", v] for v in VARY), []), "--out", str(out), "-q"]
    assert main(argv) == 0
    t = read_table(out)
    rows = [{k: t[k][i] for k in t} for i in range(len(t["set"]))]
    for r in rows:  # the table holds lists and mappings as JSON text
        r.update({k: json.loads(v) for k, v in r.items()
                  if isinstance(v, str) and v[:1] in "[{"})
    _assert_rows_equal_direct(rows, direct, row_holds_metrics)
    spec = json.loads((out / "sweep.json").read_text())
    assert spec["engine"] == "reduced" and spec["fingerprint"]["engine"] == "reduced"
    assert spec["kind"] == "job"
    # the same sweep resumed on the arm engine is refused, naming the engines
    capsys.readouterr()
    other = [a if a != "reduced" else "drake" for a in argv]
    assert main(other + ["--resume"]) == 2
    err = capsys.readouterr().err
    assert "engine 'reduced' there, 'drake' now" in err, err
    assert main(argv + ["--resume"]) == 0  # on its own engine: nothing left to run
    assert read_table(out)["set"].tolist() == [0, 1]


def test_dask_gives_the_direct_rows(tmp_path, direct, row_holds_metrics):
    pytest.importorskip("dask.distributed", reason="dask is not installed: the Dask "
                                                   "sweep is not tested")
    plan = plan_sweep(SweepSpec("blade-patch", TINY, VARY, engine="reduced"))
    assert plan.engine == "reduced" and plan.kind == "job"
    out = prepare_sweep_dir(tmp_path / "dask", plan)
    result = run_sweep(plan, out, executor="dask", workers=2, plots=False)
    assert not result.interrupted and result.executor.startswith("dask LocalCluster, 2")
    assert result.done == 2 and result.failed == 0
    _assert_rows_equal_direct(result.rows, direct, row_holds_metrics)


@pytest.mark.parametrize("scenario, kind", [("arm-position-step", "arm"),
                                            ("position-step", "line")])
def test_the_reduced_engine_is_refused_for_a_scenario_that_is_not_a_job(scenario, kind,
                                                                        tmp_path, capsys):
    out = tmp_path / "bad"
    assert main(["sweep", scenario, "--engine", "reduced", "--vary", "controller.f_d=4,6",
                 "--out", str(out), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert re.fullmatch(rf"drake-grind: error: --engine reduced runs job scenarios only "
                        rf"\(the grinding job without the arm's dynamics\); '{scenario}' is "
                        rf"an? {kind} scenario: use --engine drake", err[0]), err[0]
    assert not out.exists()
