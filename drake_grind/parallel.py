"""Independent runs in parallel processes, with the results in the order of the tasks.

The experiment (forces x controllers), the fault campaign (classes x supervisor on/off) and
``drake-grind paper`` (five scenarios) are sets of runs that share nothing: each is
seeded by its own scenario, so a run gives the same numbers in any process and the
results of :func:`run_tasks` equal a serial run's. Workers are started with ``spawn``
(a fresh interpreter importing pydrake, about a second each; no state forked from the
parent), so a script that calls them in parallel needs the usual
``if __name__ == "__main__":`` guard (the CLI and notebooks need nothing).

A Ctrl-C reaches the workers too: each run stops where it is and returns what it computed
(the runs keep partial results), so :func:`run_tasks` collects them for up to
:data:`INTERRUPT_GRACE_S` and reports the interruption instead of losing the finished
runs; a worker still busy then (in a long C++ call, or a task queued just before the
Ctrl-C) is terminated, so the call returns within a few seconds. An idle worker ignores
the Ctrl-C (it has nothing to stop). A worker never outlives this process: on Linux the
kernel kills it when its parent dies (``prctl(PR_SET_PDEATHSIG)``), and a watchdog thread
in each worker ends it when its parent changes (anywhere); with the workers gone the
resource tracker, which exits when every process holding its pipe has, ends too.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from functools import partial

__all__ = ["available_cores", "resolve_jobs", "run_tasks", "worker_pool", "task_was_interrupted",
           "INTERRUPT_GRACE_S"]

#: After a Ctrl-C, how long the running tasks have to return their partial results (s)
#: before their workers are terminated.
INTERRUPT_GRACE_S = 3.0
#: How often a worker's watchdog looks whether its parent is still there (s).
_WATCHDOG_PERIOD_S = 0.5
#: Longest wait for a result without looking for a Ctrl-C (s).
_POLL_S = 0.2
_PR_SET_PDEATHSIG = 1


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def resolve_jobs(jobs: int | None) -> int:
    """``--jobs``: None or 0 means every available core; otherwise at least 1."""
    if jobs is None or jobs == 0:
        return available_cores()
    if not isinstance(jobs, int) or jobs < 0:
        raise ValueError(f"--jobs must be a whole number >= 0 (0: every core), got {jobs!r}")
    return jobs


def _die_with_parent(parent_pid: int) -> None:
    """In a worker: end this process when ``parent_pid`` is no longer its parent."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the watchdog alone
            pass
    if os.getppid() != parent_pid:  # the parent died before the line above
        os._exit(1)

    def watch():
        while True:
            time.sleep(_WATCHDOG_PERIOD_S)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="drake_grind-parent-watchdog", daemon=True).start()


_CHANNEL = None  # in a worker: the queue its progress reports go to


def _worker_init(parent_pid: int, channel=None) -> None:
    """A worker's start: die with the parent, ignore a Ctrl-C while idle, keep the
    progress channel."""
    global _CHANNEL
    _die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _CHANNEL = channel


_TASK_INTERRUPTED = False  # in a worker: a Ctrl-C arrived during the current task


def _interrupt(signum, frame):
    global _TASK_INTERRUPTED
    _TASK_INTERRUPTED = True
    raise KeyboardInterrupt


def task_was_interrupted() -> bool:
    """In a task run by :func:`run_tasks` in a worker: whether a Ctrl-C arrived while it
    ran (also when a library turned the KeyboardInterrupt into another error)."""
    return _TASK_INTERRUPTED


def _call(fn, task):
    """One task in a worker: a Ctrl-C interrupts it (and only it)."""
    global _TASK_INTERRUPTED
    _TASK_INTERRUPTED = False
    signal.signal(signal.SIGINT, _interrupt)
    try:
        return fn(task)
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)


class _Report:
    """``report(fraction)`` of task ``i``, sent to the calling process (picklable)."""

    def __init__(self, i: int):
        self.i = i

    def __call__(self, fraction: float) -> None:
        if _CHANNEL is not None:
            _CHANNEL.put((self.i, float(fraction)))


def _call_reporting(fn, item):
    i, task = item
    return fn(task, progress=_Report(i))


def worker_pool(n_proc: int, channel=None) -> cf.ProcessPoolExecutor:
    """A ``spawn`` process pool whose workers die with this process and ignore a Ctrl-C
    while idle (see the module's notes); ``channel`` (a queue of the same context) is
    where :class:`_Report` sends progress."""
    ctx = multiprocessing.get_context("spawn")
    return cf.ProcessPoolExecutor(max_workers=n_proc, mp_context=ctx,
                                  initializer=_worker_init,
                                  initargs=(os.getpid(), channel))


def _terminate_workers(pool: cf.ProcessPoolExecutor) -> None:
    """Stop every worker of ``pool`` now (SIGTERM, then SIGKILL after 1 s)."""
    procs = list((getattr(pool, "_processes", None) or {}).values())  # no public handle
    for p in procs:
        if p.is_alive():
            p.terminate()
    deadline = time.monotonic() + 1.0
    for p in procs:
        p.join(max(deadline - time.monotonic(), 0.0))
        if p.is_alive():
            p.kill()
            p.join(1.0)


def run_tasks(fn: Callable, tasks: Sequence, *, jobs: int | None = None,
              on_done: Callable[[int, object], None] | None = None,
              interrupted_by: Callable[[object], bool] | None = None,
              on_progress: Callable[[int, float], None] | None = None) -> tuple[list, bool]:
    """``[fn(task) for task in tasks]``, in up to ``jobs`` processes.

    Parameters
    ----------
    fn : callable
        A module-level function (it is pickled to the workers); its argument and result
        must pickle too.
    tasks : sequence
        One argument of ``fn`` per run.
    jobs : int, optional
        Processes to use (None or 0: every available core). With 1, or a single task,
        the runs are made here, one after the other.
    on_done : callable, optional
        Called in this process as ``on_done(i, result)`` when task ``i`` finishes (in the
        order they finish).
    interrupted_by : callable, optional
        ``interrupted_by(result)`` is True for the result of a run that a Ctrl-C cut short
        (and returned partial): no further run starts.
    on_progress : callable, optional
        Follow the runs while they go: ``fn`` is then called as ``fn(task,
        progress=report)``, and each ``report(fraction)`` it makes reaches this process as
        ``on_progress(i, fraction)`` (from a worker through a queue, read by a thread here;
        in one process, directly).

    Returns
    -------
    (results, interrupted)
        The results in the order of ``tasks`` (None for a task that never finished) and
        whether a Ctrl-C cut the set short. After a Ctrl-C the running tasks have
        :data:`INTERRUPT_GRACE_S` to return, then their workers are terminated.
    """
    tasks = list(tasks)
    n_proc = min(resolve_jobs(jobs), len(tasks))
    if on_progress is not None and n_proc > 1:
        return _run_reporting(fn, tasks, n_proc, on_done, interrupted_by, on_progress)
    results: list = [None] * len(tasks)
    if n_proc <= 1:
        for i, task in enumerate(tasks):
            try:
                results[i] = (fn(task) if on_progress is None
                              else fn(task, progress=partial(on_progress, i)))
            except KeyboardInterrupt:
                return results, True
            if on_done is not None:
                on_done(i, results[i])
            if interrupted_by is not None and interrupted_by(results[i]):
                return results, True
        return results, False
    return _run_pool(fn, tasks, n_proc, on_done, interrupted_by)


def _run_reporting(fn, tasks, n_proc, on_done, interrupted_by, on_progress):
    """:func:`run_tasks` in processes with the workers' reports relayed to ``on_progress``
    (through a queue the workers get when they start: no manager process)."""
    channel = multiprocessing.get_context("spawn").Queue()

    def relay():  # until the sentinel: every report a worker made before it returned
        while True:
            try:
                item = channel.get()
            except (EOFError, OSError, ValueError):  # the queue is closed
                return
            if item is None:
                return
            on_progress(*item)

    reader = threading.Thread(target=relay, name="run_tasks-progress", daemon=True)
    reader.start()
    try:
        return _run_pool(partial(_call_reporting, fn), list(enumerate(tasks)), n_proc,
                         on_done, interrupted_by, channel=channel)
    finally:
        channel.put(None)
        reader.join(timeout=10.0)
        channel.close()


def _run_pool(fn, tasks, n_proc, on_done, interrupted_by, channel=None):
    results: list = [None] * len(tasks)
    interrupted = False
    pool = worker_pool(n_proc, channel)
    deadline = None  # once interrupted: until when the running tasks may come back

    def stop():
        nonlocal interrupted, deadline
        interrupted = True
        if deadline is None:
            deadline = time.monotonic() + INTERRUPT_GRACE_S
        for g in pending:
            g.cancel()

    pending: set = set()
    try:
        futures = {pool.submit(_call, fn, task): i for i, task in enumerate(tasks)}
        pending = set(futures)
        while pending:
            # A bounded wait: a Ctrl-C delivered to one of the executor's threads does not
            # wake a blocked lock in this one, so come back often enough to see it.
            timeout = _POLL_S if deadline is None else \
                min(max(deadline - time.monotonic(), 0.0), _POLL_S)
            try:
                done, pending = cf.wait(pending, timeout=timeout,
                                        return_when=cf.FIRST_COMPLETED)
            except KeyboardInterrupt:
                # The running workers got the Ctrl-C too and return their partial runs:
                # no new run starts; what has not come back within the grace is stopped.
                stop()
                continue
            for f in done:
                i = futures[f]
                if f.cancelled():
                    continue
                try:
                    results[i] = f.result()
                except cf.process.BrokenProcessPool as e:
                    if interrupted:
                        continue
                    raise RuntimeError(
                        "a worker process ended abruptly (out of memory, killed, or it could "
                        "not start: a script that runs parallel jobs must call them under "
                        "`if __name__ == \"__main__\":`, as multiprocessing's spawn "
                        "re-imports the script)") from e
                except KeyboardInterrupt:  # the task kept no partial result
                    stop()
                    continue
                if on_done is not None:
                    on_done(i, results[i])
                if not interrupted and interrupted_by is not None and \
                        interrupted_by(results[i]):
                    stop()
            if deadline is not None and time.monotonic() >= deadline:
                break
    except KeyboardInterrupt:  # a second Ctrl-C during the grace: stop now
        interrupted = True
    finally:
        if interrupted:
            _terminate_workers(pool)
        pool.shutdown(wait=True, cancel_futures=True)
    return results, interrupted
