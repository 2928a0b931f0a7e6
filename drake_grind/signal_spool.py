"""Logged signals moved out of Drake's loggers into files while a run advances.

A ``VectorLogSink`` keeps every sample in memory, so a long job grows by its logs: 20
passes of the blade patch logged 31 MB a pass. A :class:`SignalSpool` empties a group of
loggers into one binary file per signal each time the run stops between chunks
(:func:`drake_grind.running.advance_keeping_partial`'s ``on_stop``), so the memory a run
holds does not grow with its length; afterwards :meth:`SignalSpool.arrays` maps the files
back as read-only arrays, sample by sample as the loggers had them.
"""

from __future__ import annotations

import shutil
import tempfile
import weakref
from pathlib import Path

import numpy as np

__all__ = ["SignalSpool"]


class SignalSpool:
    """Groups of loggers drained into files, one ``float64`` file per signal.

    Parameters
    ----------
    groups : dict
        ``{time_name: {signal_name: VectorLogSink}}``: the loggers of a group sample at
        the same instants (same period), whose times are stored once as ``time_name``.
    derived : dict, optional
        ``{name: (time_name, fn)}``: signals that are functions of time alone, spooled with
        the group of ``time_name`` as ``fn(times)`` of each drained chunk (an array of
        ``(n,)`` or ``(n, k)``) instead of being logged every step.
    directory : path, optional
        Where the files go. Default: a new temporary folder, removed when the spool is
        garbage-collected; arrays already mapped from it stay valid (the system frees a
        removed file when its last mapping closes), so keep the spool with them only
        where files cannot be removed while mapped.
    """

    def __init__(self, groups: dict, directory: str | Path | None = None, *,
                 derived: dict | None = None):
        self._groups = {t: dict(sinks) for t, sinks in groups.items()}
        self._derived = dict(derived or {})
        for name, (t_name, _) in self._derived.items():
            if t_name not in self._groups:
                raise ValueError(f"derived signal {name!r}: no group {t_name!r}")
        names = ([t for t in self._groups] + [n for g in self._groups.values() for n in g]
                 + list(self._derived))
        if len(set(names)) != len(names):
            raise ValueError(f"signal names must be unique across groups, got {names}")
        if directory is None:
            self.directory = Path(tempfile.mkdtemp(prefix="drake_grind_signals_"))
            self._cleanup = weakref.finalize(self, shutil.rmtree, self.directory, True)
        else:
            self.directory = Path(directory)
            self.directory.mkdir(parents=True, exist_ok=True)
            self._cleanup = None
        self._width = {}
        self._count = dict.fromkeys(self._groups, 0)
        for t, sinks in self._groups.items():
            self._width[t] = 1
            (self.directory / f"{t}.f64").write_bytes(b"")
            for name, sink in sinks.items():
                (self.directory / f"{name}.f64").write_bytes(b"")
                self._width[name] = sink.get_input_port().size()
        for name, (_, fn) in self._derived.items():
            (self.directory / f"{name}.f64").write_bytes(b"")
            rows = np.asarray(fn(np.zeros(0)))
            self._width[name] = 1 if rows.ndim == 1 else rows.shape[1]

    def drain(self, context) -> int:
        """Append the loggers' samples to the files and empty the loggers.

        ``context`` is the root context of the diagram that holds the loggers. Returns
        the number of samples moved (all groups). The loggers of a group sample together;
        should one hold more samples than another, only the common count is kept.
        """
        moved = 0
        for t_name, sinks in self._groups.items():
            if not sinks:
                continue
            logs = {n: s.FindMutableLog(context) for n, s in sinks.items()}
            n = min(log.num_samples() for log in logs.values())
            if n:
                first = next(iter(logs.values()))
                times = np.array(first.sample_times()[:n], dtype=np.float64)
                self._append(t_name, times)
                for name, log in logs.items():
                    self._append(name, log.data()[:, :n].T)
                for name, (group, fn) in self._derived.items():
                    if group == t_name:
                        self._append(name, np.asarray(fn(times), dtype=np.float64))
                self._count[t_name] += n
                moved += n
            for log in logs.values():
                log.Clear()
        return moved

    def _append(self, name: str, rows: np.ndarray) -> None:
        width = 1 if rows.ndim == 1 else rows.shape[1]
        if self._width[name] != width:
            raise ValueError(f"signal {name!r} changed width from {self._width[name]} to {width}")
        with open(self.directory / f"{name}.f64", "ab") as f:
            np.ascontiguousarray(rows, dtype=np.float64).tofile(f)

    def samples(self, time_name: str) -> int:
        """Samples spooled so far in the group of ``time_name``."""
        return self._count[time_name]

    def arrays(self) -> dict[str, np.ndarray]:
        """Every spooled signal, read-only: times as ``(N,)``, a signal of width ``k`` as
        ``(N,)`` if ``k == 1`` else ``(N, k)``, in the file order (time first in each group)."""
        out = {}
        for t_name, sinks in self._groups.items():
            n = self._count[t_name]
            out[t_name] = self._map(t_name, n, 1)
            for name in [*sinks, *(d for d, (g, _) in self._derived.items() if g == t_name)]:
                out[name] = self._map(name, n, self._width[name])
        return out

    def _map(self, name: str, n: int, width: int) -> np.ndarray:
        if n == 0:
            return np.zeros((0,) if width == 1 else (0, width))
        a = np.memmap(self.directory / f"{name}.f64", dtype=np.float64, mode="r",
                      shape=(n,) if width == 1 else (n, width))
        return a.view(np.ndarray)  # a plain (read-only) array over the mapping
