"""How big a sweep is, worked out from its ``--vary`` items before anything is built.

A grid's size is the product of its items' lengths (a range's ``num``, a list's length)
and a sampled design's is ``--samples``: arithmetic on the specification, so a typo such
as ``k_e=1e4:4e4:1000000000`` is refused in microseconds instead of allocating 8 GB of
values first. From the size, the engine and the base scenario's duration come rough
estimates of the wall time, the memory the design and its rows take in this process and
the rows' storage on disk; :func:`check_budget` refuses a sweep above the hard limits and
asks for ``--yes`` above the confirmation thresholds.

The per-set costs are measured on this project's 2-core test machine
(``benchmarks/bench_sweep.py``, README "Sweeps") and rounded up: they are orders of
magnitude to decide whether to start, not a promise.
"""

from __future__ import annotations

import dataclasses as dc

__all__ = ["SweepBudget", "SweepLimits", "design_size", "estimate_budget", "check_budget",
           "SweepTooLarge", "available_memory_bytes", "format_bytes", "format_duration"]

#: Wall time (s) a set costs per simulated second: the batch engine per set (192 us for
#: 0.7 s, rounded up), and one Drake run by scenario kind (a 1-D set 73 ms for 0.7 s).
SECONDS_PER_SIMULATED_S = {("batch", "line"): 4e-4, ("drake", "line"): 0.15,
                           ("drake", "arm"): 8.0}
#: A job has no fixed duration (its path sets it): one set of a small patch (s).
JOB_SECONDS_PER_SET = 60.0
#: The check of one set with the scenario's ``validate()`` before the sweep starts (s;
#: measured 45 us a set for a 10^6-set 1-D grid on the loaded test machine).
CHECK_SECONDS_PER_SET = 5e-5
#: One row in this process (a dict of ~40 scalars, measured 1.3 KB for a 1-D set) and in
#: the journal (JSON, measured 0.97 KB), by scenario kind (arm and job rows carry more
#: metrics and the event log).
ROW_MEMORY_BYTES = {"line": 1500, "arm": 3000, "job": 6000}
ROW_JOURNAL_BYTES = {"line": 1000, "arm": 2000, "job": 4000}
#: One varied value of the design held in this process (a Python float and its slot).
VALUE_BYTES = 32


class SweepTooLarge(ValueError):
    """A sweep above a limit (a bad input: exit status 2)."""


@dc.dataclass(frozen=True)
class SweepLimits:
    """The bounds a sweep is checked against before it is built.

    Attributes
    ----------
    max_sets : int
        Refused above this many sets (a typo in a grid should not mean 10^9 runs).
    confirm_sets : int
        Above this many sets ``--yes`` is needed.
    confirm_time_s : float
        Above this estimated wall time (s) ``--yes`` is needed.
    confirm_storage_bytes : float
        Above this estimated row storage on disk (bytes) ``--yes`` is needed.
    memory_fraction : float
        Refused when the estimated memory exceeds this fraction of the memory available
        now (``MemAvailable``), ``--yes`` or not.
    """

    max_sets: int = 10_000_000
    confirm_sets: int = 1_000_000
    confirm_time_s: float = 4 * 3600.0
    confirm_storage_bytes: float = 2e9
    memory_fraction: float = 0.5


@dc.dataclass(frozen=True)
class SweepBudget:
    """What a sweep will cost, estimated from its specification.

    Attributes
    ----------
    sets : int
        Number of sets.
    time_s : float
        Estimated wall time (s): the check of every set plus the runs on ``workers``.
    memory_bytes : float
        Estimated memory of the design and the rows kept in this process (bytes).
    storage_bytes : float
        Estimated size of the journal ``sweep_rows.jsonl`` (bytes; the table is smaller).
    """

    sets: int
    time_s: float
    memory_bytes: float
    storage_bytes: float

    def describe(self) -> str:
        return (f"{self.sets:,} sets, about {format_duration(self.time_s)}, "
                f"{format_bytes(self.memory_bytes)} of memory and "
                f"{format_bytes(self.storage_bytes)} of rows on disk")


def design_size(varies, samples: int | None = None) -> int:
    """The number of sets of ``varies`` (:class:`~drake_grind.sweep.design.Vary`):
    ``samples`` if given, else the product of the items' lengths, without building any.

    Raises
    ------
    ValueError
        A grid range without its ``num``, or ``samples`` below 1.
    """
    if samples is not None:
        if samples < 1:
            raise ValueError(f"--samples must be >= 1, got {samples}")
        return int(samples)
    n = 1
    for v in varies:
        n *= v.count()
    return n


def format_duration(seconds: float) -> str:
    if seconds < 60:
        return f"{seconds:.0f} s" if seconds >= 1 else "under 1 s"
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    if seconds < 86400 * 2:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:.0f} days"


def format_bytes(n: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{n:.0f} B"


def estimate_budget(sets: int, n_keys: int, *, kind: str, engine: str,
                    duration_s: float | None, workers: int = 1) -> SweepBudget:
    """Rough cost of a sweep of ``sets`` sets over ``n_keys`` keys.

    Parameters
    ----------
    sets, n_keys : int
        The design's size and number of varied keys.
    kind : str
        ``line``, ``arm`` or ``job``.
    engine : str
        ``batch`` (in this process) or ``drake`` (one run per set on ``workers``).
    duration_s : float or None
        Simulated time of one set (s); None for a job (:data:`JOB_SECONDS_PER_SET`).
    workers : int
        Processes the Drake sets share (the batch engine uses one).
    """
    if duration_s is None:
        per_set = JOB_SECONDS_PER_SET
    else:
        per_set = SECONDS_PER_SIMULATED_S.get((engine, kind), 8.0) * max(duration_s, 0.0)
    parallel = 1 if engine == "batch" else max(int(workers), 1)
    time_s = sets * CHECK_SECONDS_PER_SET + sets * per_set / parallel
    memory = sets * (n_keys * VALUE_BYTES + ROW_MEMORY_BYTES.get(kind, 6000))
    storage = sets * ROW_JOURNAL_BYTES.get(kind, 4000)
    return SweepBudget(sets=int(sets), time_s=float(time_s), memory_bytes=float(memory),
                       storage_bytes=float(storage))


def available_memory_bytes() -> float | None:
    """``MemAvailable`` of ``/proc/meminfo`` (bytes), None where there is none."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        return None
    return None


def check_budget(budget: SweepBudget, limits: SweepLimits = SweepLimits(), *,
                 yes: bool = False, memory_available: float | None = None) -> None:
    """Refuse a sweep above ``limits`` (one line naming the bound), or one above a
    confirmation threshold without ``yes``.

    A bound is inclusive: exactly ``max_sets`` sets run, one more is refused; exactly
    ``confirm_sets`` needs no ``--yes``, one more does (likewise time and storage).

    Raises
    ------
    SweepTooLarge
        With the size, the estimates and what to change.
    """
    what = budget.describe()
    if budget.sets > limits.max_sets:
        raise SweepTooLarge(f"the sweep has {budget.sets:,} sets, more than the limit of "
                            f"{limits.max_sets:,}; use fewer values or --samples N")
    if memory_available is not None and \
            budget.memory_bytes > limits.memory_fraction * memory_available:
        raise SweepTooLarge(
            f"the sweep ({what}) needs more than {limits.memory_fraction:.0%} of the "
            f"{format_bytes(memory_available)} of memory available; use fewer sets")
    if yes:
        return
    over = []
    if budget.sets > limits.confirm_sets:
        over.append(f"more than {limits.confirm_sets:,} sets")
    if budget.time_s > limits.confirm_time_s:
        over.append(f"longer than {format_duration(limits.confirm_time_s)}")
    if budget.storage_bytes > limits.confirm_storage_bytes:
        over.append(f"more than {format_bytes(limits.confirm_storage_bytes)} of rows")
    if over:
        raise SweepTooLarge(f"the sweep is large ({what}: {', '.join(over)}); give --yes "
                            "to run it, or use fewer values or --samples N")

