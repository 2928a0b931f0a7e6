"""The compiled contact kernel is the numpy path's twin: same forces to 1e-9 N."""


import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialVelocity

from drake_grind.cell.robot_models import WHEEL_OUTER_RADIUS, X_ST
from drake_grind.config import SurfaceConfig
from drake_grind.models.penetration import SurfaceGeometry, WorkpieceGeometry
from drake_grind.models.removal_map import MillingMarks, RemovalMap
from drake_grind.models.workpiece import BladeSurface, Cylinder, Plane, Sphere
from drake_grind.systems.environment_spring_3d import EnvironmentSpring3D, WorkpieceSpring3D

CFG = SurfaceConfig(kind="plate", k_e=15000.0, b_e=40.0, mu=0.3, x_e=0.0)


def _outputs(system, X_WS, V, removal_map=None):
    ctx = system.CreateDefaultContext()
    system.get_body_poses_input_port().FixValue(ctx, [RigidTransform()] * 2 + [X_WS])
    system.get_body_spatial_velocities_input_port().FixValue(
        ctx, [SpatialVelocity(np.zeros(3), np.zeros(3))] * 2 + [V])
    if removal_map is not None:
        system.get_removal_map_input_port().FixValue(ctx, removal_map)
    return system._contact(ctx).copy()


def _poses(surface_point, normal, rng, n=12):
    """Tool poses near a surface point: axis along -normal, tilted, 0.1 to 0.6 mm deep."""
    R0 = RotationMatrix.MakeFromOneVector(-np.asarray(normal), 2)
    for _ in range(n):
        R = R0 @ RotationMatrix(RollPitchYaw(*rng.uniform(-0.04, 0.04, 3)))
        depth = rng.uniform(1e-4, 6e-4)
        p_T = np.asarray(surface_point) + depth * R.col(2)
        X_WT = RigidTransform(R, p_T)
        yield X_WT @ X_ST.inverse(), SpatialVelocity(rng.normal(size=3) * 0.05,
                                                     rng.normal(size=3) * 0.05)


@pytest.mark.parametrize("surface, xy", [
    (BladeSurface(), (0.85, 0.30)), (Plane(0.05, -0.02, 0.01), (0.1, 0.0)),
    (Cylinder(0.5, x_range=(-0.2, 0.2), y_range=(-0.2, 0.2)), (0.0, 0.05)),
    (Sphere(0.8), (0.05, -0.05))])
def test_workpiece_kernel_equals_the_numpy_path(surface, xy):
    rng = np.random.default_rng(7)
    X_WP = RigidTransform(RollPitchYaw(0.1, -0.05, 0.3), [0.9, 0.0, 0.4])
    geom = WorkpieceGeometry(surface, X_WP)
    x, y = xy
    rm = RemovalMap((x - 0.05, y - 0.05, 0.1, 0.1), resolution=5e-4,
                    initial=MillingMarks(H=50e-6, W=2e-3))
    fast = WorkpieceSpring3D(CFG, geom, 2, X_ST, WHEEL_OUTER_RADIUS)
    slow = WorkpieceSpring3D(CFG, geom, 2, X_ST, WHEEL_OUTER_RADIUS, use_kernel=False)
    p_P = np.asarray(surface.point(x, y)).reshape(3)
    n_P = np.asarray(surface.normal(x, y)).reshape(3)
    p_W, n_W = X_WP @ p_P, X_WP.rotation() @ n_P
    seen = 0
    for X_WS, V in _poses(p_W, n_W, rng):
        for m in (None, rm):
            a, b = _outputs(fast, X_WS, V, m), _outputs(slow, X_WS, V, m)
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
            seen += a[0] > 0
    assert seen >= 20  # in contact in most cases: the force path is exercised


@pytest.mark.parametrize("kind", ["plate", "concave_cylinder"])
def test_fixture_kernel_equals_the_numpy_path(kind):
    rng = np.random.default_rng(3)
    cfg = SurfaceConfig(kind=kind, radius=0.5, k_e=15000.0, b_e=20.0, mu=0.3, x_e=0.01)
    z0, x0, p0 = np.array([0, 0, -1.0]), np.array([1.0, 0, 0]), np.array([0.95, 0, 0.55])
    geom = SurfaceGeometry(cfg, p0, x0, z0)
    fast = EnvironmentSpring3D(cfg, geom, 2, X_ST, WHEEL_OUTER_RADIUS)
    slow = EnvironmentSpring3D(cfg, geom, 2, X_ST, WHEEL_OUTER_RADIUS, use_kernel=False)
    p_s, n_s = geom.surface_point(cfg.x_e, angle=0.1)
    hits = 0
    for X_WS, V in _poses(p_s, n_s, rng):
        a, b = _outputs(fast, X_WS, V), _outputs(slow, X_WS, V)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
        hits += a[0] > 0
    assert hits >= 8
