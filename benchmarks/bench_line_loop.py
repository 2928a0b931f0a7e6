"""Benchmark the Drake line loop against the plain-Python reference loop.

Runs one scenario with :func:`drake_grind.line.simulation.simulate_line` (the Drake
diagram under ``Simulator``) and with
:func:`drake_grind.line.reference.simulate_line_reference`, checks that the two
force traces agree (exit status 1 if they differ by more than 1e-9 N), and
prints wall time (best of ``--repeats``), real-time factor and microseconds per
controller step of each, side by side. Timings are reported, never asserted.

Usage::

    python benchmarks/bench_line_loop.py [--repeats 3] [--scenario position-step]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import platform
import sys
import time

import numpy as np

from drake_grind.line.reference import simulate_line_reference
from drake_grind.line.simulation import simulate_line
from drake_grind.scenarios import load_scenario

FORCE_TOLERANCE_N = 1e-9


def _best_of(fn, repeats: int):
    """Run ``fn()`` ``repeats`` times; return (best wall time in s, last result)."""
    best, result = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
    return best, result


def _drake_version() -> str:
    try:
        return importlib.metadata.version("drake")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3,
                        help="runs of each implementation; the best wall time is kept")
    parser.add_argument("--scenario", default="position-step",
                        help="shipped scenario name or YAML path")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")

    scenario = load_scenario(args.scenario)
    period = scenario.controller.period
    steps = int(round(scenario.duration / period))

    cpu = platform.processor() or platform.machine()
    print(f"machine: {cpu} ({platform.system()} {platform.release()}), "
          f"python {platform.python_version()}, drake {_drake_version()}")
    print(f"scenario: {scenario.name}, duration {scenario.duration:g} s, "
          f"T = {period * 1e3:g} ms ({steps} steps), robot {scenario.robot.model}, "
          f"best of {args.repeats}")

    wall_drake, drake = _best_of(lambda: simulate_line(scenario), args.repeats)
    wall_ref, ref = _best_of(lambda: simulate_line_reference(scenario), args.repeats)
    if not drake.completed:
        print(f"Drake run did not complete: {drake.error}", file=sys.stderr)
        return 1

    if drake.force.shape != ref["force"].shape:
        print(f"MISMATCH: {drake.force.size} Drake samples vs {ref['force'].size} reference",
              file=sys.stderr)
        return 1
    diff = float(np.max(np.abs(drake.force - ref["force"])))
    print(f"max |force_drake - force_reference| = {diff:.3e} N "
          f"(tolerance {FORCE_TOLERANCE_N:g} N)")

    rtf_sim = drake.metrics.get("real_time_factor")
    rows = [
        ("wall time, best (s)", f"{wall_drake:.4f}", f"{wall_ref:.4f}"),
        ("real-time factor", f"{scenario.duration / wall_drake:.1f}",
         f"{scenario.duration / wall_ref:.1f}"),
        (f"us per simulated {period * 1e3:g} ms step", f"{wall_drake / steps * 1e6:.2f}",
         f"{wall_ref / steps * 1e6:.2f}"),
    ]
    w0 = max(len(r[0]) for r in rows)
    print()
    print(f"{'':<{w0}}  {'Drake':>10}  {'reference':>10}")
    for label, a, b in rows:
        print(f"{label:<{w0}}  {a:>10}  {b:>10}")
    print(f"\nspeed ratio (reference / Drake) = {wall_drake / wall_ref:.1f}x")
    if rtf_sim:
        print(f"(Drake Simulator.AdvanceTo alone, last run's metrics: real-time factor "
              f"{rtf_sim:.1f}; the table times the whole simulate_line call, diagram "
              "build included)")

    if not diff <= FORCE_TOLERANCE_N:
        print(f"FAIL: force traces differ by {diff:.3e} N > {FORCE_TOLERANCE_N:g} N",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
