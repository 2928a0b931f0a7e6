"""Independent runs in parallel processes, with the results in the order of the tasks.

The experiment (forces x controllers), the fault campaign (classes x supervisor on/off) and
``drake-grind paper`` (five scenarios) are sets of runs that share nothing: each is
seeded by its own scenario, so a run gives the same numbers in any process and the
results of :func:`run_tasks` equal a serial run's. Workers are started with ``spawn``
(a fresh interpreter importing pydrake, about a second each; no state forked from the
parent), so a script that calls them in parallel needs the usual
``if __name__ == "__main__":`` guard (the CLI and notebooks need nothing).

A Ctrl-C reaches the workers too: each run stops where it is and returns what it computed
(the runs keep partial results), so :func:`run_tasks` collects them and reports the
interruption instead of losing the finished runs.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import threading
from collections.abc import Callable, Sequence
from functools import partial

__all__ = ["available_cores", "resolve_jobs", "run_tasks"]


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


class _Report:
    """``report(fraction)`` of task ``i``, sent to the calling process (picklable)."""

    def __init__(self, channel, i: int):
        self.channel, self.i = channel, i

    def __call__(self, fraction: float) -> None:
        self.channel.put((self.i, float(fraction)))


def _call_reporting(fn, channel, item):
    i, task = item
    return fn(task, progress=_Report(channel, i))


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
        whether a Ctrl-C cut the set short.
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
    """:func:`run_tasks` in processes with the workers' reports relayed to ``on_progress``."""
    ctx = multiprocessing.get_context("spawn")
    with ctx.Manager() as manager:
        channel = manager.Queue()

        def relay():  # until the sentinel: every report a worker made before it returned
            while True:
                try:
                    item = channel.get()
                except (EOFError, OSError):  # the manager is gone
                    return
                if item is None:
                    return
                on_progress(*item)

        reader = threading.Thread(target=relay, name="run_tasks-progress", daemon=True)
        reader.start()
        try:
            return _run_pool(partial(_call_reporting, fn, channel), list(enumerate(tasks)),
                             n_proc, on_done, interrupted_by)
        finally:
            channel.put(None)
            reader.join(timeout=10.0)


def _run_pool(fn, tasks, n_proc, on_done, interrupted_by):
    results: list = [None] * len(tasks)
    ctx = multiprocessing.get_context("spawn")
    interrupted = False
    with cf.ProcessPoolExecutor(max_workers=n_proc, mp_context=ctx) as pool:
        futures = {pool.submit(fn, task): i for i, task in enumerate(tasks)}
        pending = set(futures)
        while pending:
            try:
                done, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
            except KeyboardInterrupt:
                # The workers got the Ctrl-C too and are returning their partial runs:
                # no new run starts, the running ones are collected.
                interrupted = True
                for f in pending:
                    f.cancel()
                done, pending = cf.wait(pending, timeout=60.0)
            for f in done:
                i = futures[f]
                if f.cancelled():
                    continue
                try:
                    results[i] = f.result()
                except cf.process.BrokenProcessPool as e:
                    raise RuntimeError(
                        "a worker process ended abruptly (out of memory, killed, or it could "
                        "not start: a script that runs parallel jobs must call them under "
                        "`if __name__ == \"__main__\":`, as multiprocessing's spawn "
                        "re-imports the script)") from e
                if on_done is not None:
                    on_done(i, results[i])
                if (not interrupted and interrupted_by is not None
                        and interrupted_by(results[i])):
                    interrupted = True
                    for g in pending:
                        g.cancel()
            if interrupted and not any(g.running() for g in pending):
                break
    return results, interrupted
