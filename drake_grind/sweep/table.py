"""A sweep's table: one row per set, streamed to a journal as sets finish, written as
Parquet (or CSV) and read back.

The journal ``sweep_rows.jsonl`` is the table's source of truth while a sweep runs: one
JSON line per finished set, written whole and ``fsync``'d as it comes (a sweep killed
mid-line loses that line only, reported with its file and line when read back).
``sweep.parquet`` (``sweep.csv``) is written from it at intervals and at the end,
atomically (a temporary file renamed into place), so it is always a readable table.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import os
from pathlib import Path

import numpy as np

log = logging.getLogger("drake_grind")

__all__ = ["JOURNAL", "SPEC", "TABLE_FORMATS", "TEXT_COLUMNS", "Journal", "flat_row", "write_table",
           "read_table", "table_path", "parquet_available", "OUTCOMES", "classify_outcome"]

JOURNAL = "sweep_rows.jsonl"
SPEC = "sweep.json"
TABLE_FORMATS = ("parquet", "csv")

#: Columns that hold text (also when every row of a table has None there).
TEXT_COLUMNS = ("status", "error", "engine", "worker", "outcome")
#: Why the supervisor stopped a set: the start of its ``stopped: <reason>`` status and the
#: reason the table and the failure map give it.
STOP_REASONS = (("force limit", "force limit"), ("position command", "position command"),
                ("non-finite position command", "position command"),
                ("sensor saturated", "sensor saturated"), ("sensor lost", "sensor lost"),
                ("no contact", "no contact"))
#: Outcome of a set (the failure map's colours), from best to worst. ``unstable`` only for
#: a divergence (a measurement went non-finite); a stop by the supervisor is ``stopped:
#: <reason>`` whatever led to it (an impact above the limit stops a stable loop too).
OUTCOMES = ("settled", "completed", "not settled", "contact lost", "stopped: no contact",
            "stopped: sensor saturated", "stopped: sensor lost", "stopped: position command",
            "stopped: force limit", "stopped", "unstable", "failed")


def parquet_available() -> bool:
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def table_path(out: Path, fmt: str) -> Path:
    return Path(out) / f"sweep.{fmt}"


def classify_outcome(row: dict) -> str:
    """A set's outcome from its row (one of :data:`OUTCOMES`).

    ``failed``: an error (the set could not run). ``stopped: <reason>``: the supervisor
    stopped it, the reason from its status (``force limit``, ``position command``,
    ``sensor saturated``, ``sensor lost``, ``no contact``; ``stopped`` for another).
    ``unstable``: the run diverged (a measurement went non-finite); a sweep's own
    stability verdict comes from a linearisation (:mod:`drake_grind.sweep.stability`),
    not from a stop. ``contact lost``: the force fell to zero after first contact, or
    never touched. ``not settled`` / ``settled``: within the settling band after contact
    and after the step (1-D and arm runs). ``completed``: a job that ended well.
    """
    if row.get("error"):
        return "failed"
    status = str(row.get("status") or "")
    if status.startswith("stopped"):
        reason = status.partition(":")[2].strip()
        for start, name in STOP_REASONS:
            if reason.startswith(start):
                return f"stopped: {name}"
        return "stopped"
    if status.startswith("failed"):
        return "unstable" if "must be finite" in status else "failed"
    if row.get("contact_lost") or (row.get("contact_lost_samples") or 0) > 0:
        return "contact lost"
    if "settling_time_contact_s" in row:
        if row.get("t_first_contact_s") is None:
            return "contact lost"
        stepped = row.get("peak_force_after_step_N") is not None
        settled = row.get("settling_time_contact_s") is not None and (
            not stepped or row.get("settling_time_step_s") is not None)
        return "settled" if settled else "not settled"
    return "completed"


def _plain(v):
    """A JSON- and table-friendly value: NumPy scalars to Python, non-finite to None,
    lists and dicts kept (the table writes them as JSON text)."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, np.ndarray):
        return [_plain(x) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    return v


def flat_row(index: int, values: dict, metrics: dict | None, *, error: str | None = None,
             engine: str, worker: str | None = None, wall_time_s: float | None = None) -> dict:
    """One row: ``set``, the varied values, ``outcome``, ``status``, ``error``, the
    engine, then every metric (nested ones as JSON-ready lists and dicts)."""
    row = {"set": int(index)}
    row.update({k: _plain(v) for k, v in values.items()})
    metrics = {k: _plain(v) for k, v in (metrics or {}).items()}
    row["status"] = metrics.pop("status", None) if error is None else f"error: {error}"
    row["error"] = error
    row["engine"] = engine
    row["worker"] = worker
    row["task_wall_time_s"] = wall_time_s
    for k, v in metrics.items():
        row.setdefault(k, v)
    row["outcome"] = classify_outcome({**row, "error": error})
    return row


class Journal:
    """The append-only journal of finished rows, one JSON object a line.

    Each batch of rows is written as whole lines in one ``os.write`` of the bytes on a
    file opened for appending, then ``fsync``'d: a sweep killed mid-write leaves at
    most a torn last line, never half a row glued to the next (a new batch starts on a
    new line if the file does not end with one). :meth:`read` skips a line it cannot
    decode (torn, not JSON, not UTF-8) and names the file and line in ``problems``.
    """

    def __init__(self, path: Path):
        self.path = Path(path)
        self._fd = None
        #: ``"<file>:<line>: <what>"`` for each line :meth:`read` skipped.
        self.problems: list[str] = []

    def read(self) -> list[dict]:
        """The rows written so far; an undecodable line is skipped and reported (in
        :attr:`problems` and as a warning) with the file and its line number."""
        self.problems = []
        if not self.path.is_file():
            return []
        rows = []
        with open(self.path, "rb") as fh:
            for number, raw in enumerate(fh, start=1):
                if not raw.strip():
                    continue
                try:
                    row = json.loads(raw.decode("utf-8"))
                    if not isinstance(row, dict) or "set" not in row:
                        raise ValueError("not a row (no 'set')")
                except UnicodeDecodeError as e:
                    self._skip(number, f"not UTF-8 (byte {e.start + 1})")
                    continue
                except ValueError as e:  # JSONDecodeError is one
                    torn = not raw.endswith(b"\n")
                    self._skip(number, "torn (the sweep stopped while writing it)" if torn
                               else f"not a JSON row ({e})")
                    continue
                rows.append(row)
        return rows

    def _skip(self, number: int, what: str) -> None:
        msg = f"{self.path}:{number}: {what}; line skipped (its set runs again)"
        self.problems.append(msg)
        log.warning("sweep: %s", msg)

    def append(self, rows) -> None:
        """Write ``rows`` as whole lines and ``fsync`` them."""
        data = "".join(json.dumps(row, allow_nan=False) + "\n" for row in rows).encode()
        if not data:
            return
        if self._fd is None:
            self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
            size = os.fstat(self._fd).st_size
            if size:  # a torn last line from a killed sweep: start on a line of our own
                with open(self.path, "rb") as fh:
                    fh.seek(size - 1)
                    if fh.read(1) != b"\n":
                        data = b"\n" + data
        view = memoryview(data)
        while view:  # os.write may write less than asked (a signal, a full pipe)
            view = view[os.write(self._fd, view):]
        os.fsync(self._fd)

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def _columns(rows: list[dict]) -> tuple[list[str], dict[str, list]]:
    """Column names in first-seen order and their values (missing as None)."""
    names: list[str] = []
    seen = set()
    for row in rows:
        for k in row:
            if k not in seen:
                seen.add(k)
                names.append(k)
    return names, {k: [row.get(k) for row in rows] for k in names}


def _column_kind(values: list, name: str = "") -> str:
    present = [v for v in values if v is not None]
    if name in TEXT_COLUMNS and all(isinstance(v, str) for v in present):
        return "str"
    if not present:
        return "float"
    if all(isinstance(v, bool) for v in present):
        return "bool"
    if all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return "int"
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return "float"
    if all(isinstance(v, str) for v in present):
        return "str"
    return "json"


def write_table(rows: list[dict], out: Path, fmt: str) -> Path:
    """Write the rows (sorted by set) as ``sweep.parquet`` or ``sweep.csv``; returns it."""
    rows = sorted(rows, key=lambda r: r["set"])
    names, cols = _columns(rows)
    path = table_path(out, fmt)
    tmp = path.with_name(path.name + ".tmp")
    if fmt == "parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        arrays = {}
        for k in names:
            kind, vals = _column_kind(cols[k], k), cols[k]
            if kind == "json":
                vals = [None if v is None else json.dumps(v) for v in vals]
                kind = "str"
            typ = {"bool": pa.bool_(), "int": pa.int64(), "float": pa.float64(),
                   "str": pa.string()}[kind]
            arrays[k] = pa.array(vals, type=typ)
        pq.write_table(pa.table(arrays), tmp)
    elif fmt == "csv":
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            for row in rows:
                w.writerow(["" if row.get(k) is None else
                            json.dumps(row[k]) if isinstance(row[k], (list, dict)) else
                            repr(row[k]) if isinstance(row[k], float) else row[k]
                            for k in names])
    else:
        raise ValueError(f"table format must be one of {TABLE_FORMATS}, got {fmt!r}")
    os.replace(tmp, path)
    return path


def _csv_value(text: str):
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    if text[:1] in "[{":
        try:
            return json.loads(text)
        except json.JSONDecodeError:
            pass
    return text


def read_table(path) -> dict[str, np.ndarray]:
    """A sweep's table as columns (NumPy arrays; object arrays for text, lists and
    missing values), from ``sweep.parquet``, ``sweep.csv`` or a sweep's folder."""
    path = Path(path)
    if path.is_dir():
        for fmt in TABLE_FORMATS:
            if table_path(path, fmt).is_file():
                path = table_path(path, fmt)
                break
        else:
            raise ValueError(f"{path}: no sweep.parquet or sweep.csv")
    if path.suffix == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        cols = {name: table.column(name).to_pylist() for name in table.column_names}
        kinds = {f.name: ("str" if pa.types.is_string(f.type) else None)
                 for f in table.schema}
    else:
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.reader(fh)
            names = next(reader)
            data = [[_csv_value(x) for x in line] for line in reader]
        cols = {k: [r[j] for r in data] for j, k in enumerate(names)}
        kinds = {}
    out = {}
    for k, vals in cols.items():
        kind = kinds.get(k) or _column_kind(vals, k)
        has_none = any(v is None for v in vals)
        if kind == "float" or (kind == "int" and has_none):
            out[k] = np.array([np.nan if v is None else float(v) for v in vals])
        elif kind == "int":
            out[k] = np.array(vals, dtype=np.int64)
        elif kind == "bool" and not has_none:
            out[k] = np.array(vals, dtype=bool)
        else:
            arr = np.empty(len(vals), dtype=object)
            arr[:] = vals
            out[k] = arr
    return out
