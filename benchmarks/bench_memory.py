"""How a job's memory and outputs grow with its passes, beside a baseline tree.

On a 60 x 40 mm patch of the blade (``compensation.mode=model``), with 1 and ``--passes``
passes, each in a fresh process, in this tree and ``--baseline``:

- the resident memory while the job simulates (``run_job``, sampled at every progress
  report: at its first report and at the end of the simulation), and its growth per pass;
- ``drake-grind run``: its peak resident memory (``ru_maxrss``: the outputs and plots
  included) and the size of what it wrote (signals, replay, all files) per pass.

Figures, not assertions.

    python benchmarks/bench_memory.py [--baseline DIR] [--passes 4]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
PATCH = ["--set", "workpiece.patch_mm=[800, 300, 60, 40]", "--set", "compensation.mode=model"]

_WORKER = """
import json, resource, sys
sys.path.insert(0, {tree!r})
import drake_grind
assert drake_grind.__file__.startswith({tree!r}), drake_grind.__file__
from drake_grind.cli import main
code = main({argv!r})
print("RESULT " + json.dumps({{"exit": code,
      "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}}))
"""


_SIM_WORKER = """
import json, os, sys
sys.path.insert(0, {tree!r})
import drake_grind
assert drake_grind.__file__.startswith({tree!r}), drake_grind.__file__
try:
    from drake_grind.job.run import run_job
except ImportError:
    from drake_grind.job import run_job
from drake_grind.scenarios import load_scenario
page = os.sysconf("SC_PAGE_SIZE")
rss = []
def progress(x):
    with open("/proc/self/statm") as f:
        rss.append(int(f.read().split()[1]) * page / 2**20)
sc = load_scenario("blade-patch", ["workpiece.patch_mm=[800, 300, 60, 40]",
                                   "compensation.mode=model", "passes={passes}"])
run_job(sc, progress=progress)
print("RESULT " + json.dumps({{"rss_start_mb": rss[0], "rss_end_mb": rss[-1]}}))
"""


def _simulate(tree: Path, passes: int) -> dict:
    p = subprocess.run([sys.executable, "-c", _SIM_WORKER.format(tree=str(tree),
                                                                 passes=passes)],
                       capture_output=True, text=True, cwd=str(tree))
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
    if not lines:
        raise RuntimeError(f"{tree}: {p.stderr[-2000:]}")
    return json.loads(lines[-1][7:])


def _run(tree: Path, passes: int) -> dict:
    with tempfile.TemporaryDirectory() as out:
        argv = ["run", "--passes", str(passes), "--out", out, *PATCH]
        p = subprocess.run([sys.executable, "-c", _WORKER.format(tree=str(tree), argv=argv)],
                           capture_output=True, text=True, cwd=str(tree))
        lines = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
        if not lines:
            raise RuntimeError(f"{tree}: {p.stderr[-2000:]}")
        res = json.loads(lines[-1][7:])
        files = [f for f in Path(out).rglob("*") if f.is_file()]
        size = {f.name: f.stat().st_size for f in files}
    res["signals_mb"] = sum(v for k, v in size.items() if k.startswith("signals")) / 1e6
    res["replay_mb"] = size.get("replay.html", 0) / 1e6
    res["all_mb"] = sum(size.values()) / 1e6
    res.update(_simulate(tree, passes))
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", type=Path)
    ap.add_argument("--passes", type=int, default=4)
    args = ap.parse_args(argv)
    trees = {"this": HERE} if args.baseline is None else {"baseline": args.baseline.resolve(),
                                                          "this": HERE}
    print(f"drake-grind run blade-patch, 60 x 40 mm patch, 1 and {args.passes} passes")
    head = f"{'':34s}" + "".join(f"{n:>12s}" for n in trees)
    print(head)
    print("-" * len(head))
    rows = {n: (_run(t, 1), _run(t, args.passes)) for n, t in trees.items()}
    k = args.passes - 1

    def line(label, fn, spec=".1f"):
        print(f"{label:34s}" + "".join(f"{format(fn(*rows[n]), spec):>12s}" for n in trees))

    line("simulating, 1 pass: start (MB)", lambda a, b: a["rss_start_mb"])
    line("  end of the simulation (MB)", lambda a, b: a["rss_end_mb"])
    line(f"simulating, {args.passes} passes: end (MB)", lambda a, b: b["rss_end_mb"])
    line("  growth per pass (MB)",
         lambda a, b: ((b["rss_end_mb"] - b["rss_start_mb"])
                       - (a["rss_end_mb"] - a["rss_start_mb"]))
         / k, ".2f")
    line("drake-grind run, peak, 1 pass (MB)", lambda a, b: a["maxrss_mb"])
    line(f"  peak, {args.passes} passes (MB)", lambda a, b: b["maxrss_mb"])
    line("  peak growth per pass (MB)", lambda a, b: (b["maxrss_mb"] - a["maxrss_mb"]) / k,
         ".2f")
    line("signals written per pass (MB)", lambda a, b: (b["signals_mb"] - a["signals_mb"]) / k,
         ".2f")
    line("replay per pass (MB)", lambda a, b: (b["replay_mb"] - a["replay_mb"]) / k, ".2f")
    line(f"all outputs, {args.passes} passes (MB)", lambda a, b: b["all_mb"], ".2f")
    print("exit codes: " + ", ".join(f"{n} {a['exit']}/{b['exit']}" for n, (a, b) in rows.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
