"""Planning a grinding job: the surface, the patch, where the part sits, the scan path and
the taught TCP poses of every pass, and the real (displaced) part.
"""

from __future__ import annotations

import dataclasses as dc
import math
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from drake_grind.cell.robot_models import WHEEL_OUTER_RADIUS
from drake_grind.config import JobScenario
from drake_grind.job.paths import hilbert_path, spiral_path, zigzag_path
from drake_grind.job.slicer import plane_slicer_path
from drake_grind.job.taught_path import tcp_poses
from drake_grind.models.height_grid import HeightGridSurface
from drake_grind.models.mesh_surface import MeshPatchSurface
from drake_grind.models.workpiece import BladeSurface, Plane

__all__ = ["JobPlan", "plan_job"]



@dc.dataclass
class JobPlan:
    """Everything decided before the simulation: where the part is and where to go."""

    surface: object  # a workpiece.GraphSurface
    patch: tuple  # (x0, y0, width, height) on the surface, m
    X_WP: RigidTransform  # nominal pose of the workpiece frame P in the robot base
    X_WP_real: RigidTransform  # where the part really is (teaching/clamping error)
    path: object  # paths.ScanPath of one pass
    taught: object  # taught_path.TaughtPath of one pass (nominal)
    X_WT_all: list  # taught poses of all passes (alternating direction)
    pass_lengths: list  # path length of each pass, m
    exact_stops: list = dc.field(default_factory=list)  # indices into X_WT_all passed at rest

    @property
    def pass_reversals(self) -> list[int]:
        """Indices into ``X_WT_all`` of the taught points where one pass ends and the
        next, reversed, begins (the TCP stops there)."""
        n = len(self.X_WT_all)
        m = (n - 1) // len(self.pass_lengths) if self.pass_lengths else 0
        return [(k + 1) * m for k in range(len(self.pass_lengths) - 1)]


def _build_surface(scenario: JobScenario):
    wp = scenario.workpiece
    if wp.kind == "blade":
        surface = BladeSurface()
        default_patch = surface.paper_patch()
    elif wp.kind == "grid":
        if not Path(wp.grid_file).is_file():
            raise ValueError(f"workpiece.grid_file: no such file '{wp.grid_file}' "
                             "(a CSV or NPY/NPZ height grid, z over x, y in mm)")
        surface = HeightGridSurface.load(wp.grid_file)
        (x0, x1), (y0, y1) = surface.x_range, surface.y_range
        default_patch = (x0 + 0.05 * (x1 - x0), y0 + 0.05 * (y1 - y0),
                         0.9 * (x1 - x0), 0.9 * (y1 - y0))
    elif wp.kind == "mesh":
        where = ({"patch_polygon": 1e-3 * np.asarray(wp.patch_polygon_mm)}
                 if wp.patch_polygon_mm else
                 {"patch_point": 1e-3 * np.asarray(wp.patch_point_mm),
                  "patch_size": 1e-3 * np.asarray(wp.patch_size_mm)})
        surface = MeshPatchSurface.load(
            wp.mesh_path(), units=wp.mesh_units, patch_normal=wp.patch_normal,
            patch_x_axis=wp.patch_x_axis or None, knot_spacing=1e-3 * wp.mesh_knot_spacing_mm,
            margin=WHEEL_OUTER_RADIUS, wheel_diameter=2.0 * WHEEL_OUTER_RADIUS, **where)
        default_patch = surface.patch
    else:
        surface = Plane(x_range=(-0.5, 0.5), y_range=(-0.5, 0.5))
        default_patch = (-0.1, -0.15, 0.2, 0.3)
    patch = tuple(1e-3 * np.asarray(wp.patch_mm)) if wp.patch_mm else tuple(default_patch)
    x0, y0, w, h = patch
    (sx0, sx1), (sy0, sy1) = surface.x_range, surface.y_range
    if x0 < sx0 or y0 < sy0 or x0 + w > sx1 or y0 + h > sy1:
        raise ValueError(
            f"workpiece.patch_mm {np.round(1e3 * np.array(patch), 1).tolist()} leaves the "
            f"surface, whose domain is x in [{1e3 * sx0:.0f}, {1e3 * sx1:.0f}] mm, "
            f"y in [{1e3 * sy0:.0f}, {1e3 * sy1:.0f}] mm")
    return surface, patch


def _make_path(scenario: JobScenario, surface, patch):
    pc = scenario.path
    if pc.kind == "slicer":
        return plane_slicer_path(surface, patch, spacing=1e-3 * pc.track_spacing_mm,
                                 step=1e-3 * pc.grinding_step_mm,
                                 angle_deg=pc.slicer_angle_deg,
                                 feed_step=1e-3 * pc.feed_step_mm,
                                 polygon=getattr(surface, "polygon", None))
    if pc.kind == "zigzag":
        return zigzag_path(patch, track_spacing=1e-3 * pc.track_spacing_mm,
                           grinding_step=1e-3 * pc.grinding_step_mm,
                           feed_step=1e-3 * pc.feed_step_mm)
    if pc.kind == "spiral":
        return spiral_path(patch, spacing=1e-3 * pc.track_spacing_mm,
                           step=1e-3 * pc.grinding_step_mm)
    return hilbert_path(patch, order=pc.hilbert_order)


def _placement(surface, patch, centre_W) -> RigidTransform:
    """Pose of P so that the patch centre's surface point is at ``centre_W`` with its
    outward normal along +z of the robot base (the tool then points down)."""
    cx, cy = patch[0] + 0.5 * patch[2], patch[1] + 0.5 * patch[3]
    p_c = np.asarray(surface.point(cx, cy), dtype=float).reshape(3)
    n_c = np.asarray(surface.normal(cx, cy), dtype=float).reshape(3)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(n_c, z)
    s = float(np.linalg.norm(axis))
    angle = math.atan2(s, float(n_c @ z))
    R = RotationMatrix() if s < 1e-12 else RotationMatrix(AngleAxis(angle, axis / s))
    p = np.asarray(centre_W, dtype=float) - R.matrix() @ p_c
    return RigidTransform(R, p), p_c


def plan_job(scenario: JobScenario) -> JobPlan:
    """Surface, patch, placement, one pass of the path and the taught poses of all passes.

    Raises
    ------
    ValueError
        If the patch or a path point leaves the surface (naming the first bad
        point), or the plan is otherwise impossible.
    """
    scenario.validate()
    surface, patch = _build_surface(scenario)
    path = _make_path(scenario, surface, patch)
    X_WP, p_c = _placement(surface, patch, scenario.workpiece.patch_centre_xyz)
    taught = tcp_poses(surface, path, tilt_margin_deg=scenario.path.tilt_margin_deg, X_WP=X_WP)
    forward = list(taught.X_WT)
    n = len(forward)
    fine = scenario.path.exact_stops
    bad = [i for i in fine if not 1 <= i <= n - 2]
    if bad:
        raise ValueError(f"path.exact_stops: taught point {bad[0]} is not an interior point "
                         f"of the pass (1 to {n - 2})")
    X_all, lengths, exact = [], [], []
    for k in range(scenario.passes):
        poses = forward if k % 2 == 0 else forward[::-1]
        if X_all:
            poses = poses[1:]  # the reversed pass starts where the previous one ended
        offset = k * (n - 1)
        exact += sorted(offset + (i if k % 2 == 0 else n - 1 - i) for i in fine)
        X_all += poses
        lengths.append(path.length)
    # The real part: tilted about the patch centre and offset along the patch normal.
    d = scenario.disturbances
    tx, ty = (math.radians(a) for a in d.part_tilt_deg)
    R_err = RollPitchYaw(tx, ty, 0.0).ToRotationMatrix()
    X_err = RigidTransform(p_c) @ RigidTransform(R_err) @ RigidTransform(-p_c)
    X_err = RigidTransform([0.0, 0.0, 1e-3 * d.part_offset_mm]) @ X_err
    return JobPlan(surface=surface, patch=patch, X_WP=X_WP, X_WP_real=X_WP @ X_err, path=path,
                   taught=taught, X_WT_all=X_all, pass_lengths=lengths, exact_stops=exact)
