"""Where the workpiece surface is, and how deep points of the wheel penetrate it.

Two placed surfaces, both pure geometry (numpy; no Drake systems):

- :class:`SurfaceGeometry`: the cell's fixture surfaces (a plate, a concave cylinder)
  placed along the nominal tool axis from the TCP's start;
- :class:`WorkpieceGeometry`: a graph surface (:mod:`drake_grind.models.workpiece`) placed
  in the robot base, plus the material a removal map says is still standing.

The 3-D contact (:mod:`drake_grind.systems.environment_spring_3d`) and the removal
(:mod:`drake_grind.systems.material_removal`) read them.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

from drake_grind.config import SurfaceConfig

__all__ = ["SurfaceGeometry", "WorkpieceGeometry", "wheel_points_T", "wheel_depth"]


class SurfaceGeometry:
    """Where the workpiece surface is, and the penetration of points into it.

    The surface is placed along the nominal start axis ``z0`` (unit, pointing
    into the workpiece) from the TCP's start point ``p0``: the plate's plane
    passes through ``p0 + x_e z0`` with outward normal ``-z0``; the concave
    cylinder's axis runs along ``x0`` through ``p0 - (R - x_e) z0``, the tool
    inside it. A change of ``x_e`` translates the surface along ``z0``.
    """

    def __init__(self, config: SurfaceConfig, p0, x0, z0):
        self.kind = config.kind
        self.R = config.radius
        self.p0 = np.asarray(p0, dtype=float)
        self.x0 = np.asarray(x0, dtype=float)
        self.z0 = np.asarray(z0, dtype=float)
        self.x_e0 = config.x_e

    def penetration(self, points: np.ndarray, x_e: float):
        """Penetration depth (m, > 0 inside) and outward unit normal of each point (N x 3).

        For the plate the normals are all ``-z0`` and a (3,) array is returned.
        """
        if self.kind == "plate":
            depth = points @ self.z0 - (self.p0 @ self.z0 + x_e)
            return depth, -self.z0
        c = self.p0 - (self.R - x_e) * self.z0
        rel = points - c
        perp = rel - np.outer(rel @ self.x0, self.x0)
        r = np.sqrt(np.einsum("ij,ij->i", perp, perp))
        depth = r - self.R
        normals = -perp / np.maximum(r, 1e-12)[:, None]
        return depth, normals

    def surface_point(self, x_e: float, angle: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """A point on the surface and its outward normal, at ``angle`` (rad) around the
        cylinder axis from the start (plate: the point below the start)."""
        if self.kind == "plate":
            return self.p0 + x_e * self.z0, -self.z0
        c = self.p0 - (self.R - x_e) * self.z0
        radial = RotationMatrix(AngleAxis(angle, self.x0)) @ self.z0
        return c + self.R * radial, -radial


class WorkpieceGeometry:
    """Penetration of points into the real part: its graph surface plus the removal map.

    ``depth = (f(x, y) + h(x, y) - z) / sqrt(1 + |grad f|^2)`` in the real part's
    frame (the normal distance to first order in the local slope), ``h`` the
    material still standing on the nominal surface (milling marks minus what
    was removed).
    """

    def __init__(self, surface, X_WP_real: RigidTransform):
        self.surface = surface
        self.X_WP = X_WP_real
        self.R_WP = X_WP_real.rotation().matrix()
        self.p_WP = X_WP_real.translation()

    def to_part(self, points_W: np.ndarray) -> np.ndarray:
        return (points_W - self.p_WP) @ self.R_WP

    def penetration(self, points_W: np.ndarray, removal_map=None, offset: float = 0.0):
        """Depth (m, > 0 inside) and outward unit normal (in W) of each point (N x 3).

        ``offset`` (m) moves the part away from the tool along its own ``-z`` (the
        surface ``offset`` further along a tool axis that points into the part), e.g. an
        injected contact loss.
        """
        q = self.to_part(points_W)
        x, y, z = q[:, 0], q[:, 1], q[:, 2]
        f = self.surface.height(x, y)
        fx, fy = self.surface.gradient(x, y)
        if removal_map is not None:
            f = f + removal_map.height_at(x, y)
        if offset:
            f = f - offset
        scale = 1.0 / np.sqrt(1.0 + fx * fx + fy * fy)
        depth = (f - z) * scale
        normals_P = np.column_stack([-fx * scale, -fy * scale, scale])
        return depth, normals_P @ self.R_WP.T


def wheel_points_T(outer_radius: float, rim_points: int) -> np.ndarray:
    """The wheel's test points in the TCP frame T: the face centre, then ``rim_points``
    points evenly on the outer rim (``z = 0``, the end face), shape ``(rim_points + 1, 3)``, m.

    The 3-D contact checks these for penetration (the deepest one sets the force).
    """
    th = np.linspace(0.0, 2.0 * math.pi, rim_points, endpoint=False)
    rim_T = np.column_stack([outer_radius * np.cos(th), outer_radius * np.sin(th),
                             np.zeros(rim_points)])
    return np.vstack([[0.0, 0.0, 0.0], rim_T])


def wheel_depth(geometry: WorkpieceGeometry, poses_WT, outer_radius: float,
                rim_points: int = 24) -> np.ndarray:
    """Deepest penetration (m, > 0 inside) of the wheel's face into the part at each TCP pose.

    Parameters
    ----------
    geometry : WorkpieceGeometry
        The placed part (nominal or real).
    poses_WT : sequence of RigidTransform
        TCP poses ``X_WT`` (e.g. the taught points).
    outer_radius : float
        Outer radius of the wheel's end face, m.
    rim_points : int
        Points on the rim (the contact model's default is 24).
    """
    pts_T = wheel_points_T(outer_radius, rim_points)
    out = []
    for X in poses_WT:
        pts_W = (X.rotation().matrix() @ pts_T.T).T + X.translation()
        out.append(float(geometry.penetration(pts_W)[0].max()))
    return np.array(out)
