"""Cost of a mesh workpiece: reading and fitting the shipped scan, planning on it, and one job
on it against the same job on the analytic blade.

Measures:

1. ``load_mesh`` of ``urdf/workpieces/blade_patch.stl`` (16 800 triangles, mm) and the fit of
   its 200 x 300 mm patch (:class:`drake_grind.models.mesh_surface.MeshPatchSurface`: the
   selection, checks, coverage grid and spline), best of ``--repeats``;
2. ``plan_job`` of ``blade-mesh`` (zigzag) and of ``blade-patch``;
3. with ``--job``: one pass over a 60 x 40 mm patch of each (``compensation.mode=model``),
   the simulation's wall time and real-time factor as ``run_job`` reports them. The mesh
   surface has no compiled contact kernel (the numpy path serves it; the analytic blade's
   kernel is ~10x cheaper on 25 points, README "Performance"), so this shows what that costs.

Timings are reported, never asserted: these machines are shared and timings are noisy.

    python benchmarks/bench_mesh.py [--job] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from drake_grind.job.planning import plan_job
from drake_grind.models.mesh_files import BLADE_MESH_URL, load_mesh
from drake_grind.models.mesh_surface import MeshPatchSurface
from drake_grind.models.workpiece import BladeSurface
from drake_grind.scenarios import load_scenario
from drake_grind.validation import check_model_file


def _best(fn, repeats):
    best, out = float("inf"), None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--job", action="store_true", help="also run one short job on each")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    path = check_model_file("mesh", BLADE_MESH_URL, (".stl",))
    wp = load_scenario("blade-mesh").workpiece
    t_load, (V, F) = _best(lambda: load_mesh(path, units="mm"), args.repeats)
    t_fit, m = _best(lambda: MeshPatchSurface(
        V, F, patch_point=1e-3 * np.asarray(wp.patch_point_mm), patch_normal=wp.patch_normal,
        patch_size=1e-3 * np.asarray(wp.patch_size_mm), patch_x_axis=wp.patch_x_axis,
        knot_spacing=1e-3 * wp.mesh_knot_spacing_mm), args.repeats)
    print(f"load_mesh {path.name}: {1e3 * t_load:.0f} ms ({len(F)} triangles)")
    print(f"fit of the 200 x 300 mm patch: {1e3 * t_fit:.0f} ms ({m.n_triangles} triangles, "
          f"{m.n_fit_points} vertices; residual RMS {1e6 * m.fit_rms:.1f} um)")
    for name in ("blade-mesh", "blade-patch"):
        sc = load_scenario(name)
        t_plan, plan = _best(lambda sc=sc: plan_job(sc), args.repeats)
        print(f"plan_job {name}: {1e3 * t_plan:.0f} ms ({plan.path.n_points} taught points)")
    if args.job:
        from drake_grind.job.run import run_job

        b = BladeSurface()
        p, n = 1e3 * np.asarray(b.point(0.83, 0.32)), np.asarray(b.normal(0.83, 0.32))
        runs = {"blade-mesh": ["compensation.mode=model",
                               f"workpiece.patch_point_mm=[{p[0]}, {p[1]}, {p[2]}]",
                               f"workpiece.patch_normal=[{n[0]}, {n[1]}, {n[2]}]",
                               "workpiece.patch_size_mm=[60, 40]"],
                "blade-patch": ["compensation.mode=model", "workpiece.patch_mm=[800, 300, 60, 40]"]}
        for name, ov in runs.items():
            m = run_job(load_scenario(name, ov)).metrics
            print(f"one pass, 60 x 40 mm, {name}: {m['wall_time_s']:.1f} s wall, real-time "
                  f"factor {m['real_time_factor']:.2f}")


if __name__ == "__main__":
    main()
