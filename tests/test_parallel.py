"""drake_grind.parallel: runs in worker processes give what the same runs give here, in the
order of the tasks; a run cut short by a Ctrl-C starts no other."""
import math

import pytest

from drake_grind.faults import run_fault_campaign
from drake_grind.parallel import resolve_jobs, run_tasks
from drake_grind.scenarios import load_scenario


def test_results_come_back_in_task_order_from_the_workers():
    tasks = [(3, 4), (10, 2), (7, 7), (1, 0)]
    done = []
    results, interrupted = run_tasks(_pow, tasks, jobs=2,
                                     on_done=lambda i, r: done.append(i))
    assert results == [81, 100, 823543, 1] and not interrupted
    assert sorted(done) == [0, 1, 2, 3]


def _pow(ab):
    return ab[0] ** ab[1]


def _reporting_pow(ab, progress):
    progress(0.5)
    progress(1.0)
    return ab[0] ** ab[1]


@pytest.mark.parametrize("jobs", [1, 2])
def test_workers_report_their_progress_here(jobs):
    """``on_progress``: each task's reports reach this process, tagged with its index
    (relayed through a queue from the workers), and the results are as without it."""
    seen = []
    results, interrupted = run_tasks(_reporting_pow, [(3, 4), (10, 2), (2, 5)], jobs=jobs,
                                     on_progress=lambda i, f: seen.append((i, f)))
    assert results == [81, 100, 32] and not interrupted
    assert sorted(seen) == [(0, 0.5), (0, 1.0), (1, 0.5), (1, 1.0), (2, 0.5), (2, 1.0)]
    for i in range(3):  # in order within a task
        assert [f for j, f in seen if j == i] == [0.5, 1.0]


def test_a_run_cut_short_starts_no_other():
    ran = []

    def run(x):
        ran.append(x)
        return {"status": "interrupted at t = 1.000 s"} if x == 2 else {"status": "completed"}

    results, interrupted = run_tasks(run, [1, 2, 3, 4], jobs=1,
                                     interrupted_by=lambda r: r["status"].startswith("interr"))
    assert interrupted and ran == [1, 2] and results[2:] == [None, None]


def test_jobs_zero_is_every_core_and_negative_is_refused():
    assert resolve_jobs(0) == resolve_jobs(None) >= 1
    assert resolve_jobs(3) == 3
    with pytest.raises(ValueError, match="--jobs must be a whole number >= 0"):
        resolve_jobs(-1)


def test_a_parallel_fault_campaign_equals_the_serial_one():
    sc = load_scenario("position-step", ["duration=1.6"])
    classes = ["spike", "contact_loss"]
    serial, _ = run_fault_campaign(sc, classes, jobs=1)
    parallel, runs = run_fault_campaign(sc, classes, jobs=2)
    assert parallel == serial and len(serial) == 4
    assert set(runs) == {("spike", True), ("spike", False), ("contact_loss", True),
                         ("contact_loss", False)}
    assert not any(math.isnan(r["peak_true_force_N"]) for r in serial)
