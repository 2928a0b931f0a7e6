"""Gravity compensation of the wrist F/T sensor (paper Section 4.1, EQUATIONS.md 4.1).

Conventions (fixed for the whole package):

- A wrench is the 6-vector ``[Fx, Fy, Fz, Tx, Ty, Tz]`` (force first, as F/T
  sensors report it), expressed in the sensor frame S, torque about S's origin.
  It is the wrench the TOOL exerts ON THE SENSOR.
- The robot reports the sensor orientation as KUKA angles ``A, B, C``:
  ``R_BS = Rz(A) Ry(B) Rx(C)`` (radians inside the code; degrees only in names
  ending ``_deg``). Drake's ``RollPitchYaw(roll, pitch, yaw)`` is
  ``Rz(yaw) Ry(pitch) Rx(roll)``, so ``A = yaw``, ``B = pitch``, ``C = roll``.
- Gravity is ``-z`` of the robot base B. At rest and out of contact the sensor
  reads the tool weight ``G``::

      F_G^S = R_BS^T [0, 0, -G] = [G sin B, -G cos B sin C, -G cos B cos C]
      M_G^S = c x F_G^S            (c: the tool's centre of mass in S)

- In contact ``F_m = F_G + F_e + bias`` (torques alike), with ``F_e`` the
  wrench the workpiece exerts on the tool, expressed in S. Compensation returns
  ``F_e = F_m - F_G - bias``.
- The tool axis is ``+z`` of S and points INTO the workpiece, so the normal
  contact force, compression positive (EQUATIONS.md), is ``f_n = -F_e,z``.

Like the paper, the model is static: it neglects the tool's inertia (slow
motion, light tool), so it holds for readings taken at rest or at low
acceleration only.

The per-sample functions (``ToolGravityModel.gravity_wrench_*``,
``compensate*``, ``normal_force`` and :class:`GravityCompensator`) use plain
float arithmetic (``math.sin``/``math.cos`` on scalars), because they run in a
1 kHz callback where tiny numpy calls dominate the cost. The identification is
a batch computation and uses numpy.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_grind.validation import check_finite, check_positive, check_range

__all__ = [
    "STANDARD_GRAVITY",
    "IDENTIFICATION_POSES_ABC_DEG",
    "IdentificationResult",
    "ToolGravityModel",
    "identification_poses_abc",
    "identify_tool_gravity",
    "identification_std",
    "identify_tool_gravity_abc",
    "gravity_direction_from_abc",
    "kuka_abc_to_rotation",
    "rotation_to_kuka_abc",
    "kuka_abc_of_rows",
    "simulate_sensor_readings",
]

#: Standard gravity, m/s^2 (Drake's default gravity field); tool mass = weight / g0.
STANDARD_GRAVITY = 9.81

# |cos B| below this is treated as the B = +-90 deg gimbal lock in rotation_to_kuka_abc.
_GIMBAL_LOCK_COS_B = 1e-9
# Tolerance on R^T R = I and det R = 1 when a matrix must be a rotation.
_ROTATION_TOL = 1e-6


# ---------------------------------------------------------------------------
# KUKA A, B, C angles
# ---------------------------------------------------------------------------

def kuka_abc_to_rotation(a: float, b: float, c: float) -> np.ndarray:
    """Rotation matrix ``R_BS = Rz(A) Ry(B) Rx(C)`` from KUKA angles.

    Parameters
    ----------
    a, b, c : float
        KUKA angles A (about z), B (about y), C (about x), rad.

    Returns
    -------
    ndarray, shape (3, 3)
        ``R_BS``; its columns are S's axes expressed in B: Drake's
        ``RollPitchYaw(c, b, a).ToRotationMatrix().matrix()`` (roll = C, pitch = B,
        yaw = A).
    """
    a = check_finite("a", a)
    b = check_finite("b", b)
    c = check_finite("c", c)
    return RollPitchYaw(c, b, a).ToRotationMatrix().matrix()


def _as_matrix(name: str, R) -> np.ndarray:
    """A 3x3 float array from an array-like or a pydrake RotationMatrix."""
    if hasattr(R, "matrix"):
        R = R.matrix()
    M = np.asarray(R, dtype=float)
    if M.shape != (3, 3):
        raise ValueError(f"{name} must be a 3x3 rotation matrix, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise ValueError(f"{name} has non-finite entries; a rotation matrix must be finite")
    return M


def _check_rotation(name: str, M: np.ndarray) -> None:
    err = float(np.max(np.abs(M.T @ M - np.eye(3))))
    det = float(np.linalg.det(M))
    if err > _ROTATION_TOL or abs(det - 1.0) > _ROTATION_TOL:
        raise ValueError(
            f"{name} is not a rotation matrix: max|R^T R - I| = {err:.3g}, det R = {det:.6g} "
            f"(allowed deviation {_ROTATION_TOL:g})")


def rotation_to_kuka_abc(R) -> tuple[float, float, float]:
    """KUKA angles ``(A, B, C)`` of ``R_BS = Rz(A) Ry(B) Rx(C)``, rad.

    Drake's ``RollPitchYaw(R)`` (yaw = A, pitch = B, roll = C), with KUKA's choice at
    the gimbal lock (below). A ``RotationMatrix`` is taken as it is (it is a rotation
    by construction; this is the path of the 1 kHz callbacks); an array is checked first.

    Parameters
    ----------
    R : array_like, shape (3, 3), or pydrake.math.RotationMatrix
        A rotation matrix (orthonormal to 1e-6, det +1).

    Returns
    -------
    (a, b, c) : tuple of float
        ``A, C`` in ``[-pi, pi]``, ``B`` in ``[-pi/2, pi/2]``, rad.

    Notes
    -----
    At the gimbal lock ``B = +-90 deg`` (``|cos B| < 1e-9``) only ``A - C``
    (``B = +90``) or ``A + C`` (``B = -90``) is defined. The choice made here
    is ``C = 0``, so that ``A`` carries the whole rotation about the base's
    vertical: ``A = atan2(-R[0, 1], R[1, 1])`` (Drake splits it between yaw and
    roll). The sensor-frame weight does not depend on it (at ``B = +-90`` it is
    ``[+-G, 0, 0]`` for any A, C).
    """
    if isinstance(R, RotationMatrix):
        rows = R.matrix().tolist()
    else:
        M = _as_matrix("R", R)
        _check_rotation("R", M)
        rows = M.tolist()
    return kuka_abc_of_rows(rows)


def kuka_abc_of_rows(rows) -> tuple[float, float, float]:
    """:func:`rotation_to_kuka_abc` of a rotation given as three rows of floats (unchecked).

    ``B = atan2(-R20, hypot(R00, R10))``, ``A = atan2(R10, R00)``, ``C = atan2(R21, R22)``:
    Drake's ``RollPitchYaw`` angles to a few ulp (the tests hold them to 1e-13 rad), in
    plain floats for the 1 kHz path.
    """
    r0, r1, r2 = rows  # rows of R (a 3 x 4 pose's rows will do: the 4th entry is unused)
    r00, r01, r10, r11, r20, r21, r22 = r0[0], r0[1], r1[0], r1[1], r2[0], r2[1], r2[2]
    cb = math.hypot(r00, r10)
    b = math.atan2(-r20, cb)
    if abs(math.cos(b)) < _GIMBAL_LOCK_COS_B:
        return math.atan2(-r01, r11), b, 0.0
    return math.atan2(r10, r00), b, math.atan2(r21, r22)


# ---------------------------------------------------------------------------
# Per-sample helpers (plain floats)
# ---------------------------------------------------------------------------

def _read_vector(name: str, value, n: int) -> list[float]:
    """``value`` as a list of ``n`` finite Python floats, or a ValueError naming ``name``."""
    if isinstance(value, np.ndarray):
        vals = value.ravel().tolist()
    else:
        try:
            vals = [float(v) for v in value]
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a vector of {n} real numbers, "
                             f"got {value!r}") from None
    if len(vals) != n:
        raise ValueError(f"{name} must have {n} entries, got {len(vals)}")
    for i, v in enumerate(vals):
        if not math.isfinite(v):
            raise ValueError(f"{name}[{i}] is {v}; every entry must be finite")
    return vals


def _gravity_direction_from_R(R) -> tuple[float, float, float]:
    """Unit gravity direction in S, ``R_BS^T [0, 0, -1]`` = minus R's third row."""
    if hasattr(R, "matrix"):
        R = R.matrix()
    try:
        row = R[2]
        r0, r1, r2 = float(row[0]), float(row[1]), float(row[2])
    except (TypeError, ValueError, IndexError):
        raise ValueError(f"R_BS must be a 3x3 rotation matrix, got {R!r}") from None
    if not (math.isfinite(r0) and math.isfinite(r1) and math.isfinite(r2)):
        raise ValueError(f"R_BS has non-finite entries in its third row: {[r0, r1, r2]}")
    norm2 = r0 * r0 + r1 * r1 + r2 * r2
    if abs(norm2 - 1.0) > _ROTATION_TOL:
        raise ValueError(f"R_BS is not a rotation matrix: its third row has squared norm "
                         f"{norm2:.9g} (must be 1 within {_ROTATION_TOL:g})")
    return -r0, -r1, -r2


def gravity_direction_from_abc(a, b, c) -> tuple[float, float, float]:
    """Unit gravity direction in S, ``[sin B, -cos B sin C, -cos B cos C]``.

    Written out (minus the third row of ``kuka_abc_to_rotation``) because it runs in
    the compensator's 1 kHz callback: 0.35 us a call here against 1.8 us through
    ``RollPitchYaw(c, b, a).ToRotationMatrix()`` (measured, Python 3.11, drake 1.51).
    """
    for name, v in (("a", a), ("b", b), ("c", c)):
        if not math.isfinite(v):
            raise ValueError(f"KUKA angle {name} is {v}; it must be finite (rad)")
    cb = math.cos(b)
    return math.sin(b), -cb * math.sin(c), -cb * math.cos(c)


# ---------------------------------------------------------------------------
# The tool model
# ---------------------------------------------------------------------------

def _vec3(name: str, value) -> tuple[float, float, float]:
    """``value`` as a tuple of 3 finite floats, or a ValueError naming ``name``."""
    try:
        vals = np.asarray(value, dtype=float).ravel().tolist()
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 real numbers, got {value!r}") from None
    if len(vals) != 3:
        raise ValueError(f"{name} must have 3 entries, got {len(vals)}")
    return tuple(check_finite(f"{name}[{i}]", v) for i, v in enumerate(vals))


@dc.dataclass(frozen=True)
class ToolGravityModel:
    """Static load of the tool on the wrist F/T sensor, plus the sensor's bias.

    The vectors are stored as tuples of floats (the model is immutable and
    hashable). See the module docstring for the frame and sign conventions.
    """

    weight: float  # tool weight G (mass x g) hanging below the sensor, N; > 0
    com_S: tuple[float, float, float]  # tool centre of mass in the sensor frame S, m
    force_bias_S: tuple[float, float, float] = (0.0, 0.0, 0.0)  # sensor force offset, N
    torque_bias_S: tuple[float, float, float] = (0.0, 0.0, 0.0)  # sensor torque offset, N m

    def __post_init__(self):
        object.__setattr__(self, "weight", check_positive("weight", self.weight, "N"))
        for name in ("com_S", "force_bias_S", "torque_bias_S"):
            object.__setattr__(self, name, _vec3(name, getattr(self, name)))

    # -- the weight -------------------------------------------------------
    def _wrench_from_g(self, gx: float, gy: float, gz: float) -> list[float]:
        G = self.weight
        fx, fy, fz = G * gx, G * gy, G * gz
        cx, cy, cz = self.com_S
        return [fx, fy, fz, cy * fz - cz * fy, cz * fx - cx * fz, cx * fy - cy * fx]

    def gravity_wrench_S(self, R_BS) -> np.ndarray:
        """Wrench of the tool's weight on the sensor, ``[F_G^S, c x F_G^S]``.

        Parameters
        ----------
        R_BS : array_like (3, 3) or pydrake.math.RotationMatrix
            Orientation of the sensor frame S in the base B (gravity is -z of B).
            Only its third row is used; it must be a unit vector.

        Returns
        -------
        ndarray, shape (6,)
            ``[Fx, Fy, Fz, Tx, Ty, Tz]`` in S, N and N m (no bias).
        """
        return np.array(self._wrench_from_g(*_gravity_direction_from_R(R_BS)))

    def gravity_wrench_from_abc(self, a: float, b: float, c: float) -> np.ndarray:
        """As :meth:`gravity_wrench_S`, from the KUKA angles A, B, C (rad).

        ``F_G^S = [G sin B, -G cos B sin C, -G cos B cos C]`` (independent of A).
        """
        return np.array(self._wrench_from_g(*gravity_direction_from_abc(a, b, c)))

    # -- compensation -----------------------------------------------------
    def compensate_direction(self, w: list[float], g: tuple[float, float, float]) -> list[float]:
        """``W_e = W_m - W_G - bias`` for the unit gravity direction ``g`` in S (plain floats).

        ``w`` is the reading as 6 floats; ``g`` may also be an apparent-gravity direction
        (gravity minus the tool's acceleration over g0, for inertia compensation). This is
        the per-sample path of :class:`drake_grind.systems.GravityCompensator`.
        """
        gw = self._wrench_from_g(*g)
        bf, bt = self.force_bias_S, self.torque_bias_S
        return [w[0] - gw[0] - bf[0], w[1] - gw[1] - bf[1], w[2] - gw[2] - bf[2],
                w[3] - gw[3] - bt[0], w[4] - gw[4] - bt[1], w[5] - gw[5] - bt[2]]

    def compensate(self, wrench_measured, R_BS) -> np.ndarray:
        """Contact wrench ``W_e = W_m - W_G(R_BS) - bias`` (in S, on the tool).

        Parameters
        ----------
        wrench_measured : array_like, shape (6,)
            Raw sensor reading ``[Fx, Fy, Fz, Tx, Ty, Tz]``, N and N m; finite.
        R_BS : array_like (3, 3) or pydrake.math.RotationMatrix
            Orientation of the sensor in the base.

        Returns
        -------
        ndarray, shape (6,)
            The wrench the workpiece exerts on the tool, expressed in S, torque
            about S's origin.
        """
        w = _read_vector("wrench_measured", wrench_measured, 6)
        return np.array(self.compensate_direction(w, _gravity_direction_from_R(R_BS)))

    def compensate_abc(self, wrench_measured, a: float, b: float, c: float) -> np.ndarray:
        """As :meth:`compensate`, with the orientation as KUKA angles A, B, C (rad)."""
        w = _read_vector("wrench_measured", wrench_measured, 6)
        return np.array(self.compensate_direction(w, gravity_direction_from_abc(a, b, c)))

    @staticmethod
    def normal_force(wrench_compensated) -> float:
        """Normal contact force, compression positive: ``f_n = -F_e,z``, N.

        The tool axis ``+z`` of S points into the workpiece, so the workpiece
        pushes the tool along ``-z`` when pressed.
        """
        w = _read_vector("wrench_compensated", wrench_compensated, 6)
        return -w[2]


def simulate_sensor_readings(model: ToolGravityModel, poses_abc, *, contact_wrench=None,
                             force_noise_N: float = 0.0, torque_noise_Nm: float = 0.0,
                             seed: int | None = 0) -> np.ndarray:
    """Synthetic raw F/T readings ``W_m = W_G + W_e + bias + noise``.

    Parameters
    ----------
    model : ToolGravityModel
        The true tool and bias.
    poses_abc : array_like, shape (n, 3)
        KUKA angles ``(A, B, C)`` of each sample, rad.
    contact_wrench : array_like, shape (6,) or (n, 6), optional
        Wrench the workpiece exerts on the tool, in S (default: none).
    force_noise_N, torque_noise_Nm : float
        Standard deviation of white Gaussian noise on each force (N) and
        torque (N m) component; >= 0.
    seed : int or None
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    ndarray, shape (n, 6)
    """
    poses = np.asarray(poses_abc, dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(poses)):
        raise ValueError("poses_abc has non-finite entries")
    sf = check_range("force_noise_N", force_noise_N, 0.0, math.inf, "N")
    st = check_range("torque_noise_Nm", torque_noise_Nm, 0.0, math.inf, "N m")
    bias = np.array(model.force_bias_S + model.torque_bias_S)
    W = np.array([model.gravity_wrench_from_abc(*p) for p in poses]) + bias
    if contact_wrench is not None:
        We = np.asarray(contact_wrench, dtype=float)
        if We.shape not in ((6,), (len(poses), 6)):
            raise ValueError(f"contact_wrench must have shape (6,) or ({len(poses)}, 6), "
                             f"got {We.shape}")
        W = W + We
    rng = np.random.default_rng(seed)
    noise = rng.standard_normal(W.shape) * np.array([sf] * 3 + [st] * 3)
    return W + noise


# ---------------------------------------------------------------------------
# Identification
# ---------------------------------------------------------------------------

# Twelve static poses (A, B, C), degrees, that a user can teach on a wrist-mounted
# grinding tool: tool down (C = 180), tilted by 30 to 60 degrees about each sensor
# axis, and horizontal. The gravity directions they give in S span a cone of about
# 60 degrees half-angle (condition number of the force problem about 1.8), and do
# not lie on one plane through a single axis, so both the weight vs force bias and
# the centre of mass vs torque bias are well separated. A does not change the weight
# seen by the sensor; its values only keep the poses reachable and varied.
IDENTIFICATION_POSES_ABC_DEG = (
    (0.0, 0.0, 180.0),
    (0.0, 0.0, 135.0),
    (0.0, 0.0, -135.0),
    (0.0, 45.0, 180.0),
    (0.0, -45.0, 180.0),
    (90.0, 0.0, 90.0),
    (-90.0, 0.0, -90.0),
    (0.0, 60.0, 120.0),
    (0.0, -60.0, -120.0),
    (45.0, 30.0, 150.0),
    (-45.0, -30.0, -150.0),
    (30.0, -30.0, 150.0),
)


def identification_poses_abc() -> np.ndarray:
    """The taught identification poses :data:`IDENTIFICATION_POSES_ABC_DEG`, in rad.

    Returns
    -------
    ndarray, shape (12, 3)
        Rows ``(A, B, C)``, rad.
    """
    return np.radians(np.array(IDENTIFICATION_POSES_ABC_DEG))


@dc.dataclass(frozen=True)
class IdentificationResult:
    """Outcome of :func:`identify_tool_gravity`."""

    model: ToolGravityModel  # the identified weight, centre of mass and biases
    force_residual_rms_N: float  # RMS of the force fit residual over all components, N
    torque_residual_rms_Nm: float  # RMS of the torque fit residual over all components, N m
    condition_number: float  # max of the two below (the worse-posed of the two fits)
    n_poses: int  # number of static poses used
    force_condition_number: float  # cond of the [g_i, I] design (G vs force bias)
    torque_condition_number: float  # cond of the [-[g_i]x, I] design (G c vs torque bias)
    tilt_spread_deg: float  # arccos |mean g_i|: cone half-angle of the gravity directions, deg
    tilt_spread_second_axis_deg: float  # spread across the main axis of variation, deg


def _skew(v: np.ndarray) -> np.ndarray:
    """Stacked cross-product matrices: ``_skew(v)[i] @ x == cross(v[i], x)``."""
    z = np.zeros(len(v))
    return np.stack([
        np.stack([z, -v[:, 2], v[:, 1]], axis=-1),
        np.stack([v[:, 2], z, -v[:, 0]], axis=-1),
        np.stack([-v[:, 1], v[:, 0], z], axis=-1),
    ], axis=1)


def _spreads_deg(g: np.ndarray) -> tuple[float, float]:
    """(cone half-angle, second-axis spread) of unit gravity directions, deg."""
    m = g.mean(axis=0)
    d = g - m
    cov = d.T @ d / len(g)
    lam = np.sort(np.linalg.eigvalsh(cov))
    spread = math.degrees(math.atan2(math.sqrt(max(float(np.trace(cov)), 0.0)),
                                     float(np.linalg.norm(m))))
    # For directions on a cone of half-angle t around any axis, this equals t too;
    # it vanishes when all directions lie on one line (tilting about one axis only).
    across = math.sqrt(min(1.0, max(2.0 * float(lam[0] + lam[1]), 0.0)))
    return spread, math.degrees(math.asin(across))


def identify_tool_gravity(R_BS_list, wrenches, *,
                          min_tilt_spread_deg: float = 10.0) -> IdentificationResult:
    """Identify the tool's weight, centre of mass and the sensor bias by least squares.

    From ``n >= 3`` static, contact-free poses, in two linear steps:

    1. forces: ``F_i = G g_i + b_F`` with ``g_i = R_i^T [0, 0, -1]``,
       unknowns ``(G, b_F)``;
    2. torques: ``M_i = c x F_G,i + b_T = -[F_G,i]x c + b_T`` with
       ``F_G,i = G^ g_i`` from step 1, unknowns ``(c, b_T)``.

    Parameters
    ----------
    R_BS_list : sequence of (3, 3) array_like or RotationMatrix, or ndarray (n, 3, 3)
        Orientation of the sensor at each pose.
    wrenches : array_like, shape (n, 6)
        Raw readings ``[Fx, Fy, Fz, Tx, Ty, Tz]`` at each pose, N and N m,
        taken at rest and out of contact.
    min_tilt_spread_deg : float
        Smallest accepted spread of the gravity directions, deg, in [0, 90).
        Applied to ``tilt_spread_deg`` (weight vs force bias; the force
        problem's condition number is ``cot(spread / 2)``, about 11.4 at the
        default 10 deg) and to ``tilt_spread_second_axis_deg`` (centre of mass
        vs torque bias: tilting about one axis only leaves the centre of mass
        along the gravity directions' common line unobservable).

    Returns
    -------
    IdentificationResult

    Raises
    ------
    ValueError
        Fewer than 3 poses, mismatched lengths, non-finite or non-rotation
        inputs, poses too similar to separate weight from bias, or a
        non-positive identified weight (readings with the wrong sign).
    """
    lo = check_range("min_tilt_spread_deg", min_tilt_spread_deg, 0.0, 90.0, "deg",
                     high_inclusive=False)
    Rs = list(R_BS_list)
    W = np.asarray(wrenches, dtype=float)
    if W.ndim != 2 or W.shape[1] != 6:
        raise ValueError(f"wrenches must have shape (n, 6), got {W.shape}")
    if len(Rs) != len(W):
        raise ValueError(f"R_BS_list has {len(Rs)} poses but wrenches has {len(W)} readings; "
                         "give one reading per pose")
    n = len(Rs)
    if n < 3:
        raise ValueError(f"need at least 3 static poses to identify the tool weight, centre "
                         f"of mass and biases, got {n}")
    for i, w in enumerate(W):
        if not np.all(np.isfinite(w)):
            raise ValueError(f"wrenches[{i}] (pose {i}) has non-finite entries: {w.tolist()}")
    g = np.empty((n, 3))
    for i, R in enumerate(Rs):
        M = _as_matrix(f"R_BS_list[{i}]", R)
        _check_rotation(f"R_BS_list[{i}]", M)
        g[i] = -M[2]

    spread, across = _spreads_deg(g)
    if spread < lo:
        raise ValueError(
            f"ill-conditioned identification: the {n} poses' gravity directions span only "
            f"{spread:.2f} deg (min_tilt_spread_deg = {lo:g}), so the tool weight cannot be "
            "separated from the force bias; tilt the tool more (change B and C by tens of "
            "degrees between poses)")
    if across < lo:
        raise ValueError(
            f"ill-conditioned identification: the {n} poses' gravity directions lie nearly "
            f"on one line (spread {across:.2f} deg across it, min_tilt_spread_deg = {lo:g}), "
            "so the centre of mass cannot be separated from the torque bias; tilt the tool "
            "more, about a second axis too (change both B and C)")

    eye = np.broadcast_to(np.eye(3), (n, 3, 3))
    # Step 1: forces, unknowns [G, b_F].
    A_f = np.concatenate([g[:, :, None], eye], axis=2).reshape(3 * n, 4)
    y_f = W[:, :3].reshape(-1)
    x_f, *_ = np.linalg.lstsq(A_f, y_f, rcond=None)
    G = float(x_f[0])
    if not G > 0.0:
        raise ValueError(
            f"identified weight G = {G:.6g} N is not positive: the readings do not contain "
            "the tool's weight as F = R_BS^T [0, 0, -G] (check the wrench sign convention: "
            "the wrench the tool exerts on the sensor, force first)")
    r_f = y_f - A_f @ x_f
    # Step 2: torques, unknowns [c, b_T], with the identified weight.
    F_G = G * g
    A_t = np.concatenate([-_skew(F_G), eye], axis=2).reshape(3 * n, 6)
    y_t = W[:, 3:].reshape(-1)
    x_t, *_ = np.linalg.lstsq(A_t, y_t, rcond=None)
    r_t = y_t - A_t @ x_t
    # Dimensionless conditioning: the torque design with unit gravity directions
    # (unknowns G c and b_T), so that it does not depend on the weight's units.
    cond_f = float(np.linalg.cond(A_f))
    cond_t = float(np.linalg.cond(np.concatenate([-_skew(g), eye], axis=2).reshape(3 * n, 6)))
    model = ToolGravityModel(weight=G, com_S=tuple(x_t[:3]), force_bias_S=tuple(x_f[1:]),
                             torque_bias_S=tuple(x_t[3:]))
    return IdentificationResult(
        model=model,
        force_residual_rms_N=float(np.sqrt(np.mean(r_f ** 2))),
        torque_residual_rms_Nm=float(np.sqrt(np.mean(r_t ** 2))),
        condition_number=max(cond_f, cond_t),
        n_poses=n,
        force_condition_number=cond_f,
        torque_condition_number=cond_t,
        tilt_spread_deg=spread,
        tilt_spread_second_axis_deg=across,
    )


def identify_tool_gravity_abc(poses_abc, wrenches, *,
                              min_tilt_spread_deg: float = 10.0) -> IdentificationResult:
    """As :func:`identify_tool_gravity`, with the poses as KUKA angles.

    Parameters
    ----------
    poses_abc : array_like, shape (n, 3)
        ``(A, B, C)`` of each pose, rad.
    wrenches : array_like, shape (n, 6)
        Raw readings at each pose.
    min_tilt_spread_deg : float
        See :func:`identify_tool_gravity`.
    """
    poses = np.asarray(poses_abc, dtype=float)
    if poses.ndim != 2 or poses.shape[1] != 3:
        raise ValueError(f"poses_abc must have shape (n, 3), got {poses.shape}")
    if not np.all(np.isfinite(poses)):
        raise ValueError("poses_abc has non-finite entries")
    return identify_tool_gravity([kuka_abc_to_rotation(*p) for p in poses], wrenches,
                                 min_tilt_spread_deg=min_tilt_spread_deg)


def identification_std(R_BS_list, wrenches, result: IdentificationResult):
    """Standard errors of an identification's weight and centre of mass from the residuals
    of its two least-squares steps (:func:`identify_tool_gravity`), assuming independent
    errors of equal variance in each step; the centre of mass's includes the weight's
    error, which scales it (``c^ = c G / G^``).

    Returns
    -------
    (std_weight, std_com, dof_force, dof_torque) : (float, ndarray (3,), int, int)
        N, m, and the residual degrees of freedom ``3 n - 4`` and ``3 n - 6``.
    """
    m = result.model
    W = np.asarray(wrenches, dtype=float)
    n = len(W)
    g = np.array([-_as_matrix(f"R_BS_list[{i}]", R)[2] for i, R in enumerate(R_BS_list)])
    eye = np.broadcast_to(np.eye(3), (n, 3, 3))
    A_f = np.concatenate([g[:, :, None], eye], axis=2).reshape(3 * n, 4)
    r_f = W[:, :3].reshape(-1) - A_f @ np.r_[m.weight, m.force_bias_S]
    dof_f, dof_t = 3 * n - 4, 3 * n - 6
    cov_f = float(r_f @ r_f) / max(dof_f, 1) * np.linalg.inv(A_f.T @ A_f)
    A_t = np.concatenate([-_skew(m.weight * g), eye], axis=2).reshape(3 * n, 6)
    r_t = W[:, 3:].reshape(-1) - A_t @ np.r_[m.com_S, m.torque_bias_S]
    cov_t = float(r_t @ r_t) / max(dof_t, 1) * np.linalg.inv(A_t.T @ A_t)
    # step 2 fits c x (G^ g) to c x (G g): c^ = c G / G^, so the weight's error adds
    # (c / G)^2 var(G) (the force and torque noise independent)
    var_c = np.diag(cov_t)[:3] + (np.asarray(m.com_S) / m.weight) ** 2 * cov_f[0, 0]
    return (math.sqrt(cov_f[0, 0]), np.sqrt(var_c), dof_f, dof_t)
