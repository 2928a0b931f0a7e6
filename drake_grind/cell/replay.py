"""A run's Meshcat replay with what happened drawn into the scene, offline and inline.

Drake's ``MeshcatVisualizer`` records the arm, the tool and the fixtures. Before the
recording is published, :func:`draw_replay_overlay` adds

- the path: the nominal TCP path (the taught points of a job, the programmed sweep of
  an arm scenario) as a blue line, and the path the TCP really took as an orange one,
  both lifted 1 mm off the surface so that they show;
- the contact force: a red arrow beside the wheel (``ARROW_OFFSET_M`` from the TCP
  along the tool's x axis), along the surface normal, ``FORCE_SCALE_M_PER_N`` long per
  newton, animated with the force; a grey translucent bar beside it is F_d to scale.

:func:`save_replay` writes the whole as one standalone HTML file (Meshcat's
``StaticHtml``: its JavaScript is embedded, it opens without a network), and
:func:`inline_replay` shows such a file in a notebook's output cell (an ``iframe`` with
the page in ``srcdoc``, no server or file access needed). ``simulate_cell`` and
``run_job`` call :func:`save_replay` when given ``meshcat_html``.
"""

from __future__ import annotations

import html as _html
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from pydrake.geometry import Cylinder, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from drake_grind.cell.robot_models import WHEEL_OUTER_RADIUS
from drake_grind.running import save_meshcat_recording

__all__ = ["FORCE_SCALE_M_PER_N", "ARROW_OFFSET_M", "OVERLAY_PREFIX", "draw_replay_overlay",
           "save_replay", "InlineReplay", "inline_replay"]

#: Length of the force arrow per newton of contact force, m/N (16 N: 80 mm).
FORCE_SCALE_M_PER_N = 0.005
#: Where the arrow stands: this far from the TCP along the tool's x axis, m (beside the
#: 75 mm wheel, which would hide an arrow on its axis).
ARROW_OFFSET_M = WHEEL_OUTER_RADIUS + 0.015
#: Meshcat path under which the overlay lives.
OVERLAY_PREFIX = "/drake/overlay"
_LIFT_M = 0.001  # the lines above the surface, m
_PATH_RGBA = Rgba(0.1, 0.35, 0.9, 1.0)
_TRACE_RGBA = Rgba(0.95, 0.5, 0.05, 1.0)
_FORCE_RGBA = Rgba(0.85, 0.1, 0.1, 1.0)
_TARGET_RGBA = Rgba(0.4, 0.4, 0.4, 0.35)
_SHAFT_RADIUS_M = 0.002


def _lifted(poses: Sequence[RigidTransform], offsets=None) -> np.ndarray:
    """TCP positions moved ``_LIFT_M`` out of the surface (against the tool axis), (3, N);
    ``offsets`` (N,) first moves each along its tool axis (the normal position x)."""
    p = np.array([X.translation() for X in poses], dtype=float)
    z = np.array([X.rotation().col(2) for X in poses], dtype=float)
    if offsets is not None:
        p = p + np.asarray(offsets, dtype=float)[:, None] * z
    return (p - _LIFT_M * z).T


def draw_replay_overlay(meshcat, *, t, force, position, pose_at: Callable[[float], RigidTransform],
                        f_d: float, path_poses: Sequence[RigidTransform] | None = None,
                        t_end: float | None = None) -> int:
    """Draw the path and animate the contact force in ``meshcat``'s recording.

    Call it after the recording has stopped and before it is published (as
    :func:`save_replay` does).

    Parameters
    ----------
    meshcat : pydrake.geometry.Meshcat
        Holding the run's recording (``get_mutable_recording``).
    t : ndarray (N,)
        Sample times of the signals, s.
    force : ndarray (N,)
        True normal contact force, N.
    position : ndarray (N,)
        The TCP's position along the nominal tool axis (the ``normal_position`` the
        controller sees, positive into the part), m.
    pose_at : callable
        ``pose_at(t)``: the nominal TCP pose ``X_WTn(t)`` (``ToolAxisTarget.nominal_pose``,
        ``PathTiming.pose``).
    f_d : float
        The target force, N (the grey bar).
    path_poses : sequence of RigidTransform, optional
        The nominal path to draw (a job's taught points); default ``pose_at`` at every
        replay frame. A path that does not move is not drawn.
    t_end : float, optional
        Last time to animate, s (default the last sample).

    Returns
    -------
    int
        The number of replay frames animated.
    """
    t = np.asarray(t, dtype=float)
    force = np.asarray(force, dtype=float)
    position = np.asarray(position, dtype=float)
    if t.size == 0:
        return 0
    anim = meshcat.get_mutable_recording()
    fps = float(anim.frames_per_second())
    t_end = float(t[-1] if t_end is None else t_end)
    n_frames = int(np.floor(t_end * fps + 1e-9)) + 1
    times = np.arange(n_frames) / fps
    idx = np.clip(np.searchsorted(t, times, side="right") - 1, 0, t.size - 1)
    poses = [pose_at(float(tf)) for tf in times]
    trace = _lifted(poses, position[idx])
    path = _lifted(path_poses) if path_poses is not None else _lifted(poses)
    root = OVERLAY_PREFIX
    if np.ptp(path, axis=1).max() > 1e-6:
        meshcat.SetLine(f"{root}/path", path, 2.0, _PATH_RGBA)
    if np.ptp(trace, axis=1).max() > 1e-6:
        meshcat.SetLine(f"{root}/tcp", trace, 2.0, _TRACE_RGBA)

    # The arrow: a frame at its foot (its +z out of the surface), a scaled unit shaft
    # under it and a ball at the tip; F_d as a fixed translucent bar beside it.
    arrow = f"{root}/force"
    meshcat.SetObject(f"{arrow}/shaft/unit", Cylinder(_SHAFT_RADIUS_M, 1.0), _FORCE_RGBA)
    meshcat.SetTransform(f"{arrow}/shaft/unit", RigidTransform([0.0, 0.0, 0.5]))
    meshcat.SetObject(f"{arrow}/tip", Sphere(2.5 * _SHAFT_RADIUS_M), _FORCE_RGBA)
    length_d = FORCE_SCALE_M_PER_N * abs(f_d)
    if length_d > 0:
        meshcat.SetObject(f"{arrow}/f_d", Cylinder(0.7 * _SHAFT_RADIUS_M, length_d),
                          _TARGET_RGBA)
        meshcat.SetTransform(f"{arrow}/f_d", RigidTransform([0.008, 0.0, 0.5 * length_d]))
    flip = RotationMatrix.MakeXRotation(np.pi)
    for frame, (X, i) in enumerate(zip(poses, idx, strict=True)):
        R = X.rotation()
        foot = X.translation() + position[i] * R.col(2) + ARROW_OFFSET_M * R.col(0)
        length = max(FORCE_SCALE_M_PER_N * max(float(force[i]), 0.0), 1e-6)
        X_foot = RigidTransform(R @ flip, foot - _LIFT_M * R.col(2))
        anim.SetTransform(frame, arrow, X_foot)
        anim.SetProperty(frame, f"{arrow}/shaft", "scale", [1.0, 1.0, length])
        anim.SetTransform(frame, f"{arrow}/tip", RigidTransform([0.0, 0.0, length]))
        if frame == 0:  # the scene as it opens, before the replay plays
            meshcat.SetTransform(arrow, X_foot)
            meshcat.SetProperty(f"{arrow}/shaft", "scale", [1.0, 1.0, length])
            meshcat.SetTransform(f"{arrow}/tip", RigidTransform([0.0, 0.0, length]))
    return n_frames


def save_replay(visualizer, meshcat, path, overlay: Callable | None = None) -> Path:
    """Stop ``visualizer``'s recording, draw ``overlay(meshcat)`` into it, publish it and
    write ``meshcat.StaticHtml()`` to ``path`` (one file, opens offline)."""
    save_meshcat_recording(visualizer, meshcat, path, before_publish=overlay)
    return Path(path)


class InlineReplay:
    """A standalone Meshcat page shown in a notebook's output (an ``iframe`` whose
    ``srcdoc`` is the page: no server, no network). ``html`` is the page's text."""

    def __init__(self, html: str, *, height_px: int = 520):
        self.html = html
        self.height_px = int(height_px)

    def _repr_html_(self) -> str:
        return (f'<iframe srcdoc="{_html.escape(self.html, quote=True)}" '
                f'style="width: 100%; height: {self.height_px}px; border: 1px solid #ddd" '
                'allowfullscreen></iframe>')

    def __repr__(self) -> str:
        return f"InlineReplay({len(self.html) / 1e6:.1f} MB of Meshcat page)"


def inline_replay(path, *, height_px: int = 520) -> InlineReplay:
    """The Meshcat replay saved at ``path`` (``meshcat_html=`` of ``simulate_cell`` or
    ``run_job``), for ``display`` in a notebook."""
    return InlineReplay(Path(path).read_text(), height_px=height_px)
