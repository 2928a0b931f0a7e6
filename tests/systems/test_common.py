"""The robot controller's report of the tool (measure_tool), on floats, against the same
quantities from Drake's RigidTransform algebra."""
import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from drake_grind.systems._common import measure_tool


def test_measure_tool_equals_the_rigid_transform_algebra():
    rng = np.random.default_rng(5)
    for _ in range(200):
        X_WS = RigidTransform(RollPitchYaw(rng.uniform(-3, 3, 3)), rng.normal(size=3))
        X_ST = RigidTransform(RollPitchYaw(rng.uniform(-0.5, 0.5, 3)), rng.normal(size=3) * 0.2)
        X_WTn = RigidTransform(RollPitchYaw(rng.uniform(-3, 3, 3)), rng.normal(size=3))
        x, abc, p = measure_tool(X_WS, X_ST, X_WTn)
        p_ref = (X_WS @ X_ST).translation()
        np.testing.assert_allclose(p, p_ref, rtol=0, atol=1e-14)
        x_ref = (p_ref - X_WTn.translation()) @ X_WTn.rotation().col(2)
        assert abs(x - x_ref) < 1e-14
        rpy = RollPitchYaw(X_WS.rotation())
        np.testing.assert_allclose(abc, [rpy.yaw_angle(), rpy.pitch_angle(), rpy.roll_angle()],
                                   rtol=0, atol=1e-12)
