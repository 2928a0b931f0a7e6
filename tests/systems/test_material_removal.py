"""MaterialRemoval: the Preston updates it integrates, in place, on a map of its own."""
import math

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.analysis import Simulator

from drake_grind.models.penetration import WorkpieceGeometry
from drake_grind.models.removal_map import RemovalMap
from drake_grind.models.workpiece import Plane
from drake_grind.systems.material_removal import MaterialRemoval

TILT = math.radians(2.0)
V = 0.09          # feed along +x, m/s
F = 16.0          # N
PERIOD = 0.05


def _system():
    m0 = RemovalMap((0.0, 0.0, 0.12, 0.12), 1e-3)
    sys_ = MaterialRemoval(m0, WorkpieceGeometry(Plane(), RigidTransform()), 0,
                           RigidTransform(), period=PERIOD)
    return sys_, m0


def _fix_inputs(sys_, context, x=0.06):
    # The tool axis z_T into the plate (-z), tilted by TILT about y; the TCP on the plate.
    X_WT = RigidTransform(RollPitchYaw(math.pi, TILT, 0.0), [x, 0.06, 0.0])
    sys_.get_body_poses_input_port().FixValue(context, [X_WT])
    sys_.get_body_spatial_velocities_input_port().FixValue(
        context, [SpatialVelocity(np.zeros(3), np.array([V, 0.0, 0.0]))])
    sys_.get_normal_force_input_port().FixValue(context, [F])


def test_updates_apply_preston_removal_every_period_in_place(monkeypatch):
    sys_, m0 = _system()
    context = sys_.CreateDefaultContext()
    _fix_inputs(sys_, context)
    expected = m0.copy()
    sim = Simulator(sys_, context)
    sim.AdvanceTo(0.01)                    # the first update (t = 0) takes the context's copy
    copies = []
    monkeypatch.setattr(RemovalMap, "__deepcopy__", lambda self, memo: copies.append(1),
                        raising=False)
    monkeypatch.setattr(RemovalMap, "copy", lambda self: copies.append(1))
    # Updates at 0.05, ..., 0.45 s: 9 more (Drake handles the one at 0.5 s on the next step).
    sim.AdvanceTo(0.5)
    monkeypatch.undo()
    assert copies == []                    # after it, the 3.8 MB map of a job is not copied
    for _ in range(10):                    # the stationary TCP: the same step each time
        expected.apply((0.06, 0.06), (1.0, 0.0), F, PERIOD, tilt=TILT, feed_speed=V)
    got = sys_.get_removal_map_output_port().Eval(context)
    assert got is sys_.removal_map(context)
    np.testing.assert_array_equal(got.heights, expected.heights)
    assert got.removed_volume == expected.removed_volume > 0.0
    np.testing.assert_array_equal(m0.heights, np.zeros_like(m0.heights))  # input untouched


def test_each_new_context_starts_from_the_initial_map():
    sys_, _ = _system()
    a = sys_.CreateDefaultContext()
    _fix_inputs(sys_, a)
    Simulator(sys_, a).AdvanceTo(0.2)
    b = sys_.CreateDefaultContext()
    assert sys_.removal_map(a).removed_volume > 0.0
    assert sys_.removal_map(b).removed_volume == 0.0
    assert sys_.removal_map(a) is not sys_.removal_map(b)


def test_no_force_removes_nothing():
    sys_, _ = _system()
    context = sys_.CreateDefaultContext()
    _fix_inputs(sys_, context)
    sys_.get_normal_force_input_port().FixValue(context, [0.0])
    Simulator(sys_, context).AdvanceTo(0.2)
    assert sys_.removal_map(context).removed_volume == 0.0
