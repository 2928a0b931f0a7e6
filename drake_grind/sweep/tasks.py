"""What a sweep's worker runs: one set through Drake, from the base scenario and the set's
values, into one table row.

A task builds its own diagram (the cell's robot interface keeps a scratch plant Context,
so diagrams are never shared between tasks or threads) and returns plain data. Its
arguments are the base scenario (a dataclass, pickled), the set's varied values and the
set's index; its result is a row dict. An exception becomes a row with the error. The
only state a worker keeps between tasks is a memo of tool identifications (immutable
results, keyed by every scenario field that can change one), so that a sweep over
controller gains identifies the tool once per worker, not once per set.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import time
import traceback

import yaml

from drake_grind.sweep.design import set_scenario
from drake_grind.sweep.table import flat_row

__all__ = ["run_set", "run_set_task", "identification_key", "JOB_ENGINES"]

#: Scenario keys that cannot change a tool identification (the static poses, the sensor
#: model and the start configuration depend on the rest).
_NOT_IN_IDENTIFICATION = ("name", "description", "duration", "passes", "settle_band",
                          "controller", "safety", "approach", "faults")
_IDENTIFICATIONS: dict[str, object] = {}
_MEMO_SIZE = 8


def identification_key(scenario) -> str:
    """A hash of every field of ``scenario`` that a tool identification may depend on."""
    from drake_grind.scenarios import scenario_to_yaml

    data = yaml.safe_load(scenario_to_yaml(scenario))
    for k in _NOT_IN_IDENTIFICATION:
        data.pop(k, None)
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def _worker() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


#: The job engine (:func:`drake_grind.job.run.run_job`'s ``engine``) of a sweep engine.
JOB_ENGINES = {"drake": "arm", "reduced": "reduced"}


def _run(scenario, engine: str = "drake"):
    """Run one scenario of any kind on a sweep ``engine`` (``drake``; ``reduced`` for a
    job); returns its metrics dict."""
    from drake_grind.config import ArmScenario, JobScenario

    if engine not in JOB_ENGINES or (engine == "reduced"
                                     and not isinstance(scenario, JobScenario)):
        raise ValueError(f"engine {engine!r}: a Drake set runs on 'drake' (any scenario) or "
                         "'reduced' (a job scenario)")

    identified = getattr(getattr(scenario, "compensation", None), "mode", None) == "identified"
    key = identification_key(scenario) if identified else None
    if isinstance(scenario, JobScenario):
        from drake_grind.job.run import run_job

        result = run_job(scenario, identification=_IDENTIFICATIONS.get(key),
                         engine=JOB_ENGINES[engine])
        ident = result.identification
    elif isinstance(scenario, ArmScenario):
        from drake_grind.cell.grinding_cell import MakeGrindingCell
        from drake_grind.cell.simulation import simulate_cell

        cell = MakeGrindingCell(scenario, identification=_IDENTIFICATIONS.get(key))
        result = simulate_cell(scenario, cell=cell)
        ident = cell.identification
    else:
        from drake_grind.line.simulation import simulate_line

        result = simulate_line(scenario)
        ident = None
    if key is not None and ident is not None:
        if len(_IDENTIFICATIONS) >= _MEMO_SIZE:
            _IDENTIFICATIONS.pop(next(iter(_IDENTIFICATIONS)))
        _IDENTIFICATIONS[key] = ident
    return result.metrics


def run_set(base, values: dict, index: int, engine: str = "drake") -> dict:
    """Run set ``index`` (the ``base`` scenario with ``values``) through Drake on
    ``engine`` (``drake``, or ``reduced`` for a job scenario); its row, which records the
    engine.

    Never raises for a set's own failure: an invalid value, a build error (an
    unreachable pose, ...) or a crash is a row whose ``error`` says what happened.
    """
    t0 = time.perf_counter()
    try:
        metrics = _run(set_scenario(base, values), engine)
        error = None
    except (Exception, SystemExit) as e:  # the set fails, the sweep goes on (pydrake
        # raises SystemExit on some internal assertions)
        metrics = None
        last = traceback.format_exception_only(type(e), e)[-1].strip()
        error = last.splitlines()[0] if last else type(e).__name__
    return flat_row(index, values, metrics, error=error, engine=engine, worker=_worker(),
                    wall_time_s=time.perf_counter() - t0)


def run_set_task(task: tuple) -> dict:
    """:func:`run_set` of one ``(base, values, index, engine)`` tuple (for
    :func:`drake_grind.parallel.run_tasks`)."""
    from drake_grind.parallel import task_was_interrupted

    base, values, index, engine = task
    row = run_set(base, values, index, engine)
    if task_was_interrupted():  # cut short (perhaps reported as another error): no row
        row["status"] = f"interrupted: {row.get('status')}"
    return row
