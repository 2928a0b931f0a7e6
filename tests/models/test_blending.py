"""models.blending: the corner zones, their clipping, the quintic blend and its deviation
from the taught corner, exact stops."""
import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from drake_grind.models.blending import BlendedPath, blend_deviation


def _poses(points):
    return [RigidTransform(np.asarray(p, dtype=float)) for p in points]


def _corner(angle_deg, leg=0.1):
    """Two legs of ``leg`` m meeting at the origin, turning by ``angle_deg``."""
    a = math.radians(angle_deg)
    return _poses([(-leg, 0, 0), (0, 0, 0), (leg * math.cos(a), leg * math.sin(a), 0)])


def _dense(path, n=200001):
    s = np.linspace(0.0, path.length, n)
    return s, path.position(s)


@pytest.mark.parametrize("angle_deg", [30.0, 90.0, 135.0])
def test_deviation_is_the_closed_form_three_eighths_d_sin_half_angle(angle_deg):
    zone = 0.01
    path = BlendedPath(_corner(angle_deg), zone)
    assert path.zones[1] == zone
    expected = 0.375 * zone * math.sin(math.radians(angle_deg) / 2)
    _, p = _dense(path)
    measured = np.linalg.norm(p, axis=1).min()      # the corner is the origin
    np.testing.assert_allclose(measured, expected, rtol=1e-6)
    np.testing.assert_allclose(path.deviation[1], expected, rtol=1e-12)
    # 90 degrees: 0.265 d
    if angle_deg == 90.0:
        np.testing.assert_allclose(blend_deviation(zone, math.pi / 2), 0.2652 * zone,
                                   rtol=1e-3)
    # The taught corner is passed at the blend's middle, the closest point.
    k = int(np.argmin(np.linalg.norm(p, axis=1)))
    s = np.linspace(0.0, path.length, p.shape[0])
    np.testing.assert_allclose(path.s_taught[1], s[k], atol=2 * path.length / p.shape[0])


def test_blend_is_tangent_and_uncurved_where_it_meets_the_segments():
    path = BlendedPath(_corner(90.0), 0.01)
    blend = next(pc for pc in path.pieces if pc.kind == "blend")
    h = 1e-6
    for s_edge, direction in ((blend.s0, (1, 0, 0)), (blend.s1, (0, 1, 0))):
        p = path.position(np.array([s_edge - h, s_edge, s_edge + h]))
        v = (p[2] - p[0]) / (2 * h)
        acc = (p[2] - 2 * p[1] + p[0]) / h**2
        np.testing.assert_allclose(v, direction, atol=1e-6)    # unit speed along the leg
        np.testing.assert_allclose(np.linalg.norm(acc), 0.0, atol=2e-2)  # vs 212 1/m inside
    k2, _ = path.blend_derivative_bounds(blend)
    np.testing.assert_allclose(k2, 212.13, rtol=1e-4)  # the blend's peak curvature, 1/m


def test_zone_is_clipped_at_half_of_each_adjacent_segment():
    # A 12 mm segment between two 90-degree corners: both zones 6 mm, meeting in its middle.
    path = BlendedPath(_poses([(0, 0, 0), (0.1, 0, 0), (0.1, 0.012, 0), (0.2, 0.012, 0)]),
                       0.01)
    np.testing.assert_allclose(path.zones, [0.0, 0.006, 0.006, 0.0], rtol=0, atol=1e-15)
    kinds = [pc.kind for pc in path.pieces]
    assert kinds == ["line", "blend", "blend", "line"]      # no line left between them
    np.testing.assert_allclose(path.pieces[1].s1, path.pieces[2].s0, rtol=0, atol=0)
    np.testing.assert_allclose(path.position(path.pieces[1].s1), [0.1, 0.006, 0], atol=1e-12)
    # A zone larger than the shorter segment's half is cut to it; smaller ones are kept.
    path = BlendedPath(_poses([(0, 0, 0), (0.1, 0, 0), (0.1, 0.05, 0)]), 0.004)
    np.testing.assert_allclose(path.zones[1], 0.004, rtol=0, atol=0)


def test_exact_stop_passes_through_the_taught_point():
    pts = [(0, 0, 0), (0.1, 0, 0), (0.1, 0.05, 0), (0.2, 0.05, 0)]
    path = BlendedPath(_poses(pts), 0.01, exact=[2])
    np.testing.assert_allclose(path.zones, [0.0, 0.01, 0.0, 0.0])
    assert path.stops == [0, 2, 3]
    np.testing.assert_allclose(path.position(path.s_taught[2]), pts[2], atol=1e-15)
    np.testing.assert_allclose(path.deviation[2], 0.0, atol=0)
    # zone 0: every corner is exact (a stop); a straight point is neither blended nor stopped
    path = BlendedPath(_poses(pts[:2] + [(0.2, 0, 0)]), 0.01)
    assert path.stops == [0, 2] and path.zones[1] == 0.0
    path = BlendedPath(_poses(pts), 0.0)
    assert path.stops == [0, 1, 2, 3]


def test_a_reversal_cannot_be_blended_and_stops():
    path = BlendedPath(_poses([(0, 0, 0), (0.1, 0, 0), (0.05, 0, 0)]), 0.01)
    assert path.zones[1] == 0.0 and path.stops == [0, 1, 2]
    np.testing.assert_allclose(path.turning_angle[1], math.pi, rtol=1e-12)


def test_orientation_slerps_along_segments_and_blends():
    R = RotationMatrix.MakeZRotation
    poses = [RigidTransform(R(0.0), [0, 0, 0]), RigidTransform(R(0.1), [0.1, 0, 0]),
             RigidTransform(R(0.2), [0.1, 0.1, 0])]
    path = BlendedPath(poses, 0.01)
    line = path.pieces[0]
    # the first line ends 10 mm before the corner: 0.09 of the 0.1 rad turn of segment 0
    np.testing.assert_allclose(path.rotation(line.s1).ToAngleAxis().angle(), 0.09,
                               atol=1e-12)
    np.testing.assert_allclose(path.rotation(path.s_taught[1]).ToAngleAxis().angle(), 0.1,
                               atol=1e-9)
    X = path.pose(path.s_taught[1])
    np.testing.assert_allclose(X.translation(), path.position(path.s_taught[1]), atol=1e-12)


def test_bad_paths_are_refused_with_one_line():
    with pytest.raises(ValueError, match="taught points 0 and 1 coincide"):
        BlendedPath(_poses([(0, 0, 0), (0, 0, 0), (1, 0, 0)]), 0.01)
    with pytest.raises(ValueError, match="blend zone must be >= 0"):
        BlendedPath(_corner(90.0), -0.001)
    with pytest.raises(ValueError, match=r"exact stops must be interior taught points \(1 to 1\)"):
        BlendedPath(_corner(90.0), 0.01, exact=[2])


def test_pose_rows_are_pose_along_lines_and_blends_and_at_the_ends():
    # A turning path: orientation slerped along each segment and through each blend; from
    # 2.9 to -2.9 rad about x the quaternions' dot is negative (the slerp goes the short
    # way, through pi).
    R = RotationMatrix.MakeXRotation
    poses = [RigidTransform(R(0.0), [0, 0, 0]), RigidTransform(R(2.9), [0.1, 0, 0]),
             RigidTransform(R(-2.9), [0.1, 0.1, 0]), RigidTransform(R(-2.5), [0.2, 0.12, 0.01])]
    path = BlendedPath(poses, 0.01)
    assert {pc.kind for pc in path.pieces} == {"line", "blend"}
    assert min(float(pc.q0.wxyz() @ pc.q1.wxyz()) for pc in path.pieces) < 0.0
    s = np.concatenate([[-0.05, 0.0], np.linspace(0.0, path.length, 3001),
                        [path.length, path.length + 0.05]])
    M = path.pose_rows(s)
    ref = np.array([path.pose(x).GetAsMatrix34() for x in s])
    np.testing.assert_allclose(M, ref, rtol=0, atol=2e-15)
    # the ends are the taught poses, clamped beyond them
    np.testing.assert_allclose(M[0], poses[0].GetAsMatrix34(), atol=1e-15)
    np.testing.assert_allclose(M[-1], poses[-1].GetAsMatrix34(), atol=1e-15)
    # the middle of the first blend: the closed-form deviation from the corner
    mid = path.pose_rows([path.s_taught[1]])[0, :, 3]
    np.testing.assert_allclose(np.linalg.norm(mid - [0.1, 0, 0]),
                               blend_deviation(0.01, math.pi / 2), rtol=1e-6)
    # rotation matrices (orthonormal to rounding)
    np.testing.assert_allclose(M[:, :, :3] @ M[:, :, :3].transpose(0, 2, 1),
                               np.broadcast_to(np.eye(3), (len(s), 3, 3)), atol=1e-15)
