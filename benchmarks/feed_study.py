"""Feed study of the job: cycle time, tool moment peak, force fluctuation and removal over
the feed speed, with corner blending and without (exact stops at every corner).

    python benchmarks/feed_study.py --out feed.json [--feeds 0.03 0.05 0.09 0.13 0.2]
        [--patch-mm 800 300 100 60] [--zones 10 0]

Each job is one zigzag pass of ``blade-patch`` on the given patch (default 100 x 60 mm: the
full 200 x 300 mm patch costs minutes a job on a shared machine), the F/T detail logged
every 1 ms so that the moment's peak is seen. Run from a tree without ``path.blend_zone_mm``
(before blending), it runs that tree's path (``--zones`` ignored). Measured, not asserted.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from drake_grind.job.run import run_job
from drake_grind.scenarios import load_scenario

KEYS = ("status", "path_time_s", "cycle_time_s", "grinding_time_s", "tool_moment_peak_Nm",
        "tool_moment_range_pct", "tool_moment_planned_Nm", "force_mean_N",
        "force_fluctuation_max_N", "force_error_rms_N", "removal_depth_mean_um",
        "removed_volume_mm3", "residual_mark_height_um", "grinding_speed_min_mm_per_s",
        "speed_dips", "dwell_extra_removal_max_pct", "blend_deviation_max_mm")


def _moment_peak(r) -> float | None:
    raw = r.detail.get("wrench_raw")
    if raw is None or not np.size(raw):
        return None
    sel = r.t_detail >= r.motion_start_s
    return float(np.abs(np.asarray(raw)[sel, 3:6]).max()) if sel.any() else None


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--feeds", type=float, nargs="+", default=[0.03, 0.05, 0.09, 0.13, 0.2])
    ap.add_argument("--zones", type=float, nargs="+", default=[10.0, 0.0])
    ap.add_argument("--patch-mm", type=float, nargs=4, default=[800, 300, 100, 60])
    args = ap.parse_args(argv)
    base = [f"workpiece.patch_mm=[{', '.join(f'{v:g}' for v in args.patch_mm)}]",
            "log.detail_period=0.001"]
    blended = hasattr(load_scenario("blade-patch").path, "blend_zone_mm")
    zones = args.zones if blended else [None]
    rows = []
    for zone in zones:
        for v in args.feeds:
            sets = base + [f"path.feed_speed={v:g}"]
            if zone is not None:
                sets.append(f"path.blend_zone_mm={zone:g}")
            row = {"feed_speed_m_per_s": v, "blend_zone_mm": zone}
            t0 = time.perf_counter()
            try:
                r = run_job(load_scenario("blade-patch", sets))
            except ValueError as e:  # refused at planning
                row.update(status=f"refused: {e}")
            else:
                row.update({k: r.metrics.get(k) for k in KEYS})
                row["tool_moment_peak_Nm"] = _moment_peak(r)
                row["wall_s"] = time.perf_counter() - t0
            rows.append(row)
            print(json.dumps(row), flush=True)
            with open(args.out, "w") as f:
                json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
