"""The 1-D loop of :func:`drake_grind.line.loop.MakeLineLoop` for N parameter sets at once.

:func:`simulate_line_batch` advances every set together, one NumPy array operation per
signal and step, with the same timing and the same floating-point operations, in the
same order, as the Drake diagram: a set's samples equal those of
:func:`drake_grind.line.simulation.simulate_line` on its scenario (to the last bit in
practice; the tests hold them to 1e-12 relative), and so do its metrics (computed
vectorised, :func:`drake_grind.metrics.line_metrics_columns`).

What is modelled, per set (every field may differ between sets):

* the controller (:class:`AdaptiveImpedanceLaw`): the adaptive law or plain impedance
  (``controller.kind`` ``paper-adaptive`` or ``fixed``, or ``auto`` by
  ``controller.adaptation.enabled``), both discretisations, both initialisations,
  the contact gate and the projection floor, and its bumpless tracking while the
  supervisor drives the tool;
* the robot loop: ``ideal``, ``delay`` (any ``delay_samples``) and ``second_order``;
* the environment spring with its schedules of ``k_e`` and ``x_e`` and contact damping;
* the safety supervisor (``safety.enabled``) with an ideal sensor: the force limit
  (stop and retract), spike rejection and a jump taken as real, the command checks
  (non-finite, step, offset: stop), a non-finite reading (hold, sensor lost), the
  guarded approach and its travel limit, contact detection, contact loss and
  re-approach, the rise-rate check (``safety.force_rate_window``, one window length for
  all sets), and the retract at the program's end (``approach.retract``); a set ends
  when the supervisor ends it, as in Drake (``stopped: <reason>``);
* a non-finite measurement at the controller ends the set as ``failed at t = ...``,
  as the Drake controller's check does.

What is refused, with one line naming the field (run those through Drake,
``--engine drake``): a non-ideal force sensor (bias, noise, quantisation: the sensor
system and its sample counter are not modelled), injected faults, and sets that differ in
``safety.force_rate_window``.

The controller law is one class; a new controller kind is one more class with the same
four methods, registered in :data:`CONTROLLER_LAWS`.
"""

from __future__ import annotations

import copy
import dataclasses as dc
import math
import time
from collections.abc import Callable

import numpy as np

from drake_grind.config import LineScenario
from drake_grind.line.batch_supervisor import BatchSupervisor
from drake_grind.metrics import (
    approach_speed_max_columns,
    line_metrics_columns,
    program_contact_metrics,
)
from drake_grind.models.discretise import second_order_zoh
from drake_grind.running import END_TIME_SLACK
from drake_grind.scenario_keys import coerce_value, get_value, key_allows_none, key_type, set_value
from drake_grind.systems.safety_supervisor import (
    Mode,
    describe_event,
)

__all__ = ["LineBatch", "LineBatchResult", "simulate_line_batch", "AdaptiveImpedanceLaw",
           "CONTROLLER_LAWS", "resolved_kinds", "TRACE_SIGNALS"]

#: Signals kept per set and sample with ``traces=True`` (as in ``LineResult``).
TRACE_SIGNALS = ("force", "position", "command", "reference", "k_e_hat", "x_e_hat", "k_e",
                 "x_e", "force_measured")
_STATUS_COLUMNS = 6
#: Memory for the per-sample records of one chunk of sets, bytes.
_CHUNK_BYTES = 256 * 2**20
#: Sets advanced together by default: the arrays of a chunk stay in the CPU's cache
#: (measured on 2 cores: ~2k sets a chunk is 2x faster per set than 10k).
_CHUNK_SETS = 2048


# ------------------------------------------------------------------------------------
# The parameter sets: a base scenario and arrays of the values that vary.
# ------------------------------------------------------------------------------------

def _as_column(key: str, tp: type, values, nullable: bool = False) -> np.ndarray:
    """The varied values of ``key`` as a 1-D array of the field's type (object, with None
    where a field that may be null is); the error names the key and the first set whose
    value does not fit."""
    arr = np.asarray(values)
    if nullable and arr.ndim == 1 and any(v is None for v in arr.tolist()):
        out = np.empty(arr.size, dtype=object)
        for i, v in enumerate(arr.tolist()):
            try:
                out[i] = None if v is None else coerce_value(key, tp, v)
            except ValueError as e:
                raise ValueError(f"set {i}: {e}") from None
        return out
    if arr.ndim != 1:
        raise ValueError(f"{key}: the varied values must be a 1-D sequence, got shape "
                         f"{arr.shape}")
    kind = arr.dtype.kind
    if tp is float and kind in "fiu":
        return arr.astype(float)
    if tp is int and kind in "iu":
        return arr.astype(np.int64)
    if tp is int and kind == "f" and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr)):
        return arr.astype(np.int64)
    if tp is bool and kind == "b":
        return arr.astype(bool)
    if tp is str and kind in "UO" and all(isinstance(v, str) for v in arr):
        return arr.astype(object)
    out = np.empty(arr.size, dtype=object if tp is str else
                   {float: float, int: np.int64, bool: bool}[tp])
    for i, v in enumerate(arr.tolist()):
        try:
            out[i] = coerce_value(key, tp, v)
        except ValueError as e:
            raise ValueError(f"set {i}: {e}") from None
    return out


@dc.dataclass
class LineBatch:
    """N parameter sets of a 1-D scenario: a base scenario and the values that vary.

    Parameters
    ----------
    base : LineScenario
        Every field a set does not vary comes from here.
    values : dict of str to sequence
        Dotted key (``controller.impedance.b_d``, ``environment.x_e_steps[0].value``) to
        one value per set, all of the same length N (SI units, as in the YAML).

    Examples
    --------
    >>> from drake_grind.scenarios import load_scenario
    >>> batch = LineBatch(load_scenario("position-step"),
    ...                   {"environment.k_e": [1e4, 2e4], "controller.f_d": [5.0, 8.0]})
    >>> batch.size, float(batch.column("controller.impedance.b_d")[1])
    (2, 500.0)
    """

    base: LineScenario
    values: dict = dc.field(default_factory=dict)

    def __post_init__(self):
        if not isinstance(self.base, LineScenario):
            raise ValueError(f"the batch engine runs 1-D scenarios (LineScenario), got "
                             f"{type(self.base).__name__}")
        columns, size = {}, None
        for key, vals in self.values.items():
            tp = key_type(LineScenario, key)
            get_value(self.base, key)  # list items must exist in the base
            col = _as_column(key, tp, vals, key_allows_none(LineScenario, key))
            if size is not None and col.size != size:
                raise ValueError(f"{key}: {col.size} values, but the other keys have {size}")
            size = col.size
            columns[key] = col
        self.values = columns
        self._resolved_kinds = None  # resolved_kinds(self), on first use
        self._size = 1 if size is None else int(size)

    @property
    def size(self) -> int:
        """Number of sets N."""
        return self._size

    def column(self, key: str) -> np.ndarray:
        """The value of ``key`` in every set (varied or the base's), shape (N,)."""
        if key in self.values:
            return self.values[key]
        v = get_value(self.base, key)
        if isinstance(v, str):
            out = np.empty(self._size, dtype=object)
            out[:] = v
            return out
        return np.full(self._size, v)

    def set_values(self, i: int) -> dict:
        """The varied values of set ``i`` as Python scalars (key -> value)."""
        return {k: v[i].item() if hasattr(v[i], "item") else v[i]
                for k, v in self.values.items()}

    def scenario(self, i: int) -> LineScenario:
        """Set ``i`` as a scenario dataclass (validated), e.g. to run it through Drake."""
        sc = copy.deepcopy(self.base)
        for key, v in self.set_values(i).items():
            set_value(sc, key, v)
        sc.validate()
        return sc

    def validate(self) -> None:
        """Check every set with the scenario's own ``validate()`` (the same ranges and
        messages), and what the batch engine cannot model.

        Each set's values are put into one working copy of the base and checked there
        (about 15 us a set; no scenario is built per set). Raises ValueError naming the
        first offending set, its varied values and the key at fault.
        """
        self.base.validate()
        refuse = _unsupported(self)
        if refuse:
            raise ValueError(refuse)
        guarded = self.column("approach.mode") == "guarded"
        no_sup = ~self.column("safety.enabled").astype(bool)
        bad = np.flatnonzero(guarded & no_sup)
        if bad.size:
            raise ValueError(f"set {bad[0]} ({self._describe(bad[0])}): approach.mode "
                             "'guarded' needs the safety supervisor (safety.enabled: true); "
                             "use approach.mode: controller without it")
        if not self.values:
            return
        work = copy.deepcopy(self.base)
        keys = list(self.values)
        cols = [self.values[k].tolist() for k in keys]
        for i in range(self._size):
            for key, col in zip(keys, cols, strict=True):
                set_value(work, key, col[i])
            try:
                work.validate()
            except ValueError as e:
                raise ValueError(f"set {i} ({self._describe(i)}): {e}") from None

    def _describe(self, i: int) -> str:
        return ", ".join(f"{k}={v!r}" for k, v in self.set_values(int(i)).items()) or "base"


def resolved_kinds(batch: LineBatch) -> np.ndarray:
    """The law of every set: ``controller.kind``, ``auto`` resolved by
    ``controller.adaptation.enabled`` (false: ``fixed``; true or null: ``paper-adaptive``),
    as :attr:`ControllerConfig.resolved_kind` does for one scenario. Computed once per
    batch (its values are fixed when it is made) and shared by the checks, the grouping
    and every chunk."""
    cached = getattr(batch, "_resolved_kinds", None)
    if cached is not None:
        return cached
    kind = batch.column("controller.kind").tolist()
    enabled = batch.column("controller.adaptation.enabled").tolist()
    out = np.empty(batch.size, dtype=object)
    for i, (k, e) in enumerate(zip(kind, enabled, strict=True)):
        out[i] = ("fixed" if e is False else "paper-adaptive") if k == "auto" else k
    batch._resolved_kinds = out
    return out


def _unsupported(batch: LineBatch) -> str | None:
    """One line naming the first field (and set) the batch engine does not model."""
    hint = "; run such sets through Drake (drake-grind sweep --engine drake)"
    if batch.base.faults:
        return ("faults: injected faults are not modelled by the batch engine (the base "
                f"scenario has {len(batch.base.faults)})" + hint)
    for key in ("sensor.force_bias_N", "sensor.force_noise_std_N", "sensor.force_resolution_N"):
        col = batch.column(key).astype(float)
        bad = np.flatnonzero(col != 0.0)
        if bad.size:
            return (f"{key} = {col[bad[0]]:g} in set {bad[0]}: the batch engine models an "
                    "ideal force sensor only (bias, noise and resolution 0)" + hint)
    guarded = np.flatnonzero((batch.column("approach.mode") == "guarded")
                             & batch.column("safety.enabled").astype(bool))
    if guarded.size:
        return (f"approach.mode = 'guarded' in set {guarded[0]}: the supervisor's two-stage "
                "touch-down is not modelled by the batch engine (approach.mode: controller "
                "is)" + hint)
    window = batch.column("safety.force_rate_window").astype(float)
    mixed = np.flatnonzero(window != window[0])
    if mixed.size:
        return (f"safety.force_rate_window = {window[mixed[0]]:g} in set {mixed[0]} and "
                f"{window[0]:g} in set 0: the batch engine needs one rise-rate window for "
                "all sets (the other safety.* keys may differ)" + hint)
    for i, k in enumerate(resolved_kinds(batch)):
        if k not in CONTROLLER_LAWS:
            return (f"controller.kind = {k!r} in set {i}: not modelled by the batch engine "
                    f"(it has {', '.join(CONTROLLER_LAWS)})" + hint)
    return None


class _Params:
    """Per-set values of a subset ``idx`` of a batch, by key (cached)."""

    def __init__(self, batch: LineBatch, idx: np.ndarray):
        self.batch, self.idx, self._cache = batch, idx, {}

    def __call__(self, key: str) -> np.ndarray:
        if key not in self._cache:
            self._cache[key] = self.batch.column(key)[self.idx]
        return self._cache[key]

    def f(self, key: str) -> np.ndarray:
        return self(key).astype(float)

    def b(self, key: str) -> np.ndarray:
        return self(key).astype(bool)

    def steps(self, name: str) -> list[tuple[np.ndarray, np.ndarray]]:
        """``(time, value)`` arrays of each step of the schedule ``environment.<name>``."""
        n = len(getattr(self.batch.base.environment, name))
        return [(self.f(f"environment.{name}[{j}].time"),
                 self.f(f"environment.{name}[{j}].value")) for j in range(n)]


# ------------------------------------------------------------------------------------
# The systems, vectorised: each mirrors one LeafSystem's outputs and discrete update.
# ------------------------------------------------------------------------------------

class AdaptiveImpedanceLaw:
    """:class:`~drake_grind.systems.adaptive_impedance.AdaptiveImpedanceController` for M
    sets: state ``[x_p(k-1), x_p(k-2), k^_e, x^_e]`` as arrays, updated every period::

        engaged:     k^_e, x^_e <- estimator_step(...)       (adaptive sets, gated, floored)
                     x_p(k) = a1 x_p(k-1) + a2 x_p(k-2) + b0 (f_d - f)
        disengaged:  x^_e = x - f / k^_e (adaptive);  x_p(k) = x_p(k-1) = x - x^_d

    The interface a controller kind implements: ``__init__(p, x0)``, ``reference()``,
    ``command(reference)``, ``update(f, x, engaged)`` and the attributes ``k_e_hat``,
    ``x_e_hat`` (what the ``estimates`` port logs).
    """

    def __init__(self, p: _Params, x0: np.ndarray):
        T = p.f("controller.period")
        m, b, k = (p.f("controller.impedance.m_d"), p.f("controller.impedance.b_d"),
                   p.f("controller.impedance.k_d"))
        corrected = p("controller.discretisation") == "corrected"
        # impedance.discrete_coefficients and printed_eq38_coefficients, operation by
        # operation (IEEE arithmetic: the same bits as the scalar functions)
        d_c = m + b * T + k * T * T
        d_p = m + b + k
        self.a1 = np.where(corrected, (2 * m + b * T) / d_c, (2 * m + b) / d_p)
        self.a2 = np.where(corrected, -m / d_c, -m / d_p)
        self.b0 = np.where(corrected, T * T / d_c, 1.0 / d_p)
        self.T = T
        self.f_d = p.f("controller.f_d")
        self.x_d = p.f("controller.x_d")
        self.adaptive = resolved_kinds(p.batch)[p.idx] == "paper-adaptive"
        self.r1 = p.f("controller.adaptation.r1")
        self.neg_r1 = -self.r1
        self.r2 = p.f("controller.adaptation.r2")
        self.k_e_min = p.f("controller.adaptation.k_e_min")
        self.threshold = p.f("controller.adaptation.contact_force_threshold")
        self.ungated = ~p.b("controller.adaptation.gate_on_contact")
        self.all_adaptive = bool(self.adaptive.all())
        self.k_e_hat = p.f("controller.adaptation.k_e_hat0").copy()
        self.x_e_hat = p.f("controller.adaptation.x_e_hat0").copy()
        x_d0 = np.where(self.adaptive, self.x_e_hat + self.f_d / self.k_e_hat, self.x_d)
        at_rest = p("controller.initialisation") == "at_rest"
        x_p0 = np.where(at_rest, x0 - x_d0, self.f_d / k)
        self.x_p1 = x_p0.copy()
        self.x_p2 = x_p0.copy()

    def reference(self) -> np.ndarray:
        """The ``reference`` output ``x^_d``, m."""
        adaptive = self.x_e_hat + self.f_d / self.k_e_hat
        return adaptive if self.all_adaptive else np.where(self.adaptive, adaptive, self.x_d)

    def command(self, reference: np.ndarray) -> np.ndarray:
        """The ``position_command`` output ``x^_d + x_p(k-1)``, m."""
        return reference + self.x_p1

    def update(self, f: np.ndarray, x: np.ndarray, engaged: np.ndarray | None) -> None:
        """The periodic update with the measured force ``f`` (N) and position ``x`` (m);
        ``engaged`` is the supervisor's output (None: no supervisor, always engaged)."""
        k_hat, x_hat = self.k_e_hat, self.x_e_hat
        k_new, x_new = k_hat, x_hat
        use = self.adaptive & (self.ungated | (f > self.threshold))
        if use.any():
            # models.adaptive.estimator_step
            err = k_hat * (x - x_hat) - f
            dk = self.neg_r1 * x * err
            dx = err * (self.r1 * x * x_hat + self.r2) / k_hat
            k_new = k_hat + self.T * dk
            floor = k_new < self.k_e_min
            if floor.any():
                k_new = np.where(floor, self.k_e_min, k_new)  # pydrake.math.max
            x_new = x_hat + self.T * dx
            if not use.all():
                k_new = np.where(use, k_new, k_hat)
                x_new = np.where(use, x_new, x_hat)
        x_p = self.a1 * self.x_p1 + self.a2 * self.x_p2 + self.b0 * (self.f_d - f)
        if engaged is None or engaged.all():
            self.x_p2, self.x_p1 = self.x_p1, x_p
            self.k_e_hat, self.x_e_hat = k_new, x_new
            return
        # tracking the tool while the supervisor moves it (bumpless transfer)
        x_hat_t = np.where(self.adaptive, x - f / k_hat, x_hat)
        x_p_t = x - np.where(self.adaptive, x_hat_t + self.f_d / k_hat, self.x_d)
        self.x_p2 = np.where(engaged, self.x_p1, x_p_t)
        self.x_p1 = np.where(engaged, x_p, x_p_t)
        self.k_e_hat = np.where(engaged, k_new, k_hat)
        self.x_e_hat = np.where(engaged, x_new, x_hat_t)


#: Controller kind -> its vectorised law (see :class:`AdaptiveImpedanceLaw`).
#: The laws the batch engine models, by ``controller.kind`` (resolved); one class may
#: serve several kinds (the fixed impedance is the adaptive law with adaptation off).
CONTROLLER_LAWS = {"fixed": AdaptiveImpedanceLaw, "paper-adaptive": AdaptiveImpedanceLaw}
_LAW_CLASSES = {cls.__name__: cls for cls in CONTROLLER_LAWS.values()}


class _IdealRobot:
    """``RobotPositionLoop`` ideal: ``x = x_c`` (feedthrough), state the last command."""

    def __init__(self, p: _Params, x0: np.ndarray):
        self.T = p.f("controller.period")
        self.prev = x0.copy()

    def output(self, u):
        return u, (u - self.prev) / self.T

    def update(self, u):
        self.prev = u


class _DelayRobot:
    """``RobotPositionLoop`` delay: ``x(k) = x_c(k - N)``, state the last N + 1 commands."""

    def __init__(self, p: _Params, x0: np.ndarray, n: int):
        self.T = p.f("controller.period")
        self.s = np.repeat(x0[None, :], n + 1, axis=0)

    def output(self, u):
        x = self.s[-2].copy()  # the update below shifts the state in place
        return x, (x - self.s[-1]) / self.T

    def update(self, u):
        self.s[1:] = self.s[:-1].copy()
        self.s[0] = u


class _SecondOrderRobot:
    """``RobotPositionLoop`` second order: exact ZOH, state ``[x, x']``."""

    def __init__(self, p: _Params, x0: np.ndarray):
        bw, zeta, T = (p.f("robot.bandwidth_hz"), p.f("robot.damping_ratio"),
                       p.f("controller.period"))
        coef = np.empty((6, bw.size))
        triples = np.stack([bw, zeta, T])
        uniq, inverse = np.unique(triples, axis=1, return_inverse=True)
        for j in range(uniq.shape[1]):
            Ad, Bd = second_order_zoh(float(uniq[0, j]), float(uniq[1, j]), float(uniq[2, j]))
            sel = inverse.reshape(-1) == j
            coef[:, sel] = np.array([Ad[0, 0], Ad[0, 1], Ad[1, 0], Ad[1, 1], Bd[0],
                                     Bd[1]])[:, None]
        self.c = coef
        self.x = x0.copy()
        self.v = np.zeros_like(x0)

    def output(self, u):
        return self.x, self.v

    def update(self, u):
        c = self.c
        self.x, self.v = (c[0] * self.x + c[1] * self.v + c[4] * u,
                          c[2] * self.x + c[3] * self.v + c[5] * u)


def _robot(model: str, delay: int, p: _Params, x0: np.ndarray):
    if model == "ideal":
        return _IdealRobot(p, x0)
    if model == "delay":
        return _DelayRobot(p, x0, delay)
    if model == "second_order":
        return _SecondOrderRobot(p, x0)
    raise ValueError(f"robot.model {model!r} is not modelled by the batch engine")


class _Environment:
    """``EnvironmentSpring``: ``f = max(k_e d + b_e v, 0)`` for ``d = x - x_e > 0``."""

    def __init__(self, p: _Params):
        self.k_e0, self.x_e0, self.b_e = (p.f("environment.k_e"), p.f("environment.x_e"),
                                          p.f("environment.b_e"))
        self.damped = self.b_e > 0.0
        self.k_steps, self.x_steps = p.steps("k_e_steps"), p.steps("x_e_steps")

    def surface(self, t):
        k_e, x_e = self.k_e0, self.x_e0
        for ts, val in self.k_steps:
            k_e = np.where(t >= ts, val, k_e)
        for ts, val in self.x_steps:
            x_e = np.where(t >= ts, val, x_e)
        return k_e, x_e

    def force(self, x, v, k_e, x_e):
        d = x - x_e
        f = k_e * d
        f = np.where(self.damped, f + self.b_e * v, f)
        f = np.where(f < 0.0, 0.0, f)  # pydrake.math.max(f, 0)
        return np.where(d > 0.0, f, 0.0 * d + 0.0)


# ------------------------------------------------------------------------------------
# The run.
# ------------------------------------------------------------------------------------

def _count_at_most(t_final: np.ndarray, T: np.ndarray, strict: bool) -> np.ndarray:
    """``#{k >= 0 : k T <= t_final}`` (``< t_final`` if ``strict``), exactly as the
    products ``k T`` compare in floating point."""
    def ok(k):
        return (k * T < t_final) if strict else (k * T <= t_final)

    n = np.floor(t_final / T)
    for _ in range(4):
        up = ok(n + 1)
        n = np.where(up, n + 1, n)
        down = ~ok(n) & (n > 0)
        n = np.where(down, n - 1, n)
    return np.where(ok(n), n + 1, n).astype(np.int64)


@dc.dataclass
class _Group:
    """Sets of one structure (controller law class, robot model and delay, supervisor)."""

    kind: str
    model: str
    delay: int
    supervised: bool
    idx: np.ndarray


def _groups(batch: LineBatch) -> list[_Group]:
    # sets whose kinds share a law class run together (fixed and paper-adaptive do)
    kind = np.array([CONTROLLER_LAWS[k].__name__ for k in resolved_kinds(batch)], dtype=object)
    model = batch.column("robot.model")
    delay = np.where(model == "delay", batch.column("robot.delay_samples").astype(int), 0)
    sup = batch.column("safety.enabled").astype(bool)
    keys = {}
    for i, key in enumerate(zip(kind.tolist(), model.tolist(), delay.tolist(), sup.tolist(),
                                strict=True)):
        keys.setdefault(key, []).append(i)
    return [_Group(k, m, d, s, np.array(ix)) for (k, m, d, s), ix in keys.items()]


@dc.dataclass
class LineBatchResult:
    """What :func:`simulate_line_batch` returns.

    Attributes
    ----------
    batch : LineBatch
    columns : dict of str to ndarray (N,)
        Every metric of :func:`drake_grind.line.simulation.simulate_line` as a column
        (floats with NaN where simulate_line has None; ``status`` and
        ``safety_event_log`` as object arrays).
    lengths : ndarray (N,)
        Samples logged per set (a stopped set has fewer).
    traces : dict of str to ndarray (N, n) or None
        With ``traces=True``: :data:`TRACE_SIGNALS`, ``t`` and ``status`` (N, n, 6; with
        the supervisor) per sample, NaN past each set's length.
    wall_time_s : float
        Wall time of the whole batch, s.
    """

    batch: LineBatch
    columns: dict
    lengths: np.ndarray
    traces: dict | None
    wall_time_s: float

    @property
    def size(self) -> int:
        return self.batch.size

    def metrics(self, i: int) -> dict:
        """Set ``i``'s metrics as ``simulate_line`` writes them (None for a missing value)."""
        out = {}
        for key, col in self.columns.items():
            v = col[i]
            if isinstance(v, np.generic):
                v = v.item()
            if isinstance(v, float) and math.isnan(v):
                v = None
            out[key] = v
        return out

    def trace(self, i: int) -> dict[str, np.ndarray]:
        """Set ``i``'s logged signals (``traces=True`` only), trimmed to its length."""
        if self.traces is None:
            raise ValueError("run simulate_line_batch(..., traces=True) to keep the traces")
        n = int(self.lengths[i])
        return {k: v[i, :n] for k, v in self.traces.items()}


#: Metric keys of a 1-D run, in the order simulate_line writes them.
METRIC_KEYS = ("f_d_N", "samples", "t_end_s", "peak_force_N", "impact_peak_N",
               "t_first_contact_s", "settling_time_contact_s", "contact_lost",
               "peak_force_after_step_N", "settling_time_step_s", "force_error_rms_N",
               "steady_state_error_N", "k_e_hat_final_N_per_m", "x_e_hat_final_m",
               "wall_time_s", "real_time_factor", "status", "safety_events",
               "safety_event_log", "approach_speed_max_mm_per_s", "t_handover_s",
               "true_force_peak_N",
               "time_above_force_limit_s", "impact_overshoot_pct", "contact_time_fraction",
               "out_of_contact_samples", "completed")


def simulate_line_batch(batch: LineBatch, *, traces: bool = False,
                        chunk_size: int | None = None,
                        progress: Callable[[float], None] | None = None,
                        validate: bool = True) -> LineBatchResult:
    """Run every set of a 1-D batch; the same samples and metrics as ``simulate_line``.

    Parameters
    ----------
    batch : LineBatch
        The sets (checked with :meth:`LineBatch.validate` unless ``validate`` is False).
    traces : bool
        Keep every set's logged signals (memory: N x samples x 16 values).
    chunk_size : int, optional
        Sets advanced together (default 2048, fewer if their per-sample records would
        pass 256 MiB).
    progress : callable, optional
        Called with the fraction of set-steps done after each chunk.

    Returns
    -------
    LineBatchResult
        Metrics of each set; ``wall_time_s`` and ``real_time_factor`` of a set are its
        share of the batch's wall time.

    Examples
    --------
    >>> from drake_grind.scenarios import load_scenario
    >>> batch = LineBatch(load_scenario("position-step", ["duration=0.7"]),
    ...                   {"controller.impedance.b_d": [300.0, 500.0, 800.0]})
    >>> r = simulate_line_batch(batch)
    >>> r.metrics(0)["status"]
    'stopped: force limit exceeded: measured 22.4 N'
    >>> [round(r.metrics(i)["settling_time_contact_s"], 3) for i in (1, 2)]
    [0.292, 0.253]
    """
    if validate:
        batch.validate()
    t0 = time.perf_counter()
    n_sets = batch.size
    duration = batch.column("duration").astype(float)
    T_all = batch.column("controller.period").astype(float)
    t_final = duration + END_TIME_SLACK * T_all
    extend = (batch.column("safety.enabled").astype(bool)
              & batch.column("approach.retract").astype(bool))
    t_final = np.where(extend, t_final + batch.column("approach.retract_distance")
                       / batch.column("approach.retract_speed") + 0.1, t_final)
    n_log = _count_at_most(t_final, T_all, strict=False)
    n_upd = _count_at_most(t_final, T_all, strict=True)
    n_prog = _count_at_most(duration + 0.5 * T_all, T_all, strict=False)

    cols: dict[str, np.ndarray] = {}
    status = np.empty(n_sets, dtype=object)
    completed = np.zeros(n_sets, dtype=bool)
    logs = np.empty(n_sets, dtype=object)
    lengths = np.zeros(n_sets, dtype=np.int64)
    kept = {} if traces else None
    total_work = float(np.sum(n_log)) or 1.0
    done_work = 0.0
    for group in _groups(batch):
        n_steps = int(n_log[group.idx].max())
        per_set = n_steps * 8 * (2 + (len(TRACE_SIGNALS) + 1 + _STATUS_COLUMNS if traces
                                      else 0))
        size = chunk_size or max(64, min(_CHUNK_SETS, _CHUNK_BYTES // max(per_set, 1)))
        for start in range(0, group.idx.size, size):
            idx = group.idx[start:start + size]
            out = _run_chunk(batch, group, idx, n_log[idx], n_upd[idx], n_prog[idx],
                             t_final[idx], traces)
            for key, col in out["columns"].items():
                if key not in cols:
                    cols[key] = np.full(n_sets, np.nan if col.dtype.kind == "f" else None,
                                        dtype=col.dtype if col.dtype.kind == "f" else object)
                cols[key][idx] = col
            status[idx] = out["status"]
            completed[idx] = out["completed"]
            logs[idx] = out["logs"]
            lengths[idx] = out["lengths"]
            if traces:
                for key, arr in out["traces"].items():
                    kept.setdefault(key, []).append((idx, arr))
            done_work += float(np.sum(n_log[idx]))
            if progress is not None:
                progress(done_work / total_work)
    wall = time.perf_counter() - t0
    columns = {}
    for key in METRIC_KEYS:
        if key == "status":
            columns[key] = status
        elif key == "safety_event_log":
            columns[key] = logs
        elif key == "safety_events":
            columns[key] = np.array([len(x) for x in logs], dtype=np.int64)
        elif key == "completed":  # the run reached its end (its work: ``status``)
            columns[key] = completed
        else:
            columns[key] = _typed(cols[key])
    trace_arrays = None
    if traces:
        width = int(lengths.max())
        trace_arrays = {}
        for key, parts in kept.items():
            shape = (n_sets, width) + parts[0][1].shape[2:]
            full = np.full(shape, np.nan)
            for idx, arr in parts:
                full[idx, :arr.shape[1]] = arr[:, :width]
            trace_arrays[key] = full
    return LineBatchResult(batch=batch, columns=columns, lengths=lengths,
                           traces=trace_arrays, wall_time_s=wall)


def _typed(col: np.ndarray) -> np.ndarray:
    if col.dtype != object:
        return col
    vals = col.tolist()
    if all(isinstance(v, (bool, np.bool_)) for v in vals):
        return np.array(vals, dtype=bool)
    if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in vals):
        return np.array(vals, dtype=np.int64)
    return col


def _run_chunk(batch, group: _Group, idx, n_log, n_upd, n_prog, t_final, traces):
    """Advance one chunk of sets of one group; return its metrics, statuses, event logs."""
    p = _Params(batch, idx)
    m = idx.size
    n_steps = int(n_log.max())
    x0 = p.f("robot.x0")
    T = p.f("controller.period")
    law = _LAW_CLASSES[group.kind](p, x0)
    robot = _robot(group.model, group.delay, p, x0)
    env = _Environment(p)
    sup = BatchSupervisor(p, x0) if group.supervised else None

    rec_force = np.empty((n_steps, m))
    rec_position = np.empty((n_steps, m))
    if traces:
        rec = {k: np.empty((n_steps, m)) for k in TRACE_SIGNALS if k not in
               ("force", "position")}
        rec_status = np.empty((n_steps, _STATUS_COLUMNS, m)) if sup is not None else None
    k_hat_last = np.full(m, np.nan)
    x_hat_last = np.full(m, np.nan)
    last_prog = np.minimum(n_log, n_prog) - 1  # a set's last sample within the program
    alive = np.ones(m, dtype=bool)
    length = n_log.copy()
    end_reason = np.zeros(m, dtype=np.int8)  # 0 reached the end, 1 supervisor, 2 failed
    final_time = t_final.copy()
    stop_reason = np.empty(m, dtype=object)
    fail_msg = np.empty(m, dtype=object)
    wall0 = time.perf_counter()
    events = []  # (k, positions in chunk, codes, values)

    def ended_here(mask, k, k_hat, x_hat, t):
        """Sets whose last sample is ``k``."""
        length[mask] = k + 1
        final_time[mask] = t[mask]
        keep = mask & (k <= last_prog)
        k_hat_last[keep], x_hat_last[keep] = k_hat[keep], x_hat[keep]

    with np.errstate(all="ignore"):
        for k in range(n_steps):
            t = k * T
            reference = law.reference()
            x_c = law.command(reference)
            if sup is not None:
                emitted = sup.emitted(x_c)
                x_out = emitted[0]
            else:
                x_out = x_c
            x, v = robot.output(x_out)
            k_e, x_e = env.surface(t)
            f = env.force(x, v, k_e, x_e)
            if sup is not None:
                classified = sup.classify(f)
                f_meas = classified[0]
            else:
                f_meas = f
            rec_force[k] = f
            rec_position[k] = x
            k_hat, x_hat = law.k_e_hat, law.x_e_hat  # the estimates logged at t_k
            at_end = k == last_prog
            if at_end.any():
                sel = at_end & alive
                k_hat_last[sel], x_hat_last[sel] = k_hat[sel], x_hat[sel]
            if traces:
                rec["command"][k] = x_out
                rec["reference"][k] = reference
                rec["k_e_hat"][k] = k_hat
                rec["x_e_hat"][k] = x_hat
                rec["k_e"][k] = k_e
                rec["x_e"][k] = x_e
                rec["force_measured"][k] = f_meas
                if sup is not None:
                    rec_status[k] = sup.status()
            updating = alive & (k < n_upd)
            # the controller's measurement check (Drake: ValueError -> "failed at t")
            if not (np.isfinite(f_meas).all() and np.isfinite(x).all()):
                bad = updating & ~(np.isfinite(f_meas) & np.isfinite(x))
                for j in np.flatnonzero(bad):
                    name, val = (("force_measured", f_meas[j]) if not math.isfinite(f_meas[j])
                                 else ("position_measured", x[j]))
                    tk = float(t[j])
                    fail_msg[j] = (f"failed at t = {tk:.3f} s: input '{name}' is "
                                   f"{float(val)} at t = {tk:.6f} s; a measurement must be "
                                   "finite")
                end_reason[bad] = 2
                ended_here(bad, k, k_hat, x_hat, t)
                alive &= ~bad
                updating &= ~bad
            engaged = sup.engaged() if sup is not None else None
            robot.update(x_out)
            law.update(f_meas, x, engaged)
            if sup is not None:
                logged, code, value, ended = sup.update(f, x, x_c, t, emitted, classified)
                if logged is not None:
                    logged &= updating
                    if logged.any():
                        sel = np.flatnonzero(logged)
                        events.append((k, sel, code[sel], value[sel]))
                if ended is not None:
                    ended &= updating
                    if ended.any():
                        end_reason[ended] = 1
                        ended_here(ended, k, k_hat, x_hat, t)
                        alive &= ~ended
                        for j in np.flatnonzero(ended & (sup.mode == Mode.STOPPED)):
                            stop_reason[j] = "stopped: " + describe_event(sup.stop[j],
                                                                          sup.stopvalue[j])
            if not alive.any():
                break
    if sup is not None:  # a stop the run's end cut short while retracting is a stop
        for j in np.flatnonzero(alive & (sup.stop != 0)):
            stop_reason[j] = ("stopped: " + describe_event(sup.stop[j], sup.stopvalue[j])
                              + " (still retracting at the end)")
    wall = (time.perf_counter() - wall0) / m

    # --- metrics, vectorised over the chunk
    force = rec_force.T
    position = rec_position.T
    prog_len = np.minimum(length, n_prog)
    step_time = _first_step_time(p)
    cols = line_metrics_columns(force, prog_len, T, f_d=p.f("controller.f_d"),
                                band=p.f("settle_band"), step_time=step_time,
                                k_e_hat_final=k_hat_last, x_e_hat_final=x_hat_last,
                                wall_time_s=np.full(m, wall))
    v_max = approach_speed_max_columns(position, force, length, T)
    cols["approach_speed_max_mm_per_s"] = 1e3 * v_max
    cols["t_handover_s"] = np.full(m, np.nan)  # the controller approaches (no hand-over)
    status = np.where(end_reason == 2, fail_msg,
                      np.where(stop_reason == None, "completed", stop_reason))  # noqa: E711
    completed = status == "completed"
    # whether each set did its work (the same function as simulate_line's, set by set)
    f_d, limit = p.f("controller.f_d"), p.f("safety.force_limit")
    duration, max_out = p.f("duration"), p.f("safety.max_out_of_contact_fraction")
    contact = [program_contact_metrics(
        np.arange(length[j]) * T[j], force[j, :length[j]],
        {"t_first_contact_s": None if np.isnan(cols["t_first_contact_s"][j])
         else float(cols["t_first_contact_s"][j]),
         "impact_peak_N": float(cols["impact_peak_N"][j]), "status": status[j]},
        f_d=f_d[j], force_limit=limit[j], duration=duration[j],
        max_out_fraction=max_out[j]) for j in range(m)]
    status = np.array([c.pop("status") for c in contact], dtype=object)
    for key in contact[0]:
        cols[key] = np.array([np.nan if c[key] is None else c[key] for c in contact],
                             dtype=float)
    logs = _event_logs(events, m, length, T, final_time)
    out = {"columns": cols, "status": status, "logs": logs, "lengths": length,
           "completed": completed}
    if traces:
        tr = {"t": np.arange(n_steps)[None, :] * T[:, None], "force": force,
              "position": position}
        for key, arr in rec.items():
            tr[key] = arr.T
        if sup is not None:
            tr["status"] = np.transpose(rec_status, (2, 0, 1))
        out["traces"] = tr
    return out


def _first_step_time(p: _Params) -> np.ndarray | None:
    """``min(environment.step_times())`` per set, or None without scheduled steps."""
    times = [ts for ts, _ in p.steps("k_e_steps") + p.steps("x_e_steps")]
    if not times:
        return None
    return np.min(np.stack(times), axis=0)


def _event_logs(events, m, length, T, final_time) -> list[list[dict]]:
    """The supervisor's event log of each set, as ``metrics.safety_events`` reads it from
    the logged status: an event decided at the update at ``t_k`` shows in the sample at
    ``t_{k+1}`` and is reported at ``t_k``; one at the last update, with the final time."""
    logs: list[list[dict]] = [[] for _ in range(m)]
    for k, sel, codes, values in events:
        for j, c, v in zip(sel.tolist(), codes.tolist(), values.tolist(), strict=True):
            if k + 1 > length[j]:
                continue
            t_s = float(k * T[j]) if k + 1 < length[j] else float(final_time[j])
            logs[j].append({"t_s": t_s, "event": int(c), "message": describe_event(c, v)})
    return logs
