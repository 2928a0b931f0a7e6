"""drake_grind.models.penetration: the placed surfaces and the wheel's test points."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from drake_grind.models.penetration import WorkpieceGeometry, wheel_depth, wheel_points_T
from drake_grind.models.workpiece import Plane


def test_wheel_points_are_the_centre_and_the_rim():
    pts = wheel_points_T(0.0375, 24)
    assert pts.shape == (25, 3)
    np.testing.assert_array_equal(pts[0], 0.0)
    np.testing.assert_allclose(np.linalg.norm(pts[1:], axis=1), 0.0375, rtol=1e-15)
    np.testing.assert_array_equal(pts[:, 2], 0.0)
    # evenly spaced: 15 degrees apart
    ang = np.unwrap(np.arctan2(pts[1:, 1], pts[1:, 0]))
    np.testing.assert_allclose(np.diff(ang), 2 * math.pi / 24, rtol=1e-12)


@pytest.mark.parametrize("tilt_deg, height_mm", [(0.0, 1.0), (2.15, 0.0), (3.0, 0.5)])
def test_wheel_depth_of_a_tilted_wheel_above_a_plane(tilt_deg, height_mm):
    """Tool axis down, tilted by theta about its y axis, TCP h above the plane z = 0: the
    lowest rim point is R sin(theta) below the TCP, so the depth is R sin(theta) - h."""
    R, th, h = 0.0375, math.radians(tilt_deg), 1e-3 * height_mm
    X_WT = RigidTransform(RotationMatrix.MakeYRotation(math.pi + th), [0.1, -0.05, h])
    part = WorkpieceGeometry(Plane(), RigidTransform())
    depth = wheel_depth(part, [X_WT], R)
    np.testing.assert_allclose(depth, [R * math.sin(th) - h], rtol=0, atol=1e-15)
