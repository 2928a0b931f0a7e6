"""The F/T sensor chain's C++ path against its Python law, paired inside one job.

Builds the 50 x 50 mm blade-patch job twice in one process, once with the Python laws
(``FTSensorPython``, ``GravityCompensatorPython``: what the cell built before issue 23) and
once with the C++ ones (``FTSensor``, ``GravityCompensator``), by swapping the two names the
cell module builds from, and advances both alternately ``--chunk`` seconds at a time,
timing each chunk's CPU time (``time.process_time``: less disturbed than wall time on a
shared machine). Prints CPU microseconds per simulated millisecond of each, the saving (sum
and median chunk, quartiles) and the two normal-force readings at the end (they agree).
Not a test: the figures are reported, never asserted.

    python benchmarks/bench_sensor_chain.py [--engine arm|reduced] [--duration 5.8]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", choices=("arm", "reduced"), default="arm")
    ap.add_argument("--duration", type=float, default=5.8, help="simulated time, s")
    ap.add_argument("--chunk", type=float, default=0.02, help="simulated time a turn, s")
    args = ap.parse_args(argv)
    from pydrake.systems.analysis import Simulator

    from drake_grind.cell import grinding_cell
    from drake_grind.job.grinding_job import MakeGrindingJob
    from drake_grind.scenarios import load_scenario
    from drake_grind.systems.ft_sensor import FTSensor, FTSensorPython
    from drake_grind.systems.gravity_compensator import (
        GravityCompensator,
        GravityCompensatorPython,
    )

    scenario = load_scenario("blade-patch", ["workpiece.patch_mm=[780, 290, 50, 50]",
                                             "compensation.mode=model"])
    chains = {"python": (FTSensorPython, GravityCompensatorPython),
              "cpp": (FTSensor, GravityCompensator)}
    built = (grinding_cell.FTSensor, grinding_cell.GravityCompensator)
    sims = {}
    try:
        for name, (sensor, compensator) in chains.items():
            grinding_cell.FTSensor, grinding_cell.GravityCompensator = sensor, compensator
            cell, _ = MakeGrindingJob(scenario, engine=args.engine)
            sim = Simulator(cell.diagram)
            cell.set_initial_state(sim.get_mutable_context())
            sim.Initialize()
            sims[name] = (sim, cell)
    finally:
        grinding_cell.FTSensor, grinding_cell.GravityCompensator = built
    cost = {name: [] for name in sims}
    t, k = 0.0, 0
    while t < args.duration - 1e-9:
        t = min(t + args.chunk, args.duration)
        for name in (list(sims) if k % 2 == 0 else list(sims)[::-1]):
            t0 = time.process_time()
            sims[name][0].AdvanceTo(t)
            cost[name].append(time.process_time() - t0)
        k += 1
    ms = 1e3 * args.chunk
    py, cpp = np.array(cost["python"]), np.array(cost["cpp"])
    print(f"{args.engine} engine, {k} chunks of {ms:.0f} ms to {args.duration} s; load average "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    for name, c in (("Python chain", py), ("C++ chain", cpp)):
        print(f"  {name:13s} {1e3 * c.sum() / args.duration:7.0f} us CPU per simulated ms")
    d = 1e6 * (py - cpp) / ms
    print(f"  saved {1e3 * (py.sum() - cpp.sum()) / args.duration:.0f} us/ms (median chunk "
          f"{np.median(d):.1f}, quartiles {np.percentile(d, 25):.1f} .. "
          f"{np.percentile(d, 75):.1f})")
    f = {name: float(cell.diagram.GetOutputPort("force_measured").Eval(sim.get_context())[0])
         for name, (sim, cell) in sims.items()}
    print(f"  force_measured at the end: Python {f['python']:.15g} N, C++ {f['cpp']:.15g} N")
    return 0


if __name__ == "__main__":
    sys.exit(main())
