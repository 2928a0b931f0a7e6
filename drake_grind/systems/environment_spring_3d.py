"""The 3-D contact of the bowl wheel's face with the workpiece, applied to the tool body.

:class:`EnvironmentSpring3D` presses against a fixture surface (plate or concave
cylinder, :class:`~drake_grind.models.penetration.SurfaceGeometry`);
:class:`WorkpieceSpring3D` against the real part's current surface (its graph surface
plus the removal map, :class:`~drake_grind.models.penetration.WorkpieceGeometry`), so
that what has been ground away changes the force.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_grind.config import SurfaceConfig
from drake_grind.models.faults import environment_faults, stiffness_factor, surface_offset
from drake_grind.models.penetration import SurfaceGeometry, WorkpieceGeometry, wheel_points_T
from drake_grind.models.wheel_contact import NO_MAP, fixture_contact, workpiece_contact
from drake_grind.systems._common import cross, schedule_value, zero_spatial_velocity

__all__ = ["EnvironmentSpring3D", "WorkpieceSpring3D"]


def _kernel_pose_args():
    """The tool's pose and velocity as the simulation hands them to the kernel (the same
    array layouts and flags, so that the warm-up loads the variant the run calls)."""
    X, V = RigidTransform(), zero_spatial_velocity()
    return X.rotation().matrix(), X.translation(), V.translational(), V.rotational()


class EnvironmentSpring3D(LeafSystem):
    """Contact of the bowl wheel's face with the workpiece surface, applied to the tool body.

    .. pydrake_system::

        name: EnvironmentSpring3D
        input_ports:
        - body_poses
        - body_spatial_velocities
        output_ports:
        - applied_spatial_force
        - contact_force_W
        - contact_force_S
        - normal_force
        - surface

    ``rim_points`` points on the wheel's outer rim and its centre are tested
    against the surface (:class:`SurfaceGeometry`, scheduled ``x_e(t)``).
    With ``d`` the deepest penetration::

        f_n = max(k_e(t) d + b_e d', 0)                if d > 0, else 0
        F   = f_n n - mu f_n v_t / max(|v_t|, eps)     (on the tool, world frame)

    applied at the penetration-weighted centroid of the penetrating points,
    ``n`` the surface's outward normal there and ``v_t`` the tangential
    velocity of that point. ``contact_force_S`` is ``F`` expressed in the
    tool (sensor) frame S, for comparison with the compensated sensor;
    ``surface`` is ``[k_e(t), x_e(t)]``. One cache entry serves all outputs: the
    vector ``[f_n, F_W (3), F_S (3), p_BoBq_B (3), depth]``, computed by the compiled kernel
    of :mod:`drake_grind.models.wheel_contact` (``use_kernel``; the numpy path computes
    the same numbers and serves a surface the kernel does not know).
    """

    def __init__(self, config: SurfaceConfig, geometry: SurfaceGeometry, tool_body_index,
                 X_ST: RigidTransform, wheel_outer_radius: float, *, faults=(),
                 use_kernel: bool = True):
        super().__init__()
        config.validate()
        self._config = config
        self._use_kernel = bool(use_kernel)
        self._faults = environment_faults(faults)
        self._geometry = geometry
        self._body = tool_body_index
        self._X_ST = X_ST
        pts_T = wheel_points_T(wheel_outer_radius, config.rim_points)
        self._pts_S = (X_ST.rotation().matrix() @ pts_T.T).T + X_ST.translation()
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = BodyIndex(int(tool_body_index))
        self._applied, self._zero3 = [applied], np.zeros(3)
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self._vel_port = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([zero_spatial_velocity()]))
        self._cache = self.DeclareCacheEntry(
            "contact", ValueProducer(allocate=AbstractValue.Make(np.zeros(11)).Clone,
                                     calc=self._calc_contact),
            prerequisites_of_calc={self.all_input_ports_ticket(), self.time_ticket()})
        self._force_port = self.DeclareAbstractOutputPort(
            "applied_spatial_force", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_applied, prerequisites_of_calc={self._cache.ticket()})
        dep = {self._cache.ticket()}
        self._fw_port = self.DeclareVectorOutputPort(
            "contact_force_W", 3, lambda c, o: o.SetFromVector(self._contact(c)[1:4]),
            prerequisites_of_calc=dep)
        self._fs_port = self.DeclareVectorOutputPort(
            "contact_force_S", 3, lambda c, o: o.SetFromVector(self._contact(c)[4:7]),
            prerequisites_of_calc=dep)
        self._fn_port = self.DeclareVectorOutputPort(
            "normal_force", 1, lambda c, o: o.SetAtIndex(0, self._contact(c)[0]),
            prerequisites_of_calc=dep)
        self._surface_port = self.DeclareVectorOutputPort(
            "surface", 2, self._calc_surface, prerequisites_of_calc={self.time_ticket()})
        if self._use_kernel:
            self._warm_up()

    def _warm_up(self) -> None:
        """Load the compiled kernel now (from numba's cache, or compile it): its first call
        costs 0.1-2 s, which belongs to the build, not to the simulation's first step."""
        g, cfg = self._geometry, self._config
        R, p, v, w = _kernel_pose_args()
        fixture_contact(self._pts_S, R, p, v, w, g.kind != "plate", g.R, g.p0,
                        g.x0, g.z0, 0.0, 1.0, cfg.b_e, cfg.mu, cfg.sliding_speed_eps,
                        np.zeros(11))

    def get_body_poses_input_port(self):
        return self._poses_port

    def get_body_spatial_velocities_input_port(self):
        return self._vel_port

    def get_applied_spatial_force_output_port(self):
        return self._force_port

    def get_contact_force_W_output_port(self):
        return self._fw_port

    def get_contact_force_S_output_port(self):
        return self._fs_port

    def get_normal_force_output_port(self):
        return self._fn_port

    def get_surface_output_port(self):
        return self._surface_port

    def _scheduled(self, t):
        cfg = self._config
        k_e = schedule_value(t, cfg.k_e, cfg.k_e_steps)
        x_e = schedule_value(t, cfg.x_e, cfg.x_e_steps)
        if self._faults:
            x_e += surface_offset(self._faults, t)
            k_e *= stiffness_factor(self._faults, t)
        return k_e, x_e

    def _contact(self, context) -> np.ndarray:
        """``[f_n, F_W (3), F_S (3), p_BoBq_B (3), depth]`` (zeros without contact)."""
        return self._cache.Eval(context)

    def _penetration(self, context, pts_W, x_e):
        """Depth and outward normals of the wheel's test points (subclasses may override)."""
        return self._geometry.penetration(pts_W, x_e)

    def _kernel(self, context, R_WS, p_WS, v, w, k_e, x_e, out) -> bool:
        """Fill ``out`` with the compiled kernel; False if it does not serve this surface."""
        g, cfg = self._geometry, self._config
        fixture_contact(self._pts_S, R_WS, p_WS, v, w, g.kind != "plate", g.R, g.p0, g.x0,
                        g.z0, x_e, k_e, cfg.b_e, cfg.mu, cfg.sliding_speed_eps, out)
        return True

    def _calc_contact(self, context, abstract_value):
        k_e, x_e = self._scheduled(context.get_time())
        X_WS = self._poses_port.Eval(context)[int(self._body)]
        V = self._vel_port.Eval(context)[int(self._body)]
        R_WS = X_WS.rotation().matrix()
        p_WS = X_WS.translation()
        out = abstract_value.get_mutable_value()
        if self._use_kernel and self._kernel(context, R_WS, p_WS, V.translational(),
                                             V.rotational(), k_e, x_e, out):
            return
        self._contact_numpy(context, R_WS, p_WS, V, k_e, x_e, out)

    def _contact_numpy(self, context, R_WS, p_WS, V, k_e, x_e, out) -> None:
        """The contact law with numpy (the kernel's twin, and the fallback)."""
        pts_W = self._pts_S @ R_WS.T + p_WS
        depth, normals = self._penetration(context, pts_W, x_e)
        d = float(depth.max())
        out[:] = 0.0
        if d <= 0.0:
            return
        w = np.maximum(depth, 0.0)
        w_sum = float(w.sum())
        p_c = (w @ pts_W) / w_sum
        if normals.ndim == 1:
            n = normals
        else:
            n = (w @ normals) / w_sum
            n = n / math.sqrt(float(n @ n))
        v_c = V.translational() + cross(V.rotational(), p_c - p_WS)
        v_n = float(v_c @ n)  # > 0: moving out of the surface
        cfg = self._config
        f_n = max(k_e * d - cfg.b_e * v_n, 0.0)
        F = f_n * n
        if cfg.mu > 0.0 and f_n > 0.0:
            v_t = v_c - v_n * n
            speed = math.sqrt(float(v_t @ v_t))
            F = F - cfg.mu * f_n * v_t / max(speed, cfg.sliding_speed_eps)
        out[0] = f_n
        out[1:4] = F
        out[4:7] = R_WS.T @ F
        out[7:10] = R_WS.T @ (p_c - p_WS)
        out[10] = d

    def _calc_applied(self, context, output):
        c = self._contact(context)
        if c[0] <= 0.0:
            output.set_value([])
            return
        f = self._applied[0]  # one force object, refilled (set_value copies it out)
        f.p_BoBq_B = c[7:10]
        f.F_Bq_W = SpatialForce(self._zero3, c[1:4])
        output.set_value(self._applied)

    def _calc_surface(self, context, output):
        k_e, x_e = self._scheduled(context.get_time())
        output.SetFromVector([k_e, x_e])



class WorkpieceSpring3D(EnvironmentSpring3D):
    """:class:`EnvironmentSpring3D` against the real part's current surface.

    Adds the abstract input ``removal_map`` (the :class:`MaterialRemoval`
    state), so that what has been removed changes the force. The scheduled ``x_e`` (0
    unless a fault moves it) displaces the part along its normal, away from the tool.
    """

    def __init__(self, surface_config: SurfaceConfig, geometry: WorkpieceGeometry,
                 tool_body_index, X_ST, wheel_outer_radius, *, faults=(),
                 use_kernel: bool = True):
        super().__init__(surface_config, geometry, tool_body_index, X_ST, wheel_outer_radius,
                         faults=faults, use_kernel=use_kernel)
        self._surface_kernel = geometry.surface.kernel_params()
        self._map_port = self.DeclareAbstractInputPort("removal_map", AbstractValue.Make(None))
        if self._use_kernel and self._surface_kernel is not None:
            self._warm_up_workpiece()

    def _warm_up(self) -> None:
        pass  # the fixture kernel is not used here; see _warm_up_workpiece

    def _warm_up_workpiece(self) -> None:
        """Load both variants of the kernel (without a map, and with a removal map's
        read-only heights) before the simulation (see EnvironmentSpring3D._warm_up)."""
        kind, sp = self._surface_kernel
        g, cfg = self._geometry, self._config
        R, p, v, w = _kernel_pose_args()
        heights = np.zeros((2, 2))
        heights.flags.writeable = False
        for h, has_map in ((NO_MAP, False), (heights, True)):
            workpiece_contact(self._pts_S, R, p, v, w, g.R_WP, g.p_WP, kind, sp, h,
                              0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, has_map, 0.0, 1.0, cfg.b_e,
                              cfg.mu, cfg.sliding_speed_eps, np.zeros(11))

    def get_removal_map_input_port(self):
        return self._map_port

    def _penetration(self, context, pts_W, x_e):
        m = self._map_port.Eval(context) if self._map_port.HasValue(context) else None
        return self._geometry.penetration(pts_W, m, x_e)

    def _kernel(self, context, R_WS, p_WS, v, w, k_e, x_e, out) -> bool:
        if self._surface_kernel is None:
            return False
        kind, sp = self._surface_kernel
        g, cfg = self._geometry, self._config
        m = self._map_port.Eval(context) if self._map_port.HasValue(context) else None
        if m is not None:
            h, gx0, gy0, res, (px0, py0, pw, ph) = m.height_grid()
        else:
            h, gx0, gy0, res, px0, py0, pw, ph = NO_MAP, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0
        workpiece_contact(self._pts_S, R_WS, p_WS, v, w, g.R_WP, g.p_WP, kind, sp, h, gx0,
                          gy0, res, px0, py0, pw, ph, m is not None, x_e, k_e, cfg.b_e, cfg.mu,
                          cfg.sliding_speed_eps, out)
        return True
