"""Preston material removal on the patch's height map, in the loop of the grinding job."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from drake_grind.models.penetration import WorkpieceGeometry
from drake_grind.models.removal_map import RemovalMap
from drake_grind.systems._common import cross, zero_spatial_velocity

__all__ = ["MaterialRemoval"]


class MaterialRemoval(LeafSystem):
    """Preston removal on the patch's height map, integrated while the wheel grinds.

    .. pydrake_system::

        name: MaterialRemoval
        input_ports:
        - body_poses
        - body_spatial_velocities
        - normal_force
        output_ports:
        - removal_map

    Every ``period`` the wheel's TCP is located in the real part's frame; with
    the true normal force ``F_n``, the tool's tilt from the local normal and
    the feed velocity, :meth:`RemovalMap.apply` removes ``k_p (F_n / A) v dt``
    under the contact patch. The map is the system's abstract state (copied by
    the simulator at each update); ``removal_map`` outputs it for the contact.
    """

    def __init__(self, removal_map: RemovalMap, geometry: WorkpieceGeometry, tool_body_index,
                 X_ST: RigidTransform, *, period: float):
        super().__init__()
        self._geometry = geometry
        self._body = int(tool_body_index)
        self._X_ST = X_ST
        self._period = float(period)
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self._vels = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([zero_spatial_velocity()]))
        self._force = self.DeclareVectorInputPort("normal_force", 1)
        self._map_state = self.DeclareAbstractState(AbstractValue.Make(removal_map))
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._period, 0.0, self._update)
        self._map_port = self.DeclareStateOutputPort("removal_map", self._map_state)

    def get_body_poses_input_port(self):
        return self._poses

    def get_body_spatial_velocities_input_port(self):
        return self._vels

    def get_normal_force_input_port(self):
        return self._force

    def get_removal_map_output_port(self):
        return self._map_port

    def _update(self, context, state):
        f_n = float(self._force.Eval(context)[0])
        if f_n <= 0.0:
            return
        X_WS = self._poses.Eval(context)[self._body]
        X_WT = X_WS @ self._X_ST
        g = self._geometry
        q = g.to_part(X_WT.translation()[None, :])[0]
        z_T_P = g.R_WP.T @ X_WT.rotation().col(2)
        n_P = g.surface.normal(q[0], q[1])
        n_P = np.asarray(n_P, dtype=float).reshape(3)
        tilt = math.acos(min(1.0, max(-1.0, float(-z_T_P @ n_P))))
        V = self._vels.Eval(context)[self._body]
        v_T = V.translational() + cross(V.rotational(), X_WT.translation() -
                                         X_WS.translation())
        v_P = g.R_WP.T @ v_T
        speed = math.hypot(v_P[0], v_P[1])
        travel = (v_P[0] / speed, v_P[1] / speed) if speed > 1e-6 else (1.0, 0.0)
        m = state.get_mutable_abstract_state(int(self._map_state)).get_value()
        m.apply((q[0], q[1]), travel, f_n, self._period, tilt=tilt, feed_speed=speed)
