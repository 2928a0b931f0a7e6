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
    assert isinstance(fig, Figure) and len(fig.axes) == 2          # image and colour bar
    ax, bar = fig.axes
    image = ax.images[0].get_array()
    np.testing.assert_allclose(image, 1e6 * m.removal_depth, rtol=0, atol=0)
    assert ax.images[0].get_extent() == [0.0, 120.0, 0.0, 120.0]
    assert bar.get_ylabel() == "removal depth (µm)"
    assert f"{1e9 * m.removed_volume:.3g} mm³" in ax.get_title()
    with pytest.raises(ValueError, match="fig must be empty"):
        plot_removal(m, fig=fig)
    with pytest.raises(ValueError, match="removal_map must be a RemovalMap"):
        plot_removal(np.zeros((3, 3)))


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
