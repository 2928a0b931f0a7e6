"""Benchmark the hydroelastic contact-pressure rig: build time per mesh, solve time per case.

For each mesh resolution, builds :class:`drake_grind.cell.contact_pressure.WheelContactRig`
with a plane and a 200 mm trough, solves a few cases at 16 N and prints the build time, the
solve time and contact queries of each case, and the penetration beside the mesh-free
reference of the same law (:func:`drake_grind.models.pressure_field.foundation_pressure_field`),
so that speed and accuracy are read together. Timings are reported, never asserted.

Usage::

    python benchmarks/bench_contact_pressure.py [--meshes coarse default fine]
"""

from __future__ import annotations

import argparse
import math
import platform

from drake_grind.cell.contact_pressure import (
    DEFAULT_WHEEL,
    WheelContactRig,
    concave_cylinder,
    flat_plane,
)
from drake_grind.models.pressure_field import foundation_pressure_field

CASES = (("plane", 0.0), ("plane", 2.0), ("R200", 0.0), ("R200", 4.0))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--meshes", nargs="+", default=["coarse", "default"],
                   choices=("coarse", "default", "fine"))
    p.add_argument("--force", type=float, default=16.0, help="normal force, N")
    args = p.parse_args(argv)
    surfaces = {"plane": flat_plane(), "R200": concave_cylinder(0.2)}
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    refs = {}
    for label, m in CASES:
        s = surfaces[label]
        tilt = m * DEFAULT_WHEEL.min_tilt_angle(1.0 if s.is_flat else s.radius)
        refs[(label, m)] = (tilt, foundation_pressure_field(s, tilt, args.force).penetration)
    for name in args.meshes:
        rig = WheelContactRig(list(surfaces.values()), mesh=name)
        print(f"\n{name}: {len(rig.mesh.tetrahedra)} tetrahedra, build {rig.build_time:.2f} s")
        for label, m in CASES:
            tilt, ref = refs[(label, m)]
            f = rig.solve(label, tilt, args.force)
            print(f"  {label:6s} tilt {math.degrees(tilt):6.2f} deg: solve "
                  f"{f.meta['solve_time_s']:6.3f} s ({f.meta['contact_queries']} queries, "
                  f"{f.pressure.size} polygons), penetration {f.penetration * 1e6:9.4f} um, "
                  f"reference {ref * 1e6:9.4f} um ({100 * (f.penetration / ref - 1):+.2f} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
