"""The plane-slicer raster: cuts at the track spacing, resampled along the surface."""

import math

import numpy as np
import pytest

from drake_grind.job.planning import plan_job
from drake_grind.job.slicer import plane_slicer_path
from drake_grind.models.workpiece import Cylinder, Plane
from drake_grind.scenarios import load_scenario

PATCH = (0.0, 0.0, 0.2, 0.3)


def test_cuts_along_x_on_a_plane_are_the_raster_of_the_patch():
    p = plane_slicer_path(Plane(), PATCH, spacing=0.02, step=0.025)
    tracks = p.runs("track")
    # 300 mm across at <= 20 mm: 15 cuts at 20 mm, inset 10 mm from each edge.
    assert p.meta["n_tracks"] == len(tracks) == 15
    np.testing.assert_allclose([t[0, 1] for t in tracks], 0.01 + 0.02 * np.arange(15),
                               atol=1e-12)
    for k, t in enumerate(tracks):
        # Each cut spans the patch (x from 0 to 0.2), alternately, at 8 equal 25 mm steps.
        np.testing.assert_allclose(t[[0, -1], 0], [0.0, 0.2] if k % 2 == 0 else [0.2, 0.0],
                                   atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(np.diff(t, axis=0), axis=1), 0.025,
                                   rtol=1e-9)
    # One feed segment joins each cut to the next: 14 of them, 20 mm each.
    np.testing.assert_allclose(p.segment_lengths("feed"), 0.02, rtol=1e-9)
    assert len(p.segment_lengths("feed")) == 14


def test_a_raster_at_an_angle_stays_in_the_patch_with_equal_pitch():
    p = plane_slicer_path(Plane(), PATCH, spacing=0.02, step=0.025, angle_deg=30.0,
                          feed_step=0.005)
    x0, y0, w, h = PATCH
    assert np.all((p.xy[:, 0] >= x0 - 1e-12) & (p.xy[:, 0] <= x0 + w + 1e-12))
    assert np.all((p.xy[:, 1] >= y0 - 1e-12) & (p.xy[:, 1] <= y0 + h + 1e-12))
    a = math.radians(30.0)
    c = np.array([-math.sin(a), math.cos(a)])
    offsets = [t @ c for t in p.runs("track")]
    for o in offsets:                      # every cut is one plane: constant offset
        np.testing.assert_allclose(o, o[0], atol=1e-12)
    pitch = np.diff([o[0] for o in offsets])
    np.testing.assert_allclose(pitch, pitch[0], rtol=1e-9)
    assert 0.0 < pitch[0] <= 0.02
    # The feed moves are split at <= 5 mm.
    assert p.segment_lengths("feed").max() <= 0.005 + 1e-12


def test_cuts_across_a_cylinder_are_resampled_along_its_arc():
    # A convex cylinder of radius R with its axis along y: a cut along x is a circular arc
    # of length R (asin(x1 / R) - asin(x0 / R)); equal steps of arc length are equal chords.
    R = 0.25
    cyl = Cylinder(R, axis="y", concave=False, x_range=(-0.12, 0.12), y_range=(-0.1, 0.1))
    patch = (-0.1, -0.05, 0.2, 0.1)
    p = plane_slicer_path(cyl, patch, spacing=0.02, step=0.025)
    arc = R * (math.asin(0.1 / R) - math.asin(-0.1 / R))
    np.testing.assert_allclose(p.meta["arc_lengths"], arc, rtol=1e-6)
    n = math.ceil(arc / 0.025)
    for t in p.runs("track"):
        assert len(t) == n + 1
        chords = np.linalg.norm(np.diff(cyl.point(t[:, 0], t[:, 1]), axis=0), axis=1)
        np.testing.assert_allclose(chords, 2 * R * math.sin(arc / n / (2 * R)), rtol=1e-5)
    # The steps in the plane shrink where the surface slopes (toward |x| = 0.1).
    t = p.runs("track")[0]
    dx = np.abs(np.diff(t[:, 0]))
    assert dx[0] < dx[len(dx) // 2]


def test_bad_arguments_name_the_field():
    with pytest.raises(ValueError, match=r"angle_deg must be in \[-90.0, 90.0\] deg"):
        plane_slicer_path(Plane(), PATCH, spacing=0.02, step=0.025, angle_deg=120.0)
    with pytest.raises(ValueError, match="spacing must be > 0 m"):
        plane_slicer_path(Plane(), PATCH, spacing=0.0, step=0.025)
    with pytest.raises(ValueError, match="path.slicer_angle_deg must be in"):
        load_scenario("blade-mesh", ["path.kind=slicer", "path.slicer_angle_deg=100"])


def test_slicer_on_the_mesh_plans_the_tool_axis_and_tilt_like_the_zigzag():
    zig = plan_job(load_scenario("blade-mesh"))
    sl = plan_job(load_scenario("blade-mesh", ["path.kind=slicer"]))
    assert sl.path.kind == "slicer" and sl.path.meta["n_tracks"] == 15
    # The same patch and curvature: theta_min over the slicer's points spans the zigzag's.
    lo, hi = zig.taught.tilt_angle.min(), zig.taught.tilt_angle.max()
    assert lo - 5e-4 <= sl.taught.tilt_angle.min() and sl.taught.tilt_angle.max() <= hi + 5e-4
    # Along the surface, the steps of a cut are <= 25 mm (the grinding step).
    steps = np.asarray(sl.path.meta["grinding_steps"])
    assert np.all(steps <= 0.025 + 1e-12) and np.all(steps > 0.02)


@pytest.mark.parametrize("kind", ["spiral", "hilbert"])
def test_the_other_paths_plan_on_the_mesh_too(kind):
    zig = plan_job(load_scenario("blade-mesh"))
    p = plan_job(load_scenario("blade-mesh", [f"path.kind={kind}"]))
    assert p.path.kind == kind
    # Inside the fitted patch, every point gets a tool axis 0.4 to 0.6 deg off the normal
    # (theta_min of the Zone 3 radii, 1.9 to 2.5 m), as the zigzag's.
    x0, y0, w, h = p.patch
    assert np.all((p.path.xy[:, 0] >= x0 - 1e-9) & (p.path.xy[:, 0] <= x0 + w + 1e-9))
    lo, hi = zig.taught.tilt_angle.min(), zig.taught.tilt_angle.max()
    assert lo - 5e-4 <= p.taught.tilt_angle.min() and p.taught.tilt_angle.max() <= hi + 5e-4
    z_W = np.array([X.rotation().col(2) for X in p.X_WT_all])
    assert np.all(z_W[:, 2] < -0.99)      # the tool points down at the part placed normal-up


def _inside(poly, xy):
    from matplotlib.path import Path

    return Path(poly).contains_points(xy, radius=1e-9) | Path(poly).contains_points(
        xy, radius=-1e-9)


def _on_boundary(poly, p):
    a, b = poly, np.roll(poly, -1, axis=0)
    t = np.clip(np.sum((p - a) * (b - a), axis=1) / np.sum((b - a) ** 2, axis=1), 0, 1)
    return np.min(np.linalg.norm(a + t[:, None] * (b - a) - p, axis=1))


def test_cuts_clipped_to_a_polygon_start_and_end_on_its_boundary():
    tri = np.array([[0.0, 0.0], [0.2, 0.0], [0.0, 0.3]])
    p = plane_slicer_path(Plane(), PATCH, spacing=0.02, step=0.025, polygon=tri)
    assert np.all(_inside(tri, p.xy))
    for t in p.runs("track"):
        assert _on_boundary(tri, t[0]) < 1e-9 and _on_boundary(tri, t[-1]) < 1e-9
    # Along y the triangle spans 300 mm: 15 cuts, the one at y = 10 mm 193.3 mm long.
    assert p.meta["n_tracks"] == 15
    np.testing.assert_allclose(p.meta["arc_lengths"][0], 0.2 * (1 - 0.01 / 0.3), rtol=1e-9)


def test_a_concave_polygon_gives_a_track_per_piece_of_a_cut():
    # A U shape: cuts through its two arms (y > 0.1) cross it twice.
    u = np.array([[0, 0], [0.2, 0], [0.2, 0.3], [0.14, 0.3], [0.14, 0.1], [0.06, 0.1],
                  [0.06, 0.3], [0, 0.3]], dtype=float)
    p = plane_slicer_path(Plane(), PATCH, spacing=0.02, step=0.025, polygon=u)
    assert np.all(_inside(u, p.xy))
    ys = np.array([t[0, 1] for t in p.runs("track")])
    # 5 cuts below y = 0.1 (whole width), 10 above it in two pieces each: 25 tracks.
    assert p.meta["n_tracks"] == 25
    assert np.sum(ys < 0.1) == 5 and np.sum(ys > 0.1) == 20


def test_a_polygon_patch_on_the_mesh_is_ground_by_the_slicer():
    # The shipped scan, its patch given as a quadrilateral in the mesh frame (mm).
    quad = [[800, 220, 84], [960, 200, 85], [960, 470, 100], [820, 480, 100]]
    keys = ["workpiece.patch_point_mm=[]", "workpiece.patch_size_mm=[]",
            f"workpiece.patch_polygon_mm={quad}"]
    with pytest.raises(ValueError, match="patch_polygon_mm is ground by path.kind: slicer"):
        load_scenario("blade-mesh", keys)
    plan = plan_job(load_scenario("blade-mesh", keys + ["path.kind=slicer"]))
    poly = plan.surface.polygon
    assert poly.shape == (4, 2) and np.all(_inside(poly, plan.path.xy))
    # The polygon's corners, mapped back to the mesh frame, are the given ones in x and y
    # (their z is wherever the plane of the patch is, not the surface).
    p_M = plan.surface.to_mesh_frame(np.column_stack([poly, np.zeros(4)]))
    n = plan.surface.X_MP[:3, 2]
    q = 1e-3 * np.asarray(quad, dtype=float)
    # Each given corner lies on the line through its mapped point along the plane normal.
    d = q - p_M
    np.testing.assert_allclose(np.linalg.norm(d - np.outer(d @ n, n), axis=1), 0.0, atol=1e-9)
    x0, y0, w, h = plan.patch
    assert np.all(poly >= [x0 - 1e-9, y0 - 1e-9]) and np.all(poly <= [x0 + w + 1e-9,
                                                                        y0 + h + 1e-9])
