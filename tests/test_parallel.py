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


_PARENT = '''
import os, sys, time
sys.path.insert(0, {here!r})
from test_parallel import _write_pid_and_spin
from drake_grind.parallel import run_tasks
if __name__ == "__main__":
    res, intr = run_tasks(_write_pid_and_spin, [({d!r}, 0, 0.2), ({d!r}, 1, 60), ({d!r}, 2, 60),
                                                ({d!r}, 3, 60)], jobs=2)
    print("results", res, "interrupted", intr, flush=True)
'''


def _write_pid_and_spin(task):
    """Write this worker's pid, then spin ``seconds`` (a loop a Ctrl-C interrupts)."""
    import os
    import time
    folder, i, seconds = task
    with open(os.path.join(folder, f"pid-{i}"), "w") as fh:
        fh.write(str(os.getpid()))
    t0 = time.monotonic()
    while time.monotonic() - t0 < seconds:
        time.sleep(0.01)
    return i


def _alive(pid):
    import os
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as fh:  # a zombie is gone, awaiting its reaper
        return fh.read().split(")")[-1].split()[0] != "Z"


def _start_parent(tmp_path):
    import os
    import subprocess
    import sys
    import time
    script = tmp_path / "parent.py"
    script.write_text(_PARENT.format(here=os.path.dirname(__file__), d=str(tmp_path)))
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    deadline = time.monotonic() + 60
    while not (tmp_path / "pid-1").exists() or not (tmp_path / "pid-2").exists():
        assert time.monotonic() < deadline and proc.poll() is None, proc.stderr.read()
        time.sleep(0.1)
    workers = [int((tmp_path / f"pid-{i}").read_text()) for i in (1, 2)]
    return proc, workers


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="Linux /proc")
def test_a_ctrl_c_stops_within_the_grace_and_keeps_the_finished_run(tmp_path):
    """A Ctrl-C to the process group (as a terminal sends it): the run that finished
    before is kept, the queued 60 s task never runs to its end, and no worker is left."""
    import os
    import signal
    import time

    from drake_grind.parallel import INTERRUPT_GRACE_S
    proc, workers = _start_parent(tmp_path)
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=INTERRUPT_GRACE_S + 20)
    took = time.monotonic() - t0
    assert "results [0, None, None, None] interrupted True" in out, (out, err)
    assert took < INTERRUPT_GRACE_S + 10, took  # not the 60 s of the running tasks
    time.sleep(0.5)
    assert not any(_alive(p) for p in workers)


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="Linux /proc")
def test_workers_do_not_outlive_a_killed_parent(tmp_path):
    import os
    import signal
    import time
    proc, workers = _start_parent(tmp_path)
    tracker = [int(p) for p in os.popen(f"pgrep -P {proc.pid}").read().split()]
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    deadline = time.monotonic() + 10
    while any(_alive(p) for p in workers + tracker) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(p) for p in workers + tracker), (workers, tracker)
