"""Contact pressure under the tilted bowl wheel from Drake's hydroelastic contact (issue 14).

The paper justifies its contact-area model (Fig. 8, an annular sector between the face's
radii) with a finite-element picture of the tilted wheel on a curved surface (Fig. 7b).
:class:`WheelContactRig` computes that picture with Drake: the wheel's end-face ring is a
compliant hydroelastic volume (:func:`drake_grind.models.annulus_mesh.make_annulus_mesh`),
the workpiece a rigid hydroelastic surface, and the pressure field is read from the plant's
``ContactResults`` (``hydroelastic_contact_info(i).contact_surface()``: the polygons, the
pressure at their vertices) at the pose where the normal force equals ``F_n``.

Design
------
- **Equilibrium by a 1-D root find at fixed poses.** The wheel is a free body whose pose is
  set in the context (``SetFreeBodyPose``); nothing is simulated. For a tilt, the face centre
  moves along the surface normal ``z_L``, so the penetration ``delta`` of its lowest point is
  one number; Brent's method finds the ``delta`` at which the contact force along ``z_L``
  (Drake's ``F_Ac_W``, with zero velocity so no dissipation or friction) equals ``F_n``. It
  is deterministic and costs tens of contact queries (milliseconds each). Pushing along the
  tilted tool axis instead would need ``F_n / cos(tilt)`` there, with the lateral part held by
  the robot; the normal component is what the package's force loop controls.
- **Compliant wheel, rigid workpiece.** Drake's hydroelastic contact needs one compliant and
  one rigid geometry, or two compliant ones; a rigid-rigid pair has no pressure field (it
  falls back to point contact, or throws under ``contact_model="hydroelastic"``, used here so
  nothing falls back silently). The wheel is the compliant one (its bond is what deforms);
  the steel workpiece is rigid: a triangulated surface patch (:func:`graph_patch_obj`, an
  open OBJ patch, which Drake accepts for a rigid geometry) with triangles of at most 2 mm,
  fewer where the chords would sag more than :data:`PATCH_SAG` below the surface. The plane
  is such a patch too (exact): a ``HalfSpace`` would reach under the other workpieces that
  share the plant, and a rigid ``Box``'s 100 mm triangles overlap the bounding box of every
  tetrahedron of the ring, which made each query about seven times slower.
- **Modulus.** Drake's field is ``p = E d / H`` (an elastic foundation of depth ``H``, see
  :mod:`~drake_grind.models.annulus_mesh`). :data:`DEFAULT_HYDROELASTIC_MODULUS` = 1 GPa over
  :data:`DEFAULT_FOUNDATION_DEPTH` = 2.5 mm (a foundation stiffness ``E / H`` of 4e11 Pa/m):
  at 16 N the tilted wheel then penetrates 13 um at 1 deg and 77 um at 21.5 deg on a plane,
  the micrometre range of a stiff (resin or vitrified) bond and of the protrusion of its
  grits, where a uniform quarter sector would need 0.19 mm. 1 GPa is at the soft end of bond
  moduli (resin bonds a few GPa, vitrified tens) because the porous, grit-studded working
  layer is softer than the bulk. In the crescent-shaped contact this gives, the penetration
  scales as ``E^(-2/5)`` and the contact angle as ``E^(-1/5)``, so a ten times stiffer bond
  changes the angle by 0.63 and does not change the conclusions; notebook 10 sweeps it.
- The mesh lives in memory (pydrake's ``InMemoryMesh``): nothing is written to disk.

Frames: ``W`` world; ``L_k`` the local frame of workpiece ``k``
(:class:`~drake_grind.models.pressure_field.LocalSurface`), a translation of ``W`` along
``x_W`` by :data:`WORKPIECE_SPACING` ``k``; ``T`` the wheel's face frame (its body frame).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numpy as np
from pydrake.common import MemoryFile
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    InMemoryMesh,
    Mesh,
    ProximityProperties,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.framework import DiagramBuilder
from scipy.optimize import brentq

from drake_grind.cell.robot_models import WHEEL_INNER_RADIUS, WHEEL_OUTER_RADIUS
from drake_grind.models.annulus_mesh import (
    MESH_RESOLUTIONS,
    MeshResolution,
    graph_patch_obj,
    make_annulus_mesh,
)
from drake_grind.models.contact import BowlWheel
from drake_grind.models.pressure_field import (
    LocalSurface,
    PressureField,
    sector_comparison,
    wheel_pose,
)
from drake_grind.models.workpiece import BladeSurface, Cylinder, Plane
from drake_grind.validation import check_choice, check_positive, check_range

__all__ = [
    "DEFAULT_HYDROELASTIC_MODULUS",
    "DEFAULT_FOUNDATION_DEPTH",
    "DEFAULT_WHEEL",
    "PATCH_SAG",
    "WORKPIECE_SPACING",
    "concave_cylinder",
    "flat_plane",
    "blade_patch",
    "WheelContactRig",
    "SectorSweep",
    "sector_sweep",
]

#: Hydroelastic modulus of the wheel's end-face ring, Pa. ASSUMPTION, see the module docstring.
DEFAULT_HYDROELASTIC_MODULUS = 1.0e9
#: Foundation depth ``H`` of the ring (half its 5 mm thickness), m.
DEFAULT_FOUNDATION_DEPTH = 2.5e-3
#: The cell's wheel (:data:`~drake_grind.cell.robot_models.WHEEL_OUTER_RADIUS`, inner radius).
DEFAULT_WHEEL = BowlWheel(2.0 * WHEEL_OUTER_RADIUS, 2.0 * WHEEL_INNER_RADIUS)
#: Largest sag of a rigid surface patch's chords below the surface, m (0.02 um: 0.1 % of the
#: micrometre penetrations).
PATCH_SAG = 2e-8
#: Distance between neighbouring workpieces of a rig along ``x_W``, m.
WORKPIECE_SPACING = 0.3
#: Margin of a workpiece patch beyond the wheel's outer radius, m.
_PATCH_MARGIN = 0.0125
#: Largest triangle side of a patch, m: small triangles let Drake's bounding-volume tree cull
#: the ring's tetrahedra (one 100 mm triangle overlaps all of them and costs ten times more).
_PATCH_CELL = 2e-3


# ---------------------------------------------------------------------------
# Workpieces
# ---------------------------------------------------------------------------

def flat_plane() -> LocalSurface:
    """The plane ``z = 0`` as a :class:`LocalSurface` (label ``"plane"``)."""
    return LocalSurface(Plane(), label="plane")


def concave_cylinder(radius: float, wheel: BowlWheel | None = None) -> LocalSurface:
    """A concave cylinder of ``radius`` (m) curved along ``x_L`` (its axis along ``y_L``).

    The wheel is tilted across the axis, in the plane of the curvature (the paper's choice).
    ``radius`` must exceed the wheel's outer radius (the face must fit in the trough).
    Label ``"R<mm>"``.
    """
    wheel = DEFAULT_WHEEL if wheel is None else wheel
    r = check_range("radius", radius, wheel.outer_radius, math.inf, "m", low_inclusive=False,
                    high_inclusive=False)
    span = (-0.999 * r, 0.999 * r)
    return LocalSurface(Cylinder(r, axis="y", x_range=span, y_range=(-r, r)),
                        label=f"R{r * 1e3:.0f}")


def blade_patch(blade: BladeSurface | None = None) -> LocalSurface:
    """The centre of the paper's 200 x 300 mm patch on the blade (Zone 3), tilted along its
    direction of largest curvature. Label ``"blade"``."""
    b = BladeSurface() if blade is None else blade
    x0, y0, w, h = b.paper_patch()
    return LocalSurface(b, at=(x0 + w / 2.0, y0 + h / 2.0), label="blade")


def _patch_obj(surface: LocalSurface, wheel: BowlWheel) -> str:
    """A rigid OBJ patch of ``surface`` in ``L`` that covers the wheel, sagging <= PATCH_SAG."""
    half = wheel.outer_radius + _PATCH_MARGIN
    r = surface.radius
    if math.isfinite(r) and r > 0.0:
        half = min(half, 0.98 * r)
    k_xx, k_xy, k_yy = surface.second_form
    # A triangle of sides (sx, sy) sags at most (|k_xx| sx^2 + 2 |k_xy| sx sy + |k_yy| sy^2) / 8.
    sx = min(math.sqrt(8.0 * PATCH_SAG / max(abs(k_xx) + abs(k_xy), 1e-12)), _PATCH_CELL)
    sy = min(math.sqrt(8.0 * PATCH_SAG / max(abs(k_yy) + abs(k_xy), 1e-12)), _PATCH_CELL)
    return graph_patch_obj(surface.height, half, sx, sy)


# ---------------------------------------------------------------------------
# The rig
# ---------------------------------------------------------------------------

class WheelContactRig:
    """A MultibodyPlant with the compliant wheel ring and rigid workpieces, for fixed-pose
    hydroelastic contact queries.

    Building it generates the ring's mesh and lets Drake compute its pressure field (about
    2 s for the ``"coarse"`` mesh, 10 s for ``"default"`` on one core); each :meth:`solve`
    then takes tens of contact queries.

    Parameters
    ----------
    workpieces : LocalSurface or sequence of LocalSurface
        The surfaces to press on; each gets its own place in the world, and is found by its
        ``label`` (unique) or its index.
    wheel : BowlWheel, optional
        Default :data:`DEFAULT_WHEEL` (75 mm outer, 45 mm inner diameter).
    modulus : float, optional
        Hydroelastic modulus ``E`` of the ring, Pa, > 0. Default
        :data:`DEFAULT_HYDROELASTIC_MODULUS` (1 GPa).
    foundation_depth : float, optional
        ``H``, m (the ring is ``2 H`` thick). Default 2.5 mm.
    mesh : str or MeshResolution, optional
        ``"coarse"``, ``"default"``, ``"fine"`` (``MESH_RESOLUTIONS`` of
        :mod:`~drake_grind.models.annulus_mesh`) or a ``MeshResolution``. Default
        ``"default"``.

    Examples
    --------
    >>> rig = WheelContactRig(flat_plane(), mesh="coarse")             # doctest: +SKIP
    >>> f = rig.solve("plane", math.radians(1.0), 16.0)                 # doctest: +SKIP
    >>> round(f.penetration * 1e6, 1)                                   # doctest: +SKIP
    13.2
    """

    def __init__(self, workpieces, *, wheel: BowlWheel | None = None,
                 modulus: float = DEFAULT_HYDROELASTIC_MODULUS,
                 foundation_depth: float = DEFAULT_FOUNDATION_DEPTH, mesh="default"):
        t0 = time.perf_counter()
        if isinstance(workpieces, LocalSurface):
            workpieces = [workpieces]
        self.workpieces = list(workpieces)
        if not self.workpieces or not all(isinstance(w, LocalSurface) for w in self.workpieces):
            raise ValueError("workpieces must be one or more LocalSurface")
        labels = [w.label for w in self.workpieces]
        if len(set(labels)) != len(labels):
            raise ValueError(f"workpiece labels must be unique, got {labels}")
        self.wheel = DEFAULT_WHEEL if wheel is None else wheel
        if not isinstance(self.wheel, BowlWheel):
            raise ValueError(f"wheel must be a BowlWheel, got {type(self.wheel).__name__}")
        self.modulus = check_positive("modulus", modulus, "Pa")
        if isinstance(mesh, str):
            mesh = MESH_RESOLUTIONS[check_choice("mesh", mesh, MESH_RESOLUTIONS)]
        if not isinstance(mesh, MeshResolution):
            raise ValueError(f"mesh must be a name or a MeshResolution, got {mesh!r}")
        self.resolution = mesh
        self.mesh = make_annulus_mesh(self.wheel.inner_radius, self.wheel.outer_radius,
                                      foundation_depth=foundation_depth, resolution=mesh)
        self.foundation_depth = self.mesh.foundation_depth

        builder = DiagramBuilder()
        config = MultibodyPlantConfig(time_step=0.0, contact_model="hydroelastic",
                                      contact_surface_representation="polygon")
        plant, _ = AddMultibodyPlant(config, builder)
        self._wheel_body = plant.AddRigidBody(
            "bowl_wheel", SpatialInertia.SolidCylinderWithMass(
                0.2, self.wheel.outer_radius, self.mesh.thickness, [0.0, 0.0, 1.0]))
        frictionless = CoulombFriction(0.0, 0.0)
        soft = ProximityProperties()
        AddCompliantHydroelasticProperties(resolution_hint=self.wheel.outer_radius,
                                           hydroelastic_modulus=self.modulus, properties=soft)
        AddContactMaterial(dissipation=0.0, friction=frictionless, properties=soft)
        vtk = MemoryFile(self.mesh.to_vtk(), ".vtk", "bowl_wheel_face.vtk")
        self._wheel_geometry = plant.RegisterCollisionGeometry(
            self._wheel_body, RigidTransform(), Mesh(InMemoryMesh(mesh_file=vtk)),
            "bowl_wheel_face", soft)
        rigid = ProximityProperties()
        AddRigidHydroelasticProperties(properties=rigid)
        AddContactMaterial(dissipation=0.0, friction=frictionless, properties=rigid)
        self._X_WL = []
        self._geometry_to_workpiece = {}
        for k, surface in enumerate(self.workpieces):
            X_WL = RigidTransform([k * WORKPIECE_SPACING, 0.0, 0.0])
            obj = MemoryFile(_patch_obj(surface, self.wheel), ".obj", f"{surface.label}.obj")
            gid = plant.RegisterCollisionGeometry(plant.world_body(), X_WL,
                                                  Mesh(InMemoryMesh(mesh_file=obj)),
                                                  f"workpiece_{surface.label}", rigid)
            self._geometry_to_workpiece[gid] = k
            self._X_WL.append(X_WL)
        plant.Finalize()
        self.plant = plant
        self.diagram = builder.Build()
        self._context = self.diagram.CreateDefaultContext()
        self._plant_context = plant.GetMyContextFromRoot(self._context)
        self.build_time = time.perf_counter() - t0

    # --- queries ---------------------------------------------------------------------------

    def _index(self, workpiece) -> int:
        if isinstance(workpiece, int | np.integer) and not isinstance(workpiece, bool):
            if not 0 <= int(workpiece) < len(self.workpieces):
                raise ValueError(f"workpiece index must be in [0, {len(self.workpieces) - 1}], "
                                 f"got {workpiece}")
            return int(workpiece)
        labels = [w.label for w in self.workpieces]
        return labels.index(check_choice("workpiece", workpiece, labels))

    def _set_pose(self, k: int, tilt: float, penetration: float):
        R_LT, p_LT = wheel_pose(self.workpieces[k], self.wheel, tilt, penetration)
        X_LT = RigidTransform(RotationMatrix(R_LT), p_LT)
        X_WT = self._X_WL[k].multiply(X_LT)
        self.plant.SetFreeBodyPose(self._plant_context, self._wheel_body, X_WT)
        return X_WT

    def contact_results(self, workpiece, tilt: float, penetration: float):
        """The plant's ``ContactResults`` with the wheel at ``tilt`` (rad) and
        ``penetration`` (m) on ``workpiece`` (label or index)."""
        self._set_pose(self._index(workpiece), tilt, penetration)
        return self.plant.get_contact_results_output_port().Eval(self._plant_context)

    def _infos(self, k: int, results):
        """(info, sign) of the hydroelastic contacts between the wheel and workpiece ``k``;
        ``sign`` turns ``F_Ac_W`` into the force on the wheel."""
        out = []
        for i in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(i)
            s = info.contact_surface()
            if s.id_M() == self._wheel_geometry:
                other, sign = s.id_N(), 1.0
            elif s.id_N() == self._wheel_geometry:
                other, sign = s.id_M(), -1.0
            else:
                continue
            if self._geometry_to_workpiece.get(other) == k:
                out.append((info, sign))
        return out

    def normal_force(self, workpiece, tilt: float, penetration: float) -> float:
        """Contact force on the wheel along ``z_L`` (N) at ``tilt`` and ``penetration``."""
        k = self._index(workpiece)
        results = self.contact_results(k, tilt, penetration)
        return float(sum(sign * info.F_Ac_W().translational()[2]
                         for info, sign in self._infos(k, results)))

    def field_at(self, workpiece, tilt: float, penetration: float) -> PressureField:
        """The hydroelastic :class:`PressureField` at a given ``tilt`` (rad) and
        ``penetration`` (m), read from ``ContactResults``."""
        k = self._index(workpiece)
        X_WT = self._set_pose(k, tilt, penetration)
        results = self.plant.get_contact_results_output_port().Eval(self._plant_context)
        parts = [_surface_elements(info.contact_surface(), X_WT, sign) for info, sign in
                 self._infos(k, results)]
        force_W = sum((sign * info.F_Ac_W().translational() for info, sign in
                       self._infos(k, results)), np.zeros(3))
        if parts:
            cat = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]
                   if key != "polygons"}
            polygons = [pl for p in parts for pl in p["polygons"]]
        else:
            cat = {key: np.zeros(0) for key in ("x", "y", "pressure", "area", "phi_lo",
                                                "phi_hi", "force")}
            cat["force"] = np.zeros((0, 3))
            polygons = []
        return PressureField(
            x=cat["x"], y=cat["y"], pressure=cat["pressure"], area=cat["area"],
            phi_lo=cat["phi_lo"], phi_hi=cat["phi_hi"],
            force=self._X_WL[k].rotation().inverse().matrix() @ force_W,
            penetration=float(penetration), tilt=float(tilt), polygons=polygons,
            label=self.workpieces[k].label, source="hydroelastic",
            meta={"modulus_Pa": self.modulus, "foundation_depth_m": self.foundation_depth,
                  "tetrahedra": int(len(self.mesh.tetrahedra)),
                  "integrated_force_L": cat["force"].sum(axis=0),
                  "drake_force_L": force_W})

    def solve(self, workpiece, tilt: float, normal_force: float, *,
              rtol: float = 1e-9) -> PressureField:
        """The pressure field at the penetration where the normal force is ``normal_force``.

        Parameters
        ----------
        workpiece : str or int
            A workpiece label or index.
        tilt : float
            Tilt of the tool axis from the surface normal, rad, in ``[0, pi/4)``.
        normal_force : float
            ``F_n``, N, > 0.
        rtol : float, optional
            Relative tolerance of Brent's method on the penetration. Default 1e-9.

        Returns
        -------
        PressureField
            ``meta`` adds ``solve_time_s`` and ``contact_queries``.
        """
        t0 = time.perf_counter()
        k = self._index(workpiece)
        tilt = check_range("tilt", tilt, 0.0, math.pi / 4, "rad", high_inclusive=False)
        f_n = check_positive("normal_force", normal_force, "N")
        calls = [0]

        def excess(delta):
            calls[0] += 1
            return self.normal_force(k, tilt, delta) - f_n

        lo, hi = 0.0, 1e-7
        while excess(hi) < 0.0:
            lo, hi = hi, 2.0 * hi
            if hi > 0.5 * self.foundation_depth:
                raise ValueError(f"normal_force {f_n!r} N needs a penetration beyond H/2 = "
                                 f"{0.5 * self.foundation_depth!r} m: modulus {self.modulus!r} "
                                 "Pa is too soft for it")
        delta = brentq(excess, lo, hi, xtol=1e-30, rtol=max(rtol, 4e-16), maxiter=200)
        out = self.field_at(k, tilt, delta)
        out.meta.update(solve_time_s=time.perf_counter() - t0, contact_queries=calls[0] + 1)
        if delta / math.cos(tilt) > self.mesh.exact_depth:
            warnings.warn(f"the contact reaches {delta / math.cos(tilt) * 1e6:.0f} um behind the "
                          f"face, beyond the mesh's exact depth of "
                          f"{self.mesh.exact_depth * 1e6:.0f} um: the pressure near the rims is "
                          "interpolated (use a finer MeshResolution.first_cell or a larger "
                          "graded_depth)", RuntimeWarning, stacklevel=2)
        return out


def _wrap(a):
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


def _surface_elements(surface, X_WT: RigidTransform, sign: float) -> dict:
    """Per-polygon arrays of a polygonal ``ContactSurface``, with positions on the face ``T``.

    Each polygon lies in one tetrahedron, where the pressure is linear, so its mean is the
    value at its area centroid: the area-weighted mean of its fan triangles' vertex means.
    The polygons' normals point out of geometry N into M; ``sign`` (+1 when the wheel is M)
    turns ``p n dA`` into the force on the wheel.
    """
    if surface.is_triangle():
        raise ValueError("expected a polygonal contact surface (contact_surface_representation "
                         "'polygon')")
    mesh = surface.poly_mesh_W()
    e = surface.poly_e_MN()
    nv = mesh.num_vertices()
    p_W = np.array([mesh.vertex(i) for i in range(nv)]).reshape(nv, 3)
    val = np.array([e.EvaluateAtVertex(i) for i in range(nv)])
    data = mesh.face_data()
    faces, i = [], 0
    while i < len(data):
        n = data[i]
        faces.append(data[i + 1:i + 1 + n])
        i += n + 1
    R_TW = X_WT.rotation().inverse().matrix()
    p_T = (p_W - X_WT.translation()) @ R_TW.T
    # Polygons of one vertex count at a time, each fanned from its first vertex.
    sizes = np.array([len(f) for f in faces], dtype=int)
    order, parts = [], []
    for n in np.unique(sizes):
        idx = np.flatnonzero(sizes == n)
        v = np.array([faces[k] for k in idx], dtype=int)              # (m, n)
        a, b, c = p_W[v[:, :1]], p_W[v[:, 1:-1]], p_W[v[:, 2:]]        # (m, n - 2, 3)
        cr = np.cross(b - a, c - a)
        tri_area = 0.5 * np.linalg.norm(cr, axis=2)
        tri_mean = (val[v[:, :1]] + val[v[:, 1:-1]] + val[v[:, 2:]]) / 3.0
        tri_c = (p_T[v[:, :1]] + p_T[v[:, 1:-1]] + p_T[v[:, 2:]]) / 3.0
        area = tri_area.sum(axis=1)
        ok = area > 0.0
        idx, v, area, cr = idx[ok], v[ok], area[ok], cr[ok]
        pres = (tri_area[ok] * tri_mean[ok]).sum(axis=1) / area
        ctr = np.einsum("mt,mtk->mk", tri_area[ok], tri_c[ok]) / area[:, None]
        normal = cr.sum(axis=1)
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        xy = p_T[v][..., :2]                                          # (m, n, 2)
        phc = np.arctan2(ctr[:, 1], ctr[:, 0])
        d = _wrap(np.arctan2(xy[..., 1], xy[..., 0]) - phc[:, None])
        order.append(idx)
        parts.append((ctr[:, 0], ctr[:, 1], np.maximum(pres, 0.0), area, phc + d.min(axis=1),
                      phc + d.max(axis=1), sign * (pres * area)[:, None] * normal, list(xy)))
    if not parts:
        empty = np.zeros(0)
        return {"x": empty, "y": empty, "pressure": empty, "area": empty, "phi_lo": empty,
                "phi_hi": empty, "force": np.zeros((0, 3)), "polygons": []}
    back = np.argsort(np.concatenate(order), kind="stable")           # the surface's order
    cols = [np.concatenate([p[j] for p in parts])[back] for j in range(7)]
    polygons = [pl for p in parts for pl in p[7]]
    return {"x": cols[0], "y": cols[1], "pressure": cols[2], "area": cols[3],
            "phi_lo": cols[4], "phi_hi": cols[5], "force": cols[6],
            "polygons": [polygons[k] for k in back]}


# ---------------------------------------------------------------------------
# The sweep: the sector against the field over tilt and radius
# ---------------------------------------------------------------------------

@dataclass
class SectorSweep:
    """Result of :func:`sector_sweep`.

    Attributes
    ----------
    fields : dict
        ``{(label, multiple): PressureField}``.
    rows : list of dict
        :func:`~drake_grind.models.pressure_field.sector_comparison` of every field, in order.
    rig : WheelContactRig
        The rig (reuse it for more solves).
    """

    fields: dict
    rows: list
    rig: WheelContactRig


def sector_sweep(radii=(0.2, 0.3, 0.5, 1.0, math.inf), tilt_multiples=(0.0, 0.5, 1.0, 2.0, 4.0),
                 *, normal_force: float = 16.0, blade: bool = False,
                 plane_reference_radius: float = 1.0, rig: WheelContactRig | None = None,
                 progress=None, **rig_options) -> SectorSweep:
    """The hydroelastic field against the sector over tilt and workpiece radius.

    Tilts are multiples of each surface's ``theta_min(R)`` (EQUATIONS.md 2.2). A plane has
    ``theta_min = 0``; its tilts are the multiples of ``theta_min(plane_reference_radius)``
    (1.07 deg for 1 m). The blade patch uses its curvature radius along the tilt direction.

    Parameters
    ----------
    radii : sequence of float
        Concave-cylinder radii, m (``inf`` for the plane), each > the wheel's outer radius.
    tilt_multiples : sequence of float
        Multiples of ``theta_min``, >= 0.
    normal_force : float, optional
        ``F_n``, N, > 0. Default 16 N (the paper's job force).
    blade : bool, optional
        Add the paper patch of :class:`~drake_grind.models.workpiece.BladeSurface`. Default False.
    plane_reference_radius : float, optional
        Radius whose ``theta_min`` scales the plane's tilts, m. Default 1 m.
    rig : WheelContactRig, optional
        A rig holding the workpieces (by their labels); default a new one.
    progress : callable, optional
        ``progress(fraction)`` after each solve.
    **rig_options
        ``wheel``, ``modulus``, ``foundation_depth``, ``mesh`` for a new rig.

    Returns
    -------
    SectorSweep
    """
    wheel = rig_options.get("wheel") or (rig.wheel if rig is not None else DEFAULT_WHEEL)
    check_positive("normal_force", normal_force, "N")
    surfaces = []
    for r in radii:
        r = float(r)
        surfaces.append(flat_plane() if math.isinf(r) and r > 0 else concave_cylinder(r, wheel))
    if blade:
        surfaces.append(blade_patch())
    multiples = [check_range("tilt multiple", m, 0.0, 100.0) for m in tilt_multiples]
    if rig is None:
        rig = WheelContactRig(surfaces, **rig_options)
    fields, rows = {}, []
    total = len(surfaces) * len(multiples)
    for s in surfaces:
        r = s.radius if not s.is_flat else check_positive("plane_reference_radius",
                                                          plane_reference_radius, "m")
        th_min = wheel.min_tilt_angle(r)
        for m in multiples:
            f = rig.solve(s.label, m * th_min, normal_force)
            fields[(s.label, m)] = f
            row = sector_comparison(f, wheel, min_tilt=th_min, surface=s)
            row["tilt_over_min"] = m
            rows.append(row)
            if progress is not None:
                progress(len(rows) / total)
    return SectorSweep(fields, rows, rig)
