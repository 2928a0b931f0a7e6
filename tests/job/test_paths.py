"""Tests for drake_grind.job.paths (paper Sections 2.2, 4.3 and 5.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure
from pydrake.math import RigidTransform, RollPitchYaw

from drake_grind.job.paths import (
    PAPER_PATCH,
    ScanPath,
    hilbert_path,
    plot_path,
    spiral_path,
    zigzag_path,
    zigzag_path_mm,
)
from drake_grind.job.taught_path import GrindSurface, TaughtPath, check_reach, tcp_poses
from drake_grind.models.contact import min_tilt_angle

D75 = 0.075
R_WHEEL = D75 / 2.0


# --- test-local surfaces implementing the GrindSurface protocol ----------------------------

class Plane:
    """z = 0 in P, normal +z, tool above; the patch |x| <= half_x, |y| <= half_y."""

    def __init__(self, half_x=0.5, half_y=0.5):
        self.half_x, self.half_y = half_x, half_y

    def point(self, x, y):
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        return np.stack([x, y, np.zeros_like(x)], axis=-1)

    def normal(self, x, y):
        x = np.asarray(x, float)
        return np.broadcast_to([0.0, 0.0, 1.0], x.shape + (3,))

    def principal_curvatures(self, x, y):
        x = np.asarray(x, float)
        z = np.zeros(x.shape)
        return (z, z, np.broadcast_to([1.0, 0.0, 0.0], x.shape + (3,)),
                np.broadcast_to([0.0, 1.0, 0.0], x.shape + (3,)))

    def contains(self, x, y):
        return (np.abs(np.asarray(x)) <= self.half_x) & (np.abs(np.asarray(y)) <= self.half_y)


class ConcaveCylinder:
    """Trough of radius R about the line (0, y, R): z = R - sqrt(R^2 - x^2), open toward +z.

    Curvature 1/R across (in the xz plane, d1), 0 along the axis (d2 = +y).
    """

    def __init__(self, radius=0.5, half_x=0.2, half_y=0.5):
        self.R, self.half_x, self.half_y = radius, half_x, half_y

    def point(self, x, y):
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        return np.stack([x, y, self.R - np.sqrt(self.R**2 - x**2)], axis=-1)

    def normal(self, x, y):
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        return np.stack([-x, np.zeros_like(x), np.sqrt(self.R**2 - x**2)], axis=-1) / self.R

    def principal_curvatures(self, x, y):
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        d1 = np.stack([np.sqrt(self.R**2 - x**2), np.zeros_like(x), x], axis=-1) / self.R
        d2 = np.broadcast_to([0.0, 1.0, 0.0], x.shape + (3,))
        # Deliberately return the smaller curvature first: tcp_poses picks the larger |k|.
        return np.zeros(x.shape), np.full(x.shape, 1.0 / self.R), d2, d1

    def contains(self, x, y):
        return (np.abs(np.asarray(x)) <= self.half_x) & (np.abs(np.asarray(y)) <= self.half_y)


def _line(xy) -> ScanPath:
    return ScanPath(xy=np.asarray(xy, float), kind="custom")


# --- zigzag: closed form ---------------------------------------------------------------------

@pytest.mark.parametrize(
    "patch, s, g, f, n_tracks, per_track, track_len",
    [
        # The paper's case, 200 x 300 mm: tracks along the 300 mm side.
        (PAPER_PATCH, 0.020, 0.025, 0.020, 11, 13, 0.300),
        # Tracks along x (the longer side), 0.25 / 0.03 not an integer: floor rule.
        ((0.1, -0.05, 0.50, 0.25), 0.030, 0.050, 0.010, 9, 11, 0.500),
    ])
def test_zigzag_closed_form(patch, s, g, f, n_tracks, per_track, track_len):
    p = zigzag_path(patch, track_spacing=s, grinding_step=g, feed_step=f)
    W = min(patch[2], patch[3])
    assert n_tracks == math.floor(W / s + 1e-9) + 1
    n_feed = math.ceil(s / f - 1e-9)
    assert p.meta["n_tracks"] == n_tracks
    assert p.meta["points_per_track"] == per_track
    assert p.n_points == n_tracks * per_track + (n_tracks - 1) * (n_feed - 1)
    np.testing.assert_allclose(p.length, n_tracks * track_len + (n_tracks - 1) * s,
                               rtol=1e-12)
    tracks = p.runs("track")
    assert len(tracks) == n_tracks
    across = 0 if patch[3] > patch[2] else 1   # coordinate that is constant on a track
    for i, tr in enumerate(tracks):
        assert tr.shape == (per_track, 2)
        np.testing.assert_allclose(tr[:, across], patch[across] + i * s, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(np.diff(tr, axis=0), axis=1),
                                   track_len / (per_track - 1), rtol=1e-12)
    np.testing.assert_allclose(p.segment_lengths("track"), track_len / (per_track - 1),
                               rtol=1e-12)
    np.testing.assert_allclose(p.segment_lengths("feed"), s / n_feed, rtol=1e-12)
    np.testing.assert_allclose(p.xy[0], patch[:2], atol=0)
    # Boustrophedon: consecutive tracks run in opposite directions.
    along = 1 - across
    signs = [np.sign(tr[-1, along] - tr[0, along]) for tr in tracks]
    np.testing.assert_array_equal(signs, [(-1.0) ** i for i in range(n_tracks)])


def test_zigzag_paper_mm_helper_and_coverage():
    p = zigzag_path_mm((0, 0, 200, 300))
    assert p.n_points == 143
    np.testing.assert_allclose(p.length, 3.5, rtol=1e-12)
    np.testing.assert_allclose(p.as_mm()[[0, 12, 13]], [[0, 0], [0, 300], [20, 300]], atol=1e-9)
    np.testing.assert_array_equal(np.unique(p.segment_kinds), ["feed", "track"])
    assert np.all(p.point_kinds == "track")   # 20 mm feed step: no point inside a feed move
    np.testing.assert_allclose(p.coverage(R_WHEEL, resolution=2e-3), 1.0, atol=0)
    # Closed form for a thin wheel (r = 5 mm): 9 full + 2 half 10 mm strips, plus the
    # 5 mm-wide strips of the 10 feed moves between the track strips.
    expected = ((9 * 10 + 2 * 5) * 300 + 10 * 10 * 5) / (200 * 300)
    np.testing.assert_allclose(p.coverage(0.005, resolution=5e-4), expected, atol=2e-3)


def test_zigzag_options():
    # Finer feed discretisation: 4 feed segments per 20 mm move, 3 intermediate feed points.
    p = zigzag_path(PAPER_PATCH, track_spacing=0.02, grinding_step=0.025, feed_step=0.005)
    assert p.n_points == 143 + 10 * 3
    assert np.sum(p.point_kinds == "feed") == 30
    np.testing.assert_allclose(p.length, 3.5, rtol=1e-12)
    # direction="x": 16 tracks of 200 mm with 9 points each.
    q = zigzag_path(PAPER_PATCH, track_spacing=0.02, grinding_step=0.025, direction="x")
    assert (q.meta["n_tracks"], q.meta["points_per_track"]) == (16, 9)
    np.testing.assert_allclose(q.length, 16 * 0.2 + 15 * 0.02, rtol=1e-12)
    # fit_tracks: 210 mm across at <= 20 mm -> 12 tracks at 210/11 mm, both edges tracked.
    r = zigzag_path((0, 0, 0.21, 0.3), track_spacing=0.02, grinding_step=0.025,
                    feed_step=0.02, fit_tracks=True)
    assert r.meta["n_tracks"] == 12
    np.testing.assert_allclose(r.meta["track_pitch"], 0.21 / 11, rtol=1e-12)
    np.testing.assert_allclose(r.xy[:, 0].max(), 0.21, rtol=1e-12)


@pytest.mark.parametrize("kwargs, match", [
    (dict(track_spacing=0.0, grinding_step=0.025), "track_spacing must be > 0"),
    (dict(track_spacing=0.25, grinding_step=0.025), r"track_spacing must be in \(0, 0.2\]"),
    (dict(track_spacing=0.02, grinding_step=0.4), r"grinding_step must be in \(0, 0.3\]"),
    (dict(track_spacing=0.02, grinding_step=0.025, feed_step=0.03), "feed_step"),
    (dict(track_spacing=0.02, grinding_step=0.025, direction="z"), "direction must be one of"),
])
def test_zigzag_rejects_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        zigzag_path(PAPER_PATCH, **kwargs)


@pytest.mark.parametrize("patch, match", [
    ((0, 0, 0.2), "patch must be"),
    ((0, 0, -0.2, 0.3), "patch width must be > 0"),
    ((0, 0, 0.2, float("nan")), "patch height is NaN"),
])
def test_bad_patch(patch, match):
    with pytest.raises(ValueError, match=match):
        zigzag_path(patch, track_spacing=0.02, grinding_step=0.025)


def test_misspelled_keyword_raises():
    with pytest.raises(TypeError):
        zigzag_path(PAPER_PATCH, track_spacing=0.02, grinding_stepp=0.025)


# --- spiral and Hilbert ------------------------------------------------------------------------

def _inside(p: ScanPath, patch, tol=1e-12):
    x0, y0, w, h = patch
    return (np.all(p.xy[:, 0] >= x0 - tol) and np.all(p.xy[:, 0] <= x0 + w + tol)
            and np.all(p.xy[:, 1] >= y0 - tol) and np.all(p.xy[:, 1] <= y0 + h + tol))


def test_spiral_geometry_and_coverage():
    p = spiral_path(PAPER_PATCH, spacing=0.02, step=0.025)
    assert _inside(p, PAPER_PATCH)
    assert p.coverage(R_WHEEL, resolution=2e-3) > 0.95
    # Legs W, H, W, H-s, W-s, ... : the first corners, and length in closed form.
    np.testing.assert_allclose(p.xy[0], [0.0, 0.0], atol=0)
    seg = np.diff(p.xy, axis=0)
    cross = seg[:-1, 0] * seg[1:, 1] - seg[:-1, 1] * seg[1:, 0]
    turns = np.flatnonzero(np.abs(cross) > 1e-12) + 1
    corners = p.xy[np.concatenate([[0], turns, [p.n_points - 1]])]
    np.testing.assert_allclose(corners[:6], [[0, 0], [0.2, 0], [0.2, 0.3], [0, 0.3],
                                             [0, 0.02], [0.18, 0.02]], atol=1e-12)
    legs = np.linalg.norm(np.diff(corners, axis=0), axis=1)
    k = np.arange(legs.size)
    expected = np.where(k % 2 == 1, 0.3 - 0.02 * ((k - 1) // 2),
                        np.where(k == 0, 0.2, 0.2 - 0.02 * (k // 2 - 1)))
    np.testing.assert_allclose(legs, expected, atol=1e-12)
    np.testing.assert_allclose(p.length, expected.sum(), rtol=1e-12)
    assert np.all(p.segment_lengths() <= 0.025 + 1e-12)
    assert np.all(p.segment_kinds == "track")


def test_spiral_rejects_spacing_larger_than_patch():
    with pytest.raises(ValueError, match=r"spacing must be in \(0, 0.2\]"):
        spiral_path(PAPER_PATCH, spacing=0.25, step=0.025)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_hilbert_point_count_and_steps(order):
    patch = (0.01, 0.02, 0.2, 0.3)   # non-square: x and y scaled independently
    p = hilbert_path(patch, order=order)
    assert p.n_points == 4**order
    assert _inside(p, patch)
    cw, ch = 0.2 / 2**order, 0.3 / 2**order
    seg = np.abs(np.diff(p.xy, axis=0))
    # Each step moves exactly one cell along x or along y.
    is_x = seg[:, 1] < 1e-12
    np.testing.assert_allclose(seg[is_x, 0], cw, rtol=1e-12)
    np.testing.assert_allclose(seg[~is_x, 1], ch, rtol=1e-12)
    np.testing.assert_allclose(seg[~is_x, 0], 0.0, atol=1e-12)
    # Every cell centre is visited once.
    assert np.unique(np.round(p.xy, 12), axis=0).shape[0] == 4**order


def test_hilbert_from_spacing_covers_patch():
    p = hilbert_path(PAPER_PATCH, spacing=0.02)
    assert p.meta["order"] == 4   # 300 mm / 2^4 = 18.75 mm <= 20 mm < 37.5 mm
    assert p.n_points == 256
    assert _inside(p, PAPER_PATCH)
    assert p.coverage(R_WHEEL, resolution=2e-3) > 0.95
    q = hilbert_path(PAPER_PATCH, order=4, max_step=0.005)
    assert np.all(q.segment_lengths() <= 0.005 + 1e-12)
    np.testing.assert_allclose(q.length, p.length, rtol=1e-12)
    with pytest.raises(ValueError, match="exactly one of order and spacing"):
        hilbert_path(PAPER_PATCH, order=3, spacing=0.02)
    with pytest.raises(ValueError, match=r"order must be an integer in \[1, 10\]"):
        hilbert_path(PAPER_PATCH, order=0)


# --- TCP poses -----------------------------------------------------------------------------

def test_plane_tool_axis_is_minus_normal_and_tilt_is_margin():
    plane = Plane()
    assert isinstance(plane, GrindSurface)
    path = zigzag_path((-0.1, -0.15, 0.2, 0.3), track_spacing=0.05, grinding_step=0.05)
    tp = tcp_poses(plane, path)
    assert isinstance(tp, TaughtPath) and tp.n_points == path.n_points
    np.testing.assert_allclose(tp.tilt_angle, 0.0, atol=0)
    assert np.all(np.isinf(tp.curvature_radius))
    for i, X in enumerate(tp.X_WT):
        R = X.rotation().matrix()
        np.testing.assert_allclose(R[:, 2], [0, 0, -1], atol=1e-12)
        np.testing.assert_allclose(X.translation(), [*path.xy[i], 0.0], atol=1e-12)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    # x along the first direction of travel (+y), then the heading is kept on every
    # track; without keep_heading it follows the travel: the second track runs -y.
    first_of_track2 = path.meta["points_per_track"]
    for X in tp.X_WT:
        np.testing.assert_allclose(X.rotation().matrix()[:, 0], [0, 1, 0], atol=1e-12)
    tp_travel = tcp_poses(plane, path, keep_heading=False)
    np.testing.assert_allclose(tp_travel.X_WT[0].rotation().matrix()[:, 0], [0, 1, 0],
                               atol=1e-12)
    np.testing.assert_allclose(
        tp_travel.X_WT[first_of_track2].rotation().matrix()[:, 0], [0, -1, 0], atol=1e-12)

    tp3 = tcp_poses(plane, path, tilt_margin_deg=3.0)
    np.testing.assert_allclose(tp3.tilt_angle, math.radians(3.0), rtol=1e-12)
    z = np.array([X.rotation().matrix()[:, 2] for X in tp3.X_WT])
    np.testing.assert_allclose(np.degrees(np.arccos(-z[:, 2])), 3.0, rtol=1e-9)


def test_surface_frame_placement():
    X_WP = RigidTransform(RollPitchYaw(0.3, -0.2, 1.0), [1.0, -0.5, 0.8])
    path = _line([[0.0, 0.0], [0.0, 0.05]])
    tp = tcp_poses(Plane(), path, X_WP=X_WP)
    R_WP = X_WP.rotation().matrix()
    np.testing.assert_allclose(tp.X_WT[0].rotation().matrix()[:, 2], -R_WP[:, 2], atol=1e-12)
    np.testing.assert_allclose(tp.X_WT[1].translation(), X_WP @ np.array([0.0, 0.05, 0.0]),
                               atol=1e-12)


def test_concave_cylinder_tilt_and_axis():
    cyl = ConcaveCylinder(radius=0.5)
    path = _line([[x, y] for x in (-0.1, 0.0, 0.1) for y in (0.0, 0.025)])
    tp = tcp_poses(cyl, path, wheel_diameter=D75)
    theta = min_tilt_angle(0.5, 0.075)
    np.testing.assert_allclose(math.degrees(theta), 2.15, atol=5e-3)
    np.testing.assert_allclose(tp.tilt_angle, theta, rtol=1e-12)
    np.testing.assert_allclose(tp.curvature_radius, 0.5, rtol=1e-12)
    x, y = path.xy[:, 0], path.xy[:, 1]
    n = cyl.normal(x, y)
    d1 = cyl.principal_curvatures(x, y)[3]   # the curved direction
    for i, X in enumerate(tp.X_WT):
        R = X.rotation().matrix()
        z = R[:, 2]
        # Tool axis: -n tilted by theta toward +d1 (about d1 x n = -y at x = 0).
        np.testing.assert_allclose(z, -math.cos(theta) * n[i] + math.sin(theta) * d1[i],
                                   atol=1e-12)
        np.testing.assert_allclose(tp.tilt_axis_W[i], np.cross(d1[i], n[i]), atol=1e-12)
        np.testing.assert_allclose(tp.tilt_axis_W[i], [0, -1, 0], atol=1e-12)
        # The +d1 rim of the end face lifts off (moves toward the tool), the -d1 rim dips.
        face_dir = d1[i] - np.dot(d1[i], z) * z
        face_dir /= np.linalg.norm(face_dir)
        np.testing.assert_allclose(np.dot(R_WHEEL * face_dir, n[i]),
                                   R_WHEEL * math.sin(theta), rtol=1e-9)
    # Travel along the cylinder axis (+y) is already normal to z: x = +y.
    np.testing.assert_allclose(tp.X_WT[0].rotation().matrix()[:, 0], [0, 1, 0], atol=1e-12)


def test_tilt_margin_adds_to_the_minimum_tilt_on_a_curved_surface():
    cyl = ConcaveCylinder(radius=0.5)
    path = _line([[x, y] for x in (-0.1, 0.0, 0.1) for y in (0.0, 0.025)])
    theta = min_tilt_angle(0.5, D75)                    # 2.15 deg for R = 0.5 m
    tp = tcp_poses(cyl, path, wheel_diameter=D75, tilt_margin_deg=1.5)
    expected = theta + math.radians(1.5)
    np.testing.assert_allclose(tp.tilt_angle, expected, rtol=1e-12)
    n = cyl.normal(path.xy[:, 0], path.xy[:, 1])
    d1 = cyl.principal_curvatures(path.xy[:, 0], path.xy[:, 1])[3]
    for i, X in enumerate(tp.X_WT):
        z = X.rotation().matrix()[:, 2]
        # The axis is -n turned by theta_min + margin, in the same (curved) plane.
        np.testing.assert_allclose(z, -math.cos(expected) * n[i] + math.sin(expected) * d1[i],
                                   atol=1e-12)
        np.testing.assert_allclose(math.degrees(math.acos(-z @ n[i])),
                                   math.degrees(theta) + 1.5, rtol=1e-9)


def test_tilt_direction_kept_continuous():
    class FlippingCylinder(ConcaveCylinder):
        def principal_curvatures(self, x, y):
            k1, k2, d1, d2 = super().principal_curvatures(x, y)
            sign = np.where(np.arange(np.size(x)) % 2 == 0, 1.0, -1.0)[:, None]
            return k1, k2, d1, d2 * sign

    path = _line([[0.0, 0.01 * i] for i in range(4)])
    tp = tcp_poses(FlippingCylinder(), path)
    np.testing.assert_allclose(tp.tilt_axis_W, np.tile([0, -1, 0], (4, 1)), atol=1e-12)


def test_point_outside_surface_names_index_and_mm():
    path = _line([[0.0, 0.0], [0.05, 0.0], [0.19, 0.0], [0.25, 0.02], [0.3, 0.0]])
    with pytest.raises(ValueError,
                       match=r"path point 3 at \(x, y\) = \(250\.0, 20\.0\) mm is outside"):
        tcp_poses(ConcaveCylinder(half_x=0.2), path)


def test_radius_below_half_wheel_raises():
    with pytest.raises(ValueError, match=r"path point 0 .* must be > wheel_diameter/2"):
        tcp_poses(ConcaveCylinder(radius=0.03), _line([[0.0, 0.0]]))


def test_check_reach_names_first_unreachable():
    tp = tcp_poses(Plane(), _line([[0.0, 0.0], [0.04, 0.01], [0.06, 0.02], [0.08, 0.0]]))
    check_reach(tp.X_WT, lambda X: True)
    calls = []

    def reach(X):
        calls.append(X)
        return X.translation()[0] < 0.05

    with pytest.raises(ValueError, match=r"TCP pose 2 at p_WT = \(60\.0, 20\.0, 0\.0\) mm"):
        check_reach(tp, reach)
    assert len(calls) == 3   # stops at the first failure


def test_plot_path_returns_figure():
    p = zigzag_path_mm((0, 0, 200, 300), feed_step_mm=5)
    fig = plot_path(p)
    assert isinstance(fig, Figure)
    ax = fig.axes[0]
    labels = ax.get_legend_handles_labels()[1]
    assert {"track", "feed", "patch"} <= set(labels)
    np.testing.assert_allclose(ax.lines[0].get_xydata()[-1], [0.0, 300.0], atol=1e-9)
