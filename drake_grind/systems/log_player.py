"""Plays a recorded log into a diagram."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

__all__ = ["LogPlayer"]


class LogPlayer(LeafSystem):
    """The samples of a recorded log as outputs, held from one sample to the next.

    .. pydrake_system::

        name: LogPlayer
        output_ports:
        - <one port per signal>
        - sample_counter

    At time ``t`` every output is the log's row ``k(t)``, the latest sample at or before
    ``t`` (a zero-order hold; a sample time within ``1e-6`` of the shortest sample
    spacing counts as reached, so that ``t = k T`` plays row ``k`` whatever the rounding
    of the recorded stamps)::

        k(t)             = max { i : t_i <= t + tol }     (0 before the first sample)
        <signal>(t)      = samples[signal][k(t)]
        sample_counter   = k(t)                            (a new sample: a new count)

    Stateless; the outputs depend on time only.

    Parameters
    ----------
    times : array_like (N,)
        Strictly increasing sample times, s.
    signals : dict of str to array_like (N,) or (N, k)
        The recorded values, SI units.
    """

    def __init__(self, times, signals: dict):
        super().__init__()
        t = np.asarray(times, dtype=float)
        if t.ndim != 1 or t.size < 2 or not np.all(np.diff(t) > 0):
            raise ValueError("LogPlayer: times must be a strictly increasing (N,) array, N >= 2")
        self._t = t
        self._tol = 1e-6 * float(np.min(np.diff(t)))
        self._data = {}
        for name, v in signals.items():
            a = np.asarray(v, dtype=float).reshape(t.size, -1)
            self._data[name] = a
            self.DeclareVectorOutputPort(
                name, a.shape[1], self._make_calc(a), prerequisites_of_calc={self.time_ticket()})
        self._counter = self.DeclareVectorOutputPort(
            "sample_counter", 1, self._calc_counter, prerequisites_of_calc={self.time_ticket()})

    def _row(self, context) -> int:
        k = int(np.searchsorted(self._t, context.get_time() + self._tol, side="right")) - 1
        return max(k, 0)

    def _make_calc(self, a: np.ndarray):
        def calc(context, output: BasicVector):
            output.SetFromVector(a[self._row(context)])
        return calc

    def _calc_counter(self, context, output: BasicVector):
        output.SetAtIndex(0, float(self._row(context)))

    def get_sample_counter_output_port(self):
        return self._counter

    @property
    def times(self) -> np.ndarray:
        """The sample times, s."""
        return self._t
