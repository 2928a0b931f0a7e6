"""Benchmark a sweep's two engines on the paper's 0.7 s (1-D), and check they agree.

The batch engine (:func:`drake_grind.line.batch.simulate_line_batch`, every set advanced
together in one process) on 100, 1,000 and 10,000 sets of ``position-step`` cut to 0.7 s,
each set with its own ``k_e``, ``b_d`` and ``F_d``; the Drake engine (what a sweep's task
does for a 1-D set: the set's scenario, ``MakeLineLoop``, ``Simulator``) on a sample of
them. Prints microseconds per set side by side with their ratio, then the largest
relative difference, over every logged signal and sample, of the batch against Drake and
against the plain-Python reference for each robot model and discretisation. Timings are
reported, never asserted; the exit status is 1 if the engines differ by more than 1e-12.

Usage::

    python benchmarks/bench_sweep.py [--drake-sets 40] [--sizes 100 1000 10000]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import platform
import sys
import time

import numpy as np

from drake_grind.line.batch import LineBatch, simulate_line_batch
from drake_grind.line.reference import simulate_line_reference
from drake_grind.line.simulation import simulate_line
from drake_grind.scenarios import load_scenario

SIGNALS = ("force", "position", "command", "reference", "k_e_hat", "x_e_hat", "k_e", "x_e")
RTOL = 1e-12


def _values(n: int, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    return {"environment.k_e": rng.uniform(5e3, 4e4, n),
            "controller.impedance.b_d": rng.uniform(300.0, 900.0, n),
            "controller.f_d": rng.uniform(3.0, 8.0, n)}


def _rel(a, b) -> float:
    """Largest |a - b| / max(|a|, |b|) over the samples (0 where both are 0)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return float("inf")
    scale = np.maximum(np.abs(a), np.abs(b))
    d = np.abs(a - b)
    return float(np.max(np.where(d == 0, 0.0, d / np.where(scale > 0, scale, 1.0))))


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000],
                        help="numbers of sets for the batch engine")
    parser.add_argument("--drake-sets", type=int, default=40,
                        help="sets run through Drake for its per-set cost")
    args = parser.parse_args(argv)

    base = load_scenario("position-step", ["duration=0.7"])
    steps = int(round(base.duration / base.controller.period))
    print(f"machine: {platform.processor() or platform.machine()} ({platform.system()}), "
          f"python {platform.python_version()}, numpy {np.__version__}, drake "
          f"{_version('drake')}")
    print(f"scenario: position-step, {base.duration:g} s ({steps + 1} samples), the "
          "supervisor in the loop; sets vary k_e, b_d, F_d")
    print()
    rows = []
    for n in args.sizes:
        batch = LineBatch(base, _values(n))
        t0 = time.perf_counter()
        batch.validate()
        t_val = time.perf_counter() - t0
        t0 = time.perf_counter()
        result = simulate_line_batch(batch, validate=False)
        t_run = time.perf_counter() - t0
        rows.append((n, t_val, t_run, result))
    print(f"{'batch engine':<14}{'sets':>8}{'run [s]':>10}{'us a set':>11}"
          f"{'check [s]':>11}{'us a set':>11}")
    for n, t_val, t_run, _ in rows:
        print(f"{'':<14}{n:>8}{t_run:>10.3f}{1e6 * t_run / n:>11.1f}{t_val:>11.3f}"
              f"{1e6 * t_val / n:>11.1f}")

    n_drake = args.drake_sets
    sample = LineBatch(base, _values(n_drake))
    scenarios = [sample.scenario(i) for i in range(n_drake)]
    t0 = time.perf_counter()
    drake = [simulate_line(sc) for sc in scenarios]
    t_drake = (time.perf_counter() - t0) / n_drake
    t0 = time.perf_counter()
    for _ in range(5):
        load_scenario("position-step", ["duration=0.7", "environment.k_e=2e4"])
    t_load = (time.perf_counter() - t0) / 5
    n_big, _, t_big, _ = max(rows, key=lambda r: r[0])
    per_batch = t_big / n_big
    print()
    print(f"drake engine: {n_drake} sets, {1e3 * t_drake:.1f} ms a set (diagram, Simulator, "
          f"metrics; load_scenario would add {1e3 * t_load:.1f} ms)")
    print(f"per set: batch {1e6 * per_batch:.1f} us (at {n_big} sets), Drake "
          f"{1e6 * t_drake:.0f} us: Drake / batch = {t_drake / per_batch:.0f}x; "
          f"{n_big} sets take {t_big:.1f} s batched, about {n_big * t_drake / 60:.1f} min "
          "through Drake on one core")

    # the same sets, sample by sample
    check = simulate_line_batch(sample, traces=True)
    worst_metrics = 0.0
    worst = 0.0
    for i, d in enumerate(drake):
        tr = check.trace(i)
        worst = max(worst, max(_rel(tr[s], getattr(d, s)) for s in SIGNALS))
        for k, v in d.metrics.items():
            if isinstance(v, float) and k not in ("wall_time_s", "real_time_factor"):
                worst_metrics = max(worst_metrics, _rel(check.metrics(i)[k], v))
    print(f"those {n_drake} sets: largest relative difference batch vs Drake {worst:.1e} "
          f"(signals), {worst_metrics:.1e} (metrics)")

    print()
    print("equality by robot model and discretisation (4 sets each, largest relative "
          "difference over every signal and sample):")
    print(f"{'robot model':<14}{'law':<11}{'vs Drake, supervisor on':>25}"
          f"{'vs Drake, off':>15}{'vs reference, off':>19}")
    status = 0
    for model, extra in (("ideal", {}), ("delay", {"robot.delay_samples": [1, 2, 3, 5]}),
                         ("second_order", {"robot.bandwidth_hz": [10.0, 20.0, 40.0, 80.0]})):
        for law in ("corrected", "printed"):
            vals = {**_values(4, seed=7), **extra, "robot.model": [model] * 4,
                    "controller.discretisation": [law] * 4}
            res = []
            for sup in (True, False):
                b = LineBatch(base, {**vals, "safety.enabled": [sup] * 4})
                r = simulate_line_batch(b, traces=True)
                d_rel = ref_rel = 0.0
                for i in range(4):
                    sc = b.scenario(i)
                    tr = r.trace(i)
                    d = simulate_line(sc)
                    d_rel = max(d_rel, max(_rel(tr[s], getattr(d, s)) for s in SIGNALS))
                    if not sup:
                        ref = simulate_line_reference(sc)
                        ref_rel = max(ref_rel, max(_rel(tr[s], ref[s]) for s in SIGNALS))
                res.append((d_rel, ref_rel))
            print(f"{model:<14}{law:<11}{res[0][0]:>25.1e}{res[1][0]:>15.1e}"
                  f"{res[1][1]:>19.1e}")
            if max(res[0][0], res[1][0], res[1][1]) > RTOL:
                status = 1
    if worst > RTOL or worst_metrics > RTOL:
        status = 1
    if status:
        print(f"FAIL: the engines differ by more than {RTOL:g}", file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())
