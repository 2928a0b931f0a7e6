"""Benchmark reading and replaying a recorded log: bag write and read, and the replay
through the compensator, supervisor and controller, per sample; and the export of the
blade job in every format. Timings are reported, never asserted.

Usage::

    python benchmarks/bench_replay.py [--seconds 5]
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from drake_grind.io.export import EXPORT_FORMATS, export_job, load_job_scenario
from drake_grind.io.logs import read_log, write_bag
from drake_grind.line.simulation import simulate_line
from drake_grind.replay.replay_log import replay_log
from drake_grind.scenarios import load_scenario


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=5.0, help="length of the 1 kHz log, s")
    args = p.parse_args(argv)
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    scenario = load_scenario("position-step", [f"duration={args.seconds}"])
    sim = simulate_line(scenario)
    n = sim.t.size
    w = np.zeros((n, 6))
    w[:, 2] = -sim.force
    tcp = np.column_stack([0 * sim.t, 0 * sim.t, sim.position])
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        write_bag(Path(d) / "run", sim.t, wrench=w, tcp_xyz=tcp)
        t1 = time.perf_counter()
        log = read_log(Path(d) / "run")
        t2 = time.perf_counter()
        rep = replay_log(log, scenario)
        t3 = time.perf_counter()
        print(f"{n} samples: bag write {1e6 * (t1 - t0) / n:.1f} us/sample, read "
              f"{1e6 * (t2 - t1) / n:.1f} us/sample, replay {1e6 * (t3 - t2) / n:.1f} us/sample "
              f"(real-time factor {args.seconds / (t3 - t2):.1f}); largest |k^_e - sim| "
              f"{np.max(np.abs(rep.k_e_hat - sim.k_e_hat)):.3g} N/m")
        job = load_job_scenario("blade-patch")
        for fmt in EXPORT_FORMATS:
            t0 = time.perf_counter()
            program, _ = export_job(job, fmt, Path(d) / "export")
            dt = time.perf_counter() - t0
            print(f"export {fmt:16s} {program.n_points} points: {1e3 * dt:.0f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
