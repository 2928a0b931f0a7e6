"""A sweep through Drake on a 2-worker local Dask cluster gives the metrics of the same
runs made directly (each task builds its own diagram; nothing is shared)."""

import contextlib
import socket
import warnings

import numpy as np
import pytest

pytest.importorskip("dask.distributed",
                    reason="dask is not installed (pip install -e '.[dask]'): the Dask "
                           "sweep is not tested")

from drake_grind.cell.simulation import simulate_cell  # noqa: E402
from drake_grind.scenarios import load_scenario  # noqa: E402
from drake_grind.sweep import SweepSpec, plan_sweep, prepare_sweep_dir, run_sweep  # noqa: E402

ARM = ["duration=2.6", "compensation.mode=model", "surface.x_e_steps=[]"]
NOT_COMPARED = {"wall_time_s", "real_time_factor", "task_wall_time_s", "worker", "set",
                "engine", "error", "outcome", "status", "controller.f_d"}


def test_two_arm_runs_on_a_2_worker_dask_cluster_equal_direct_runs(tmp_path,
                                                                   row_holds_metrics):
    plan = plan_sweep(SweepSpec("arm-position-step", ARM, ["controller.f_d=4,6"]))
    out = prepare_sweep_dir(tmp_path / "dask", plan)
    seen = []
    # another cluster's dashboard on Dask's default port must not make this one warn
    with socket.socket() as held, warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with contextlib.suppress(OSError):  # already held by someone else: the same case
            held.bind(("127.0.0.1", 8787))
            held.listen()
        result = run_sweep(plan, out, executor="dask", workers=2,
                           progress=lambda done, failed, total: seen.append((done, failed)))
    assert not [w for w in caught if "8787" in str(w.message)]
    assert not result.interrupted and result.executor.startswith("dask LocalCluster, 2")
    assert seen[-1] == (2, 0) and [d for d, _ in seen] == [0, 1, 2]  # streamed one by one
    rows = {r["controller.f_d"]: r for r in result.rows}
    assert sorted(rows) == [4.0, 6.0]
    for f_d, row in rows.items():
        assert row["error"] is None and row["engine"] == "drake"
        direct = simulate_cell(load_scenario("arm-position-step",
                                             [*ARM, f"controller.f_d={f_d}"])).metrics
        assert row["status"] == direct["status"] == "completed"
        compared = row_holds_metrics(row, direct, NOT_COMPARED, rtol=1e-12)
        assert compared >= 12  # every float metric of the run
        np.testing.assert_allclose(row["impact_peak_N"], direct["impact_peak_N"], rtol=1e-12)
