"""Benchmark a job sweep (force x feed, 3 x 3 sets, 2 passes each, on a small patch): the
reduced job engine against the arm, on local processes and on a Dask LocalCluster, and
check that the rows equal single ``drake-grind run --engine reduced`` runs of the sets.

Each sweep is one ``drake-grind sweep`` in a fresh process (as a user runs it), timed
wall to wall with the 1-minute load average before and after (the machine may be
shared: read the times with it). Then, with ``--singles``, each set runs alone as
``drake-grind run --engine reduced`` and every float metric of its ``metrics.json`` is
compared with its row of each reduced sweep, exactly; the rows of the two executors of
one engine are compared likewise. Timings are reported, never asserted; the exit status
is 1 if a row differs.

Usage::

    python benchmarks/bench_job_sweep.py [--engines reduced drake] [--executors processes dask]
        [--workers 2] [--passes 2] [--forces 8 12 16] [--feeds 0.05 0.07 0.09] [--singles]
        [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: The small patch of the README's examples (60 x 40 mm) and a modelled tool.
BASE = ["workpiece.patch_mm=[800,300,60,40]", "compensation.mode=model"]
#: Row columns that are not the run's own metrics.
NOT_METRICS = {"wall_time_s", "real_time_factor", "task_wall_time_s", "worker", "set",
               "engine", "error", "outcome", "status"}


def _cli(args: list[str]) -> tuple[float, int, float, float]:
    """Run ``drake-grind ARGS`` in a fresh process: (wall s, exit status, load before,
    load after)."""
    before = os.getloadavg()[0]
    t0 = time.perf_counter()
    rc = subprocess.run([sys.executable, "-m", "drake_grind", *args, "-q"],
                        stdout=subprocess.DEVNULL).returncode
    return time.perf_counter() - t0, rc, before, os.getloadavg()[0]


def _sets(args) -> list[tuple[float, float]]:
    return [(f, v) for f in args.forces for v in args.feeds]


def _rows(folder: Path) -> dict:
    from drake_grind.sweep import read_table

    t = read_table(folder)
    return {(t["controller.f_d"][i], t["path.feed_speed"][i]): {k: t[k][i] for k in t}
            for i in range(len(t["set"]))}


def _differences(want: dict, got: dict, label: str) -> list[str]:
    """Every float metric of ``want`` that ``got`` does not hold exactly."""
    out = []
    for key, value in want.items():
        if key in NOT_METRICS or not isinstance(value, float) or not math.isfinite(value):
            continue
        if got.get(key) != value:
            out.append(f"{label}: {key} {got.get(key)!r} != {value!r}")
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engines", nargs="+", default=["reduced", "drake"],
                        choices=("reduced", "drake"))
    parser.add_argument("--executors", nargs="+", default=["processes", "dask"],
                        choices=("processes", "dask"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--passes", type=int, default=2)
    parser.add_argument("--forces", type=float, nargs="+", default=[8.0, 12.0, 16.0])
    parser.add_argument("--feeds", type=float, nargs="+", default=[0.05, 0.07, 0.09])
    parser.add_argument("--singles", action="store_true",
                        help="also run each set alone (run --engine reduced) and compare")
    parser.add_argument("--out", help="folder for the sweeps (default: a temporary one)")
    args = parser.parse_args(argv)
    out = Path(args.out or tempfile.mkdtemp(prefix="bench_job_sweep_"))
    base = [*BASE, f"passes={args.passes}"]
    sets = [a for s in base for a in ("--set", s)]
    vary = ["--vary", "controller.f_d=" + ",".join(f"{f:g}" for f in args.forces),
            "--vary", "path.feed_speed=" + ",".join(f"{v:g}" for v in args.feeds)]
    n = len(_sets(args))
    print(f"blade-patch, 60 x 40 mm, {args.passes} passes, {len(args.forces)} x "
          f"{len(args.feeds)} sets (F_d {args.forces} N, feed {args.feeds} m/s), "
          f"{args.workers} workers, {os.cpu_count()} cores; out {out}")
    print("| engine | executor | sets | wall (s) | per set (s) | load before, after |")
    print("|---|---|---|---|---|---|")
    problems, timed = [], {}
    for engine in args.engines:
        for executor in args.executors:
            folder = out / f"sweep-{engine}-{executor}"
            wall, rc, l0, l1 = _cli(["sweep", "blade-patch", "--engine", engine,
                                     "--executor", executor, "--workers", str(args.workers),
                                     *sets, *vary, "--out", str(folder), "--overwrite"])
            if rc != 0:
                problems.append(f"sweep {engine} {executor}: exit {rc}")
                continue
            timed[engine, executor] = _rows(folder)
            print(f"| {engine} | {executor} | {n} | {wall:.1f} | {wall / n:.1f} | "
                  f"{l0:.2f}, {l1:.2f} |", flush=True)
    for engine in args.engines:
        runs = [timed[e, x] for e, x in timed if e == engine]
        for other in runs[1:]:
            for key, row in runs[0].items():
                problems += _differences(row, other.get(key, {}), f"{engine} {key}")
    if args.singles:
        walls = []
        for f_d, feed in _sets(args):
            folder = out / f"single-{f_d:g}-{feed:g}"
            wall, rc, _, _ = _cli(["run", "blade-patch", "--engine", "reduced",
                                   "--no-meshcat", "--no-plots", *sets,
                                   "--set", f"controller.f_d={f_d}",
                                   "--set", f"path.feed_speed={feed}", "--out", str(folder),
                                   "--overwrite"])
            walls.append(wall)
            metrics = json.loads((folder / "blade-patch" / "metrics.json").read_text())
            for (engine, executor), rows in timed.items():
                if engine == "reduced":
                    problems += _differences(metrics, rows[f_d, feed],
                                             f"run vs sweep {executor} ({f_d:g} N, {feed:g})")
        print(f"\n{n} single runs (run --engine reduced, one after the other): "
              f"{sum(walls):.1f} s, load {os.getloadavg()[0]:.2f}")
    if "reduced" in args.engines and "drake" in args.engines and timed:
        first = next(x for e, x in timed if e == "reduced")
        if ("drake", first) in timed:
            print("\n| F_d (N) | feed (m/s) | force RMS error reduced, arm (N) | "
                  "max fluctuation reduced, arm (N) |")
            print("|---|---|---|---|")
            for key in sorted(timed["reduced", first]):
                r, a = timed["reduced", first][key], timed["drake", first][key]
                print(f"| {key[0]:g} | {key[1]:g} | {r['force_error_rms_N']:.3f}, "
                      f"{a['force_error_rms_N']:.3f} | {r['force_fluctuation_max_N']:.2f}, "
                      f"{a['force_fluctuation_max_N']:.2f} |")
    for p in problems:
        print("DIFFERS:", p)
    print("\nrows equal across executors" + (" and single runs" if args.singles else "")
          if not problems else f"\n{len(problems)} difference(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
