"""Running a sweep: the batched 1-D engine in-process, or one Drake run per set as a task
on Dask (a ``LocalCluster`` of the machine's cores, or a cluster at ``--scheduler``) or,
without Dask, on local processes; rows stream into the table as sets finish.

Design, in a few lines (also in the README):

* Task granularity: one Drake set per task (a cell or job run costs seconds to minutes,
  far more than a task's overhead of ~1 ms); the batch engine runs chunks of ~2k sets
  in the calling process (10,000 sets take seconds).
* What is serialised: to a worker, the base scenario (a dataclass, ~2 KB pickled), the
  set's varied values and its index; back, one row (a dict of scalars, the event log
  as a list). Nothing else is shared: each task builds its own diagram.
* What a worker needs: the same ``drake_grind`` (and Drake) installed, and any file the
  scenario names (``workpiece.grid_file``) at the same path. No shared file system: the
  rows come back through the scheduler and only this process writes the table.
* A failed set is a row with its ``error``; an interrupted sweep keeps its rows
  (``sweep_rows.jsonl``, flushed per set) and ``--resume`` runs only the sets without one.
"""

from __future__ import annotations

import dataclasses as dc
import datetime
import json
import logging
import os
import time
import uuid
from collections.abc import Callable
from pathlib import Path

from drake_grind.outputs import atomic_write_text
from drake_grind.sweep.budget import (
    CHECK_SECONDS_PER_SET,
    SweepBudget,
    SweepLimits,
    available_memory_bytes,
    check_budget,
    design_size,
    estimate_budget,
    format_duration,
)
from drake_grind.sweep.design import Vary, make_design, validate_sets
from drake_grind.sweep.table import (
    JOURNAL,
    SPEC,
    Journal,
    flat_row,
    parquet_available,
    write_table,
)

__all__ = ["SweepSpec", "SweepPlan", "SweepOutcome", "plan_sweep", "prepare_sweep_dir",
           "check_placement", "fingerprint_differences",
           "run_sweep", "batch_rows", "ENGINES", "EXECUTORS", "dask_available", "default_workers"]

log = logging.getLogger("drake_grind")

#: ``batch``: the vectorised 1-D loop in this process; ``drake``: one Drake run per set (a
#: job through the arm); ``reduced``: one job a set on the reduced job engine (the TCP on
#: its corrected path, no arm dynamics: :func:`drake_grind.job.run.run_job`'s
#: ``engine="reduced"``), job scenarios only.
ENGINES = ("batch", "drake", "reduced")
EXECUTORS = ("auto", "dask", "processes")
#: Sets the batch engine runs between two rows-to-the-table (and interrupt checks).
BATCH_STEP = 2048


def dask_available() -> bool:
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        return False
    return True


def default_workers() -> int:
    """The machine's cores (those this process may use)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


@dc.dataclass
class SweepSpec:
    """What to sweep, as the command line gives it.

    Attributes
    ----------
    scenario : str
        Shipped scenario name or YAML path (the base).
    overrides : list of str
        ``--set dotted.key=value`` applied to the base.
    varies : list of str
        ``--vary`` items (:class:`~drake_grind.sweep.design.Vary`).
    samples : int, optional
        Sample this many sets instead of the full grid.
    sampling : str
        ``lhs`` (Latin hypercube) or ``random``.
    seed : int
        Seed of the sampling.
    engine : str, optional
        ``batch``, ``drake`` or ``reduced`` (:data:`ENGINES`; default: ``batch`` for 1-D
        scenarios, else ``drake``).
    """

    scenario: str
    overrides: list = dc.field(default_factory=list)
    varies: list = dc.field(default_factory=list)
    samples: int | None = None
    sampling: str = "lhs"
    seed: int = 0
    engine: str | None = None


@dc.dataclass
class SweepPlan:
    """A checked sweep: the base scenario, its kind, the engine and every set's values."""

    spec: SweepSpec
    base: object
    kind: str
    engine: str
    varies: list
    design: dict
    budget: SweepBudget | None = None

    @property
    def size(self) -> int:
        return len(next(iter(self.design.values())))

    @property
    def keys(self) -> list[str]:
        return list(self.design)

    def values(self, i: int) -> dict:
        return {k: v[i] for k, v in self.design.items()}

    def fingerprint(self) -> dict:
        """What must match for ``--resume`` to continue a sweep."""
        from drake_grind.scenarios import scenario_to_yaml

        return {"scenario_yaml": scenario_to_yaml(self.base), "vary": list(self.spec.varies),
                "samples": self.spec.samples,
                "sampling": self.spec.sampling if self.spec.samples else None,
                "seed": self.spec.seed if self.spec.samples else None, "engine": self.engine,
                "sets": self.size}


def check_placement(engine: str, *, scheduler: str | None = None,
                    executor: str = "auto") -> None:
    """Refuse a cluster or an executor for the batch engine, which runs in this process
    (they would be ignored)."""
    if engine != "batch":
        return
    if scheduler:
        raise ValueError(f"--scheduler {scheduler}: the batch engine runs every set in this "
                         "process, not on a cluster; drop --scheduler, or give --engine "
                         "drake to run one Drake set a task there")
    if executor not in (None, "auto"):
        raise ValueError(f"--executor {executor}: the batch engine runs every set in this "
                         "process; drop --executor, or give --engine drake")


def plan_sweep(spec: SweepSpec, *, yes: bool = False, workers: int | None = None,
               scheduler: str | None = None, executor: str = "auto",
               limits: SweepLimits | None = None) -> SweepPlan:
    """Load the base scenario, size the sweep, make the design and check every set
    (before anything runs).

    The number of sets comes from the ``--vary`` items arithmetically and, with the
    estimated time, memory and row storage (:mod:`drake_grind.sweep.budget`), is checked
    against ``limits`` before any value is made: above ``max_sets`` or the memory bound
    the sweep is refused, above a confirmation threshold it needs ``yes``.

    Raises
    ------
    ValueError
        A bad input, naming the key and the first offending set, or the bound exceeded
        (:class:`~drake_grind.sweep.budget.SweepTooLarge`).
    """
    from drake_grind.scenarios import load_scenario, scenario_kind

    limits = limits or SweepLimits()
    base = load_scenario(spec.scenario, spec.overrides)
    kind = scenario_kind(base)
    engine = spec.engine or ("batch" if kind == "line" else "drake")
    if engine not in ENGINES:
        raise ValueError(f"--engine must be one of {ENGINES}, got {engine!r}")
    if engine == "batch" and kind != "line":
        raise ValueError(f"--engine batch runs 1-D scenarios only; '{spec.scenario}' is an "
                         f"{kind} scenario: use --engine drake")
    if engine == "reduced" and kind != "job":
        article = "an" if kind[:1] in "aeiou" else "a"
        raise ValueError(f"--engine reduced runs job scenarios only (the grinding job without "
                         f"the arm's dynamics); '{spec.scenario}' is {article} {kind} scenario: "
                         "use --engine drake")
    check_placement(engine, scheduler=scheduler, executor=executor)
    if workers is not None and workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    varies = [Vary.parse(v) for v in spec.varies]
    if not varies:
        raise ValueError("a sweep needs at least one --vary key=...")
    n = design_size(varies, spec.samples)
    budget = estimate_budget(n, len(varies), kind=kind, engine=engine,
                             duration_s=getattr(base, "duration", None),
                             workers=workers or default_workers())
    check_budget(budget, limits, yes=yes, memory_available=available_memory_bytes())
    slow = budget.sets >= 100_000  # building and checking take seconds: say so
    (log.info if slow else log.debug)("sweep: %s; building the design", budget.describe())
    design = make_design(type(base), varies, samples=spec.samples, method=spec.sampling,
                         seed=spec.seed, max_sets=limits.max_sets)
    if slow:
        log.info("sweep: checking every set (about %s)",
                 format_duration(n * CHECK_SECONDS_PER_SET))
    if engine == "batch":
        from drake_grind.line.batch import LineBatch

        LineBatch(base, design).validate()
    else:
        validate_sets(base, design)
    return SweepPlan(spec=spec, base=base, kind=kind, engine=engine, varies=varies,
                     design=design, budget=budget)


def prepare_sweep_dir(out, plan: SweepPlan, *, resume: bool = False,
                      overwrite: bool = False) -> Path:
    """Check the destination before anything runs. A new sweep: the folder is checked
    (and emptied of a previous run with ``overwrite``) by
    :func:`drake_grind.results.prepare_output_dir`. ``resume``: the folder must hold a
    sweep of the same scenario, keys, values and engine."""
    from drake_grind.results import OutputDirError, prepare_output_dir

    out = Path(out)
    if not resume:
        return prepare_output_dir(out, overwrite=overwrite)
    spec_file = out / SPEC
    if not spec_file.is_file():
        raise OutputDirError(f"--resume: {out} holds no sweep ({SPEC} missing); run it "
                             "without --resume first")
    try:
        stored = json.loads(spec_file.read_text())["fingerprint"]
    except (ValueError, KeyError):
        raise OutputDirError(f"--resume: {spec_file} is not a sweep's description") from None
    differs = fingerprint_differences(stored, plan.fingerprint())
    if differs:
        raise OutputDirError(f"--resume: the sweep in {out} was made with a different "
                             f"design ({'; '.join(differs)}); resume it with the same "
                             "command line, or choose another --out")
    try:
        probe = out / ".drake_grind_write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise OutputDirError(f"--out {out}: cannot be written ({e.strerror})") from None
    return out


def _yaml_difference(old: str, new: str) -> list[str]:
    """The scenario keys whose values differ between two scenario YAML texts."""
    import yaml

    def flat(d, prefix=""):
        if isinstance(d, dict):
            out = {}
            for k, v in d.items():
                out.update(flat(v, f"{prefix}{k}."))
            return out
        return {prefix[:-1]: d}

    try:
        a, b = flat(yaml.safe_load(old) or {}), flat(yaml.safe_load(new) or {})
    except yaml.YAMLError:
        return ["the scenario"]
    return [f"{k}: {a.get(k)!r} there, {b.get(k)!r} now" for k in sorted(set(a) | set(b))
            if a.get(k) != b.get(k)]


def fingerprint_differences(stored: dict, current: dict) -> list[str]:
    """What differs between a stored sweep's fingerprint and this one's, one phrase an
    item (a scenario key with both values, ``--vary`` items, the engine, ...)."""
    out = []
    for key in current:
        old, new = stored.get(key), current[key]
        if old == new:
            continue
        if key == "scenario_yaml":
            out += _yaml_difference(old or "", new) or ["the scenario"]
        elif key == "vary":
            out.append(f"--vary {' '.join(old or [])!r} there, {' '.join(new)!r} now")
        else:
            out.append(f"{key} {old!r} there, {new!r} now")
    return out


@dc.dataclass
class SweepOutcome:
    """How a sweep ended: its rows (this run's and resumed ones), counts, files."""

    out: Path
    rows: list
    total: int
    done: int
    failed: int
    resumed: int
    interrupted: bool
    executor: str
    wall_time_s: float
    table: Path | None = None
    plots: list = dc.field(default_factory=list)
    message: str | None = None


class _Stream:
    """Rows into the journal, the counters and, now and then, the table."""

    def __init__(self, out: Path, fmt: str, total: int, previous: list,
                 progress: Callable[[int, int, int], None] | None, table_every_s: float):
        self.out, self.fmt, self.total = out, fmt, total
        self.rows = list(previous)
        self.journal = Journal(out / JOURNAL)
        self.progress = progress
        self.every = table_every_s
        self.last_table = time.perf_counter()
        self.done = len(previous)
        self.failed = sum(1 for r in previous if r.get("error"))
        self.table = None
        self._report()

    def _report(self):
        if self.progress is not None:
            self.progress(self.done, self.failed, self.total)

    def add(self, rows: list[dict]) -> None:
        self.journal.append(rows)
        self.rows += rows
        self.done += len(rows)
        self.failed += sum(1 for r in rows if r.get("error"))
        self._report()
        if time.perf_counter() - self.last_table >= self.every:
            self.write()

    def write(self) -> Path | None:
        self.last_table = time.perf_counter()
        if self.rows:
            self.table = write_table(self.rows, self.out, self.fmt)
        return self.table

    def close(self):
        self.journal.close()


def _write_spec(out: Path, plan: SweepPlan, fmt: str) -> None:
    from drake_grind.results import provenance

    info = {"fingerprint": plan.fingerprint(), "kind": plan.kind, "engine": plan.engine,
            "keys": plan.keys,
            "table": f"sweep.{fmt}", "provenance": provenance(plan.base),
            "created_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
            "completed": False, "status": "running"}
    atomic_write_text(out / SPEC, json.dumps(info, indent=2) + "\n", fsync=True)


def _mark_spec(out: Path, completed: bool, status: str) -> None:
    """Say in ``sweep.json`` whether every set has its row (``completed``) and why not: a
    sweep killed before this line still reads ``"completed": false``."""
    try:
        info = json.loads((out / SPEC).read_text())
    except (OSError, ValueError):
        return  # no description to update (a damaged folder): the table says the rest
    info.update(completed=completed, status=status)
    atomic_write_text(out / SPEC, json.dumps(info, indent=2) + "\n", fsync=True)


def _run_batch(plan: SweepPlan, todo: list[int], stream: _Stream) -> None:
    import numpy as np

    from drake_grind.line.batch import LineBatch, simulate_line_batch

    columns = {k: np.asarray(v, dtype=object if isinstance(v[0], str) else None)
               for k, v in plan.design.items()}
    for start in range(0, len(todo), BATCH_STEP):
        idx = np.asarray(todo[start:start + BATCH_STEP])
        sub = LineBatch(plan.base, {k: v[idx] for k, v in columns.items()})
        result = simulate_line_batch(sub, validate=False)
        stream.add([flat_row(int(i), plan.values(int(i)), result.metrics(j), engine="batch",
                             worker="batch", wall_time_s=result.wall_time_s / idx.size)
                    for j, i in enumerate(idx)])


def batch_rows(result) -> list[dict]:
    """The table rows of a :class:`~drake_grind.line.batch.LineBatchResult` (its varied
    values, every metric and the outcome), e.g. for a batch built with derived values."""
    share = result.wall_time_s / max(result.size, 1)
    return [flat_row(i, result.batch.set_values(i), result.metrics(i), engine="batch",
                     worker="batch", wall_time_s=share) for i in range(result.size)]


def _lost_row(plan: SweepPlan, i: int, error: str) -> dict:
    return flat_row(i, plan.values(i), None, error=error, engine=plan.engine)


def _run_dask(plan, todo, stream, *, scheduler, workers) -> None:
    from dask.distributed import Client, LocalCluster, as_completed

    from drake_grind.sweep.tasks import run_set

    quiet = logging.getLogger("distributed")
    level = quiet.level
    if not log.isEnabledFor(logging.DEBUG):  # the scheduler's INFO lines only with -v
        quiet.setLevel(logging.WARNING)
    cluster = None
    if scheduler:
        client = Client(scheduler, timeout="30s")
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0",  # any free port: None still binds
                               # 8787 and warns when another cluster has it
                               silence_logs=logging.ERROR)
        client = Client(cluster)
    futures = {}
    token = uuid.uuid4().hex[:12]  # two sweeps on one scheduler never share a key
    try:
        for i in todo:
            fut = client.submit(run_set, plan.base, plan.values(i), i, plan.engine,
                                pure=False,
                                key=f"drake-grind-set-{token}-{i}")
            futures[fut] = i
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                row = fut.result()
            except Exception as e:  # the worker died with it (KilledWorker, ...)
                row = _lost_row(plan, i, f"task lost: {type(e).__name__}: {e}")
            if _is_interrupted(row):
                continue
            stream.add([row])
    finally:
        client.cancel(list(futures))
        if not log.isEnabledFor(logging.DEBUG):  # every row is in: a worker too slow to stop
            quiet.setLevel(logging.ERROR)       # (a loaded machine) is killed, not news
        client.close()
        if cluster is not None:
            cluster.close()
        quiet.setLevel(level)


def _is_interrupted(row) -> bool:
    return str((row or {}).get("status", "")).startswith("interrupted")


def _run_processes(plan, todo, stream, *, workers) -> None:
    """The Drake sets on local processes (:func:`drake_grind.parallel.run_tasks`: a
    Ctrl-C stops within its grace, no worker outlives this process); a set a Ctrl-C cut
    short leaves no row (``--resume`` runs it again)."""
    from drake_grind.parallel import run_tasks
    from drake_grind.sweep.tasks import run_set_task

    def done(_, row):
        if row is not None and not _is_interrupted(row):
            stream.add([row])

    tasks = [(plan.base, plan.values(i), i, plan.engine) for i in todo]
    _, interrupted = run_tasks(run_set_task, tasks, jobs=workers, on_done=done)
    if interrupted:
        raise KeyboardInterrupt


def run_sweep(plan: SweepPlan, out, *, executor: str = "auto", scheduler: str | None = None,
              workers: int | None = None, resume: bool = False, fmt: str | None = None,
              progress: Callable[[int, int, int], None] | None = None,
              metrics: list[str] | None = None, plots: bool = True,
              table_every_s: float = 30.0) -> SweepOutcome:
    """Run a planned sweep into ``out`` (checked with :func:`prepare_sweep_dir` first).

    Parameters
    ----------
    plan : SweepPlan
        From :func:`plan_sweep`.
    out : path
        The sweep's folder: ``sweep.parquet`` (or ``.csv``), ``sweep_rows.jsonl``,
        ``sweep.json``, ``heatmap.png``, ``failure_map.png``.
    executor : str
        ``auto`` (Dask if installed, else local processes), ``dask`` or ``processes``;
        for the Drake engines (``drake``, ``reduced``) only.
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://host:8786``).
    workers : int, optional
        Local workers (default: the machine's cores).
    resume : bool
        Keep the rows already in ``out`` and run only the other sets.
    fmt : str, optional
        ``parquet`` (default when pyarrow is installed) or ``csv``.
    progress : callable, optional
        Called with ``(done, failed, total)`` as rows arrive.
    metrics : list of str, optional
        Metrics shown in ``heatmap.png`` (default: by scenario kind).

    Returns
    -------
    SweepOutcome
        ``interrupted`` if Ctrl-C stopped it (the finished rows are in the table).

    Notes
    -----
    Local workers are started with ``spawn``: a script that calls this must do so under
    ``if __name__ == "__main__":`` (the command line and notebooks need nothing).
    """
    out = Path(out)
    t0 = time.perf_counter()
    if fmt is None:
        fmt = "parquet" if parquet_available() else "csv"
        if fmt == "csv":
            log.info("sweep: pyarrow is not installed, so the table is sweep.csv "
                     "(pip install pyarrow, or the [parquet] extra, for sweep.parquet)")
    elif fmt == "parquet" and not parquet_available():
        raise ValueError("--format parquet needs pyarrow (pip install pyarrow, or the "
                         "[parquet] extra); --format csv needs nothing")
    if executor not in EXECUTORS:
        raise ValueError(f"--executor must be one of {EXECUTORS}, got {executor!r}")
    check_placement(plan.engine, scheduler=scheduler, executor=executor)
    if plan.engine != "batch":
        if scheduler or executor == "dask":
            if not dask_available():
                raise ValueError("--scheduler and --executor dask need Dask: pip install -e "
                                 "'.[dask]' (or pip install 'dask[distributed]')")
            executor = "dask"
        elif executor == "auto":
            executor = "dask" if dask_available() else "processes"
    if workers is not None and workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    workers = workers or default_workers()
    previous = []
    if resume:
        known = set(range(plan.size))
        previous = [r for r in Journal(out / JOURNAL).read() if r.get("set") in known]
        seen = {}
        for r in previous:  # a set resumed twice: its last row
            seen[r["set"]] = r
        previous = list(seen.values())
    else:
        _write_spec(out, plan, fmt)
    done_sets = {r["set"] for r in previous}
    todo = [i for i in range(plan.size) if i not in done_sets]
    if resume:
        log.info("sweep: resuming, %d of %d sets already done", len(done_sets), plan.size)
    stream = _Stream(out, fmt, plan.size, previous, progress, table_every_s)
    interrupted, message = False, None
    if plan.engine == "batch":
        label = "batch engine, in-process"
    elif executor == "dask":
        label = f"dask at {scheduler}" if scheduler else \
            f"dask LocalCluster, {workers} workers"
    else:
        n_proc = min(workers, len(todo))
        label = f"local processes, {n_proc} workers" if n_proc > 1 else "this process"
    try:
        if todo:
            log.info("sweep: %d sets on %s", len(todo), label)
            if plan.engine == "batch":
                _run_batch(plan, todo, stream)
            elif executor == "dask":
                _run_dask(plan, todo, stream, scheduler=scheduler, workers=workers)
            else:
                _run_processes(plan, todo, stream, workers=workers)
    except KeyboardInterrupt:
        interrupted, message = True, "interrupted"
    except RuntimeError as e:
        interrupted, message = True, str(e)
    finally:
        stream.close()
    table = stream.write()
    complete = not interrupted and stream.done == plan.size
    _mark_spec(out, complete, "completed" if complete else
               f"incomplete: {stream.done} of {plan.size} sets ({message or 'not run'})")
    files = []
    if plots and stream.rows:
        from drake_grind.sweep.plots import write_sweep_plots

        files = write_sweep_plots(stream.rows, plan, out, metrics=metrics)
    return SweepOutcome(out=out, rows=sorted(stream.rows, key=lambda r: r["set"]),
                        total=plan.size, done=stream.done, failed=stream.failed,
                        resumed=len(previous), interrupted=interrupted, executor=label,
                        wall_time_s=time.perf_counter() - t0, table=table, plots=files,
                        message=message)
