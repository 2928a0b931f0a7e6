"""Wall time and real-time factor of the blade-patch grinding job, and how its cost grows.

Measures, in one run, with ``compensation.mode=model`` (the true tool model, so
the tool identification is not part of the timing):

1. one ``blade-patch`` pass (:func:`drake_grind.job.run_job`) on a 100 x 100 mm
   patch (``--full``: the scenario's own 200 x 300 mm patch): wall time of the
   simulation and real-time factor as ``run_job`` reports them in ``metrics``,
   the whole ``run_job`` call, and apart from the simulation the build time:
   ``plan_job`` and ``MakeGrindingJob(scenario)`` (which plans again inside);
2. how the cost grows with the patch area (50 x 50, 100 x 100, 100 x 200 mm, one
   pass) and with the pass count (1, 2, 3 passes on the 50 x 50 mm patch): a
   table of simulated seconds, wall seconds, microseconds of wall time per
   simulated millisecond and the ratio of that cost to the table's first row.
   The design goal is a flat cost per simulated second (ratios near 1.0).

All patches share their lower-left corner (780, 290) mm on the blade, inside the
scenario's patch; ``plan_job`` places each patch's centre at the same point in
front of the robot. A configuration that occurs twice in one run (the headline
pass is the 100 x 100 mm row; the 1-pass row is the 50 x 50 mm row) is run once
and reused, marked ``*``. Wall times are the best of ``--repeats``. Timings are
reported, never asserted: these machines are shared and timings are noisy.

    python benchmarks/bench_job.py [--full] [--quick] [--repeats 1]

``--quick`` runs only the smaller rows (50 x 50 and 100 x 100 mm; 1 and 2 passes)
and the headline pass on the 50 x 50 mm patch. The default run takes about a
minute on a 2-core machine; ``--full`` adds about a minute.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import platform
import sys
import time

from drake_grind.job.grinding_job import MakeGrindingJob
from drake_grind.job.planning import plan_job
from drake_grind.job.run import run_job
from drake_grind.scenarios import load_scenario

SCENARIO = "blade-patch"
CORNER_MM = (780, 290)
AREA_SIZES_MM = [(50, 50), (100, 100), (100, 200)]
PASS_COUNTS = [1, 2, 3]
HEADLINE_MM = (100, 100)
QUICK_HEADLINE_MM = (50, 50)


def _drake_version() -> str:
    try:
        return importlib.metadata.version("drake")
    except importlib.metadata.PackageNotFoundError:
        return "unknown"


def _overrides(size_mm, passes):
    ov = ["compensation.mode=model", f"passes={passes}"]
    if size_mm is not None:
        w, h = size_mm
        ov.append(f"workpiece.patch_mm=[{CORNER_MM[0]}, {CORNER_MM[1]}, {w}, {h}]")
    return ov


def measure(size_mm, passes, repeats):
    """Build times and the best of ``repeats`` ``run_job`` calls of one configuration.

    ``size_mm=None`` is the scenario's own patch. Raises ValueError (from
    ``plan_job``/``MakeGrindingJob``) if the patch leaves the blade or the path
    is out of reach, RuntimeError if the simulation does not complete.
    """
    scenario = load_scenario(SCENARIO, _overrides(size_mm, passes))
    t0 = time.perf_counter()
    plan = plan_job(scenario)
    t1 = time.perf_counter()
    MakeGrindingJob(scenario)  # plans again inside, as run_job does
    t2 = time.perf_counter()
    best = None
    for _ in range(repeats):
        c0 = time.perf_counter()
        result = run_job(scenario)
        call = time.perf_counter() - c0
        if not result.completed:
            raise RuntimeError(f"{SCENARIO} {size_mm} mm x {passes} pass(es): {result.error}")
        m = result.metrics
        if best is None or m["wall_time_s"] < best["wall_s"]:
            best = {"wall_s": m["wall_time_s"], "call_s": call}
    patch_mm = tuple(round(1e3 * v) for v in plan.patch)
    return {
        "patch_mm": patch_mm, "passes": passes, "plan_s": t1 - t0, "build_s": t2 - t1,
        "sim_s": m["t_end_s"], "grinding_s": m["grinding_time_s"],
        "path_m": m["path_length_m"], "points": m["taught_points"],
        "rtf": m["t_end_s"] / best["wall_s"], **best,
    }


def _us_per_ms(row) -> float:
    return 1e3 * row["wall_s"] / row["sim_s"]


def print_table(title, rows, reused):
    print(f"\n{title}")
    head = (f"{'patch (mm)':>11} {'passes':>6} {'path m':>7} {'sim s':>7} {'wall s':>7} "
            f"{'RTF':>5} {'us/sim ms':>9} {'ratio':>6} {'plan ms':>8} {'build s':>8}")
    print(head)
    print("-" * len(head))
    base = _us_per_ms(rows[0])
    for r, again in zip(rows, reused, strict=True):
        w, h = r["patch_mm"][2:]
        mark = "*" if again else " "
        print(f"{f'{w} x {h}':>11} {r['passes']:>6d} {r['path_m']:7.2f} {r['sim_s']:7.2f} "
              f"{r['wall_s']:7.2f} {r['rtf']:5.2f} {_us_per_ms(r):9.1f} "
              f"{_us_per_ms(r) / base:6.2f} {1e3 * r['plan_s']:8.1f} {r['build_s']:8.3f}{mark}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true",
                        help="headline pass on the scenario's full 200 x 300 mm patch")
    parser.add_argument("--quick", action="store_true",
                        help="only the smaller rows, headline on the 50 x 50 mm patch")
    parser.add_argument("--repeats", type=int, default=1,
                        help="run_job calls per configuration; the best wall time is kept")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")

    areas = AREA_SIZES_MM[:2] if args.quick else AREA_SIZES_MM
    counts = PASS_COUNTS[:2] if args.quick else PASS_COUNTS
    headline_size = None if args.full else (QUICK_HEADLINE_MM if args.quick else HEADLINE_MM)

    cpu = platform.processor() or platform.machine()
    load = " ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    print(f"machine: {cpu} ({platform.system()} {platform.release()}), "
          f"{os.cpu_count()} cpus, load average {load}, "
          f"python {platform.python_version()}, drake {_drake_version()}")
    print(f"scenario {SCENARIO}, compensation.mode=model, patch corner {CORNER_MM} mm, "
          f"best of {args.repeats}")

    cache = {}

    def get(size, passes):
        key = (size, passes)
        if key in cache:
            return cache[key], True
        cache[key] = measure(size, passes, args.repeats)
        return cache[key], False

    wall0 = time.perf_counter()
    try:
        head, _ = get(headline_size, 1)
        area_rows = [get(s, 1) for s in areas]
        pass_rows = [get(areas[0], n) for n in counts]
    except (ValueError, RuntimeError) as e:
        print(f"FAILED: {e}", file=sys.stderr)
        return 1
    total = time.perf_counter() - wall0

    x0, y0, w, h = head["patch_mm"]
    print(f"\n1) one pass over a {w} x {h} mm patch at ({x0}, {y0}) mm "
          f"({head['points']} taught points, path {head['path_m']:.2f} m)")
    lines = [
        ("simulated time t_end (s)", f"{head['sim_s']:.3f}"),
        ("  of which grinding (s)", f"{head['grinding_s']:.3f}"),
        ("simulation wall time, metrics (s)", f"{head['wall_s']:.3f}"),
        ("real-time factor, metrics", f"{head['rtf']:.3f}"),
        ("us of wall time per simulated 1 ms", f"{_us_per_ms(head):.1f}"),
        ("whole run_job call (s)", f"{head['call_s']:.3f}"),
        ("  of which outside the simulation (s)", f"{head['call_s'] - head['wall_s']:.3f}"),
        ("build: plan_job (ms)", f"{1e3 * head['plan_s']:.1f}"),
        ("build: MakeGrindingJob(scenario) (s)", f"{head['build_s']:.3f}"),
        ("build / simulation wall time", f"{head['build_s'] / head['wall_s']:.3f}"),
    ]
    w0 = max(len(a) for a, _ in lines)
    for a, b in lines:
        print(f"  {a:<{w0}}  {b:>9}")

    print_table("2a) cost against patch area (1 pass); ratio = us/sim ms over the first row",
                [r for r, _ in area_rows], [again for _, again in area_rows])
    print_table(f"2b) cost against pass count ({areas[0][0]} x {areas[0][1]} mm); "
                "ratio = us/sim ms over the first row",
                [r for r, _ in pass_rows], [again for _, again in pass_rows])
    print("\n* reused from an earlier row of this run. sim s = t_end_s; wall s = the "
          "simulation's\n  wall_time_s from run_job's metrics; RTF = sim s / wall s; "
          "plan ms = plan_job;\n  build s = MakeGrindingJob(scenario), its own plan_job "
          "included. Goal: ratios near 1.0.")
    print(f"benchmark wall time {total:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
