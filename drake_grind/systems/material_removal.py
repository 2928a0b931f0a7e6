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


class _MapState:
    """The removal map as the system's abstract state, without a copy at every update.

    Drake copies an abstract state value whenever it copies the state (an unrestricted
    update works on a copy it then copies back: two deep copies of a 3.8 MB map, 20 times
    a simulated second). A handle copies its map until the system's first update in a
    context makes it *live*; a live handle copies as itself, so later updates change the
    map in place. The system's model value is never updated, so every new (or reset)
    context starts from its own copy of the initial map; a context cloned after the first
    update shares its map with the original.
    """

    __slots__ = ("map", "live")

    def __init__(self, removal_map: RemovalMap, live: bool):
        self.map, self.live = removal_map, live

    def __deepcopy__(self, memo):
        return self if self.live else _MapState(self.map.copy(), live=False)

    def __copy__(self):
        return self.__deepcopy__({})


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
    under the contact patch. The map is the system's abstract state, changed in place
    (:class:`_MapState`: not copied at each update; a cloned context shares it);
    ``removal_map`` outputs it for the contact, and :meth:`removal_map` reads it.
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
        self._map_state = self.DeclareAbstractState(
            AbstractValue.Make(_MapState(removal_map, live=False)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._period, 0.0, self._update)
        self._map_port = self.DeclareAbstractOutputPort(
            "removal_map", lambda: AbstractValue.Make(removal_map), self._calc_map,
            prerequisites_of_calc={self.abstract_state_ticket(self._map_state)})

    def get_body_poses_input_port(self):
        return self._poses

    def get_body_spatial_velocities_input_port(self):
        return self._vels

    def get_normal_force_input_port(self):
        return self._force

    def get_removal_map_output_port(self):
        return self._map_port

    def removal_map(self, context) -> RemovalMap:
        """The map in ``context`` (this system's context), the one the updates change."""
        return context.get_abstract_state(int(self._map_state)).get_value().map

    def _calc_map(self, context, output):
        output.set_value(self.removal_map(context))  # the map itself, not a copy

    def _update(self, context, state):
        handle = state.get_mutable_abstract_state(int(self._map_state)).get_value()
        handle.live = True  # this context's own copy from now on: no more copies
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
        handle.map.apply((q[0], q[1]), travel, f_n, self._period, tilt=tilt, feed_speed=speed)
