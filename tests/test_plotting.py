"""drake_grind.plotting: the removal-map figures draw what they are given, in µm and mm."""
import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from drake_grind.models.removal_map import RemovalMap
from drake_grind.plotting import plot_removal, plot_residual_marks

TILT = math.radians(2.0)


def _ground_map():
    m = RemovalMap((0.0, 0.0, 0.12, 0.12), 1e-3)
    m.apply((0.06, 0.06), (1.0, 0.0), 16.0, 0.1, tilt=TILT, feed_speed=0.0)
    return m


def test_removal_map_is_drawn_in_um_over_mm():
    m = _ground_map()
    fig = plot_removal(m)
    assert isinstance(fig, Figure) and len(fig.axes) == 3  # map, profile, colour bar
    ax, prof, bar = fig.axes
    image = ax.images[0].get_array()
    np.testing.assert_allclose(image, 1e6 * m.removal_depth, rtol=0, atol=0)
    assert ax.images[0].get_extent() == [0.0, 120.0, 0.0, 120.0]
    assert ax.images[0].get_interpolation() == "antialiased"  # no moiré on the cusps
    assert bar.get_xlabel() == "removal depth (µm)"
    # the profile: one step per cell row, the mean over x in µm, at the map's resolution
    stairs = prof.patches[-1].get_data()
    np.testing.assert_allclose(stairs.values, 1e6 * m.removal_depth.mean(axis=1), rtol=1e-12)
    np.testing.assert_allclose(stairs.edges, np.arange(121.0), rtol=0, atol=1e-9)
    assert f"{1e9 * m.removed_volume:.3g} mm³" in fig.get_suptitle()
    with pytest.raises(ValueError, match="fig must be empty"):
        plot_removal(m, fig=fig)
    with pytest.raises(ValueError, match="removal_map must be a RemovalMap"):
        plot_removal(np.zeros((3, 3)))


def _job_like():
    """A job's result by hand: 1 s of approach, 2 s along a 0.2 m path at 16 N with a
    0.5 N bump, 0.5 s of retract down to 0 N."""
    from types import SimpleNamespace as NS
    t = np.arange(0.0, 3.5, 0.001)
    progress = np.clip((t - 1.0) / 2.0, 0.0, 1.0)
    force = np.where(t < 1.0, 0.0, 16.0) + 0.5 * np.exp(-((t - 2.0) / 0.05) ** 2)
    force = np.where(t > 3.0, 16.0 * np.clip(1 - (t - 3.0) / 0.2, 0, 1), force)
    sc = NS(controller=NS(f_d=16.0, estimates_environment=True), settle_band=0.02, passes=1,
            path=NS(compensate_next=False, kind="zigzag"), name="by-hand",
            description="a 200 x 300 mm patch (stale: the run was overridden)")
    return NS(scenario=sc, plan=NS(pass_lengths=[0.2]), t=t, progress=progress,
              motion_start_s=1.0, force=force, force_measured=force.copy(),
              metrics={"force_fluctuation_max_N": 0.5, "force_fluctuation_pct": 3.125,
                       "t_first_contact_s": 0.9, "impact_peak_N": 17.0},
              x_e_hat=np.where(t > 3.0, -0.01, -0.0014), command=np.full(t.size, -0.0003),
              compensation=np.zeros((t.size, 2)))


def test_job_force_is_scaled_to_the_grinding_phase():
    from drake_grind.plotting import plot_job_force
    fig = plot_job_force(_job_like())
    ax_f, ax_c = fig.axes[:2]
    # grinding: 16 N .. 16.5 N, the band 15.68 .. 16.32 N, the fluctuation 15.5 .. 16.5 N:
    # the span 15.5 .. 16.5 N padded by 15 % each side; the retract's 0 N is off the axis
    np.testing.assert_allclose(ax_f.get_ylim(), (15.5 - 0.15, 16.5 + 0.15), rtol=0,
                               atol=1e-9)
    # the lower panel: x_e_hat -1.4 mm and x_c -0.3 mm while grinding (-10 mm only after)
    np.testing.assert_allclose(ax_c.get_ylim(), (-1.4 - 0.165, -0.3 + 0.165), rtol=0,
                               atol=1e-9)
    labels = [t.get_text() for t in ax_f.get_legend().get_texts()]
    assert "approach: contact at 0.90 s, impact 17 N" in labels
    assert "retract from 3.00 s (force to 0 N, off the axis)" in labels
    assert "F_d ± 2 % (± 0.32 N)" in labels
    assert ax_f.get_ylabel() == "normal force (N)"
    assert ax_f.get_legend().get_bbox_to_anchor().x0 > ax_f.get_window_extent().x1 - 1
    # the title says what was run (0.2 m of path), not the scenario's description
    assert fig.get_suptitle() == "by-hand: zigzag, 200 mm of path in 1 pass at F_d = 16 N"
    job = _job_like()
    job.scenario.passes, job.plan.pass_lengths = 2, [0.2, 0.2]
    job.metrics["engine"] = "reduced"
    assert plot_job_force(job).get_suptitle() == ("by-hand: zigzag, 400 mm of path in 2 "
                                                  "passes at F_d = 16 N (reduced engine: "
                                                  "no arm dynamics)")


def test_job_path_shows_the_radius_in_mm_with_labelled_zone_bounds():
    from drake_grind.models.workpiece import BladeSurface
    from drake_grind.plotting import plot_job_path
    b = BladeSurface()
    path = np.array([[0.47, 0.32], [0.53, 0.32], [0.53, 0.34], [0.47, 0.34]])
    fig = plot_job_path(b, patch=(0.47, 0.32, 0.06, 0.04), path_xy=path, nx=60, ny=40)
    ax, ax_z = fig.axes[:2]
    labels = {t.get_text() for t in ax.texts}
    assert "R = 1000 mm" in labels and "R = 1724 mm" in labels  # 1/0.001, 1/0.00058 1/mm
    np.testing.assert_allclose(ax_z.lines[1].get_xydata(), 1e3 * path, rtol=1e-12)
    np.testing.assert_allclose(ax_z.get_xlim(), (470 - 4.8, 530 + 4.8), rtol=1e-12)
    assert fig.axes[2].get_ylabel() == "radius of curvature (mm)"
    # a plate has no curvature: one colour at the 100 m end of the scale, no zone bound
    from drake_grind.models.workpiece import Plane
    flat = plot_job_path(Plane(), patch=(-0.03, -0.02, 0.06, 0.04), path_xy=path - 0.5,
                         nx=20, ny=20)
    assert not [t for t in flat.axes[0].texts if t.get_text().startswith("R = ")]
    assert flat.axes[2].get_ylabel() == "radius of curvature (mm)"
    with pytest.raises(ValueError, match=r"path_xy must be \(N, 2\) with N >= 2"):
        plot_job_path(b, patch=(0.47, 0.32, 0.06, 0.04), path_xy=[[0.5, 0.3]])


def test_residual_marks_are_drawn_against_whole_passes():
    fig = plot_residual_marks([50.0, 30.0, 12.0, 4.0], target_um=5.0)
    ax = fig.axes[0]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), [50.0, 30.0, 12.0, 4.0], rtol=0, atol=0)
    np.testing.assert_allclose(ax.lines[0].get_xdata(), [0, 1, 2, 3], rtol=0, atol=0)
    assert ax.lines[1].get_ydata()[0] == 5.0                        # the target line
    fig.canvas.draw()
    ticks = ax.get_xticks()
    assert np.all(ticks == np.round(ticks))                         # passes are whole
    assert ax.get_ylabel() == "residual mark height (µm)"
    with pytest.raises(ValueError, match="residual_heights_um must be a non-empty"):
        plot_residual_marks([])
