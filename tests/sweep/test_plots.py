"""The sweep's figures name what they show with its unit."""

import pytest

from drake_grind.sweep import SweepSpec, plan_sweep
from drake_grind.sweep.plots import axis_label, plot_failure_map, plot_sweep_heatmaps


@pytest.mark.parametrize("name, label", [
    ("controller.f_d", "controller.f_d (N)"),
    ("path.feed_speed", "path.feed_speed (m/s)"),
    ("controller.impedance.b_d", "controller.impedance.b_d (N s/m)"),
    ("force_fluctuation_max_N", "force fluctuation max (N)"),
    ("force_error_rms_N", "force error RMS (N)"),
    ("efficiency_cm2_per_s", "efficiency (cm²/s)"),  # not "(s)": the longest suffix
    ("approach_speed_max_mm_per_s", "approach speed max (mm/s)"),
    ("k_e_hat_final_N_per_m", "k e hat final (N/m)"),
    ("removal_depth_mean_um", "removal depth mean (µm)"),
    ("removed_volume_mm3", "removed volume (mm³)"),
    ("force_in_band_pct", "force in band (%)"),
    ("settling_time_contact_s", "settling time contact (s)"),
    # no known unit: the name as it is (a key is never read as a metric)
    ("controller.adaptation.r1", "controller.adaptation.r1"),
    ("path.dwell_s", "path.dwell_s"),
    ("samples", "samples"),
    ("_N", "_N"),
])
def test_axis_label(name, label):
    assert axis_label(name) == label


def test_a_heat_map_and_the_failure_map_label_their_axes_with_units():
    plan = plan_sweep(SweepSpec("position-step", ["duration=0.3"],
                                ["controller.f_d=4,6", "environment.k_e=1e4,2e4"]))
    rows = [{"set": i, "controller.f_d": f, "environment.k_e": k, "status": "completed",
             "outcome": "settled", "impact_peak_N": f + k * 1e-4}
            for i, (f, k) in enumerate([(4.0, 1e4), (4.0, 2e4), (6.0, 1e4), (6.0, 2e4)])]
    fig = plot_sweep_heatmaps(rows, plan, ["impact_peak_N"])
    ax = fig.axes[0]
    assert ax.get_xlabel() == "controller.f_d (N)"
    assert ax.get_ylabel() == "environment.k_e (N/m)"
    assert ax.get_title().startswith("impact peak (N)")
    assert fig.axes[1].get_ylabel() == "impact peak (N)"  # the colour bar
    assert fig.get_suptitle() == "position-step: 4 sets, batch engine"
    fail = plot_failure_map(rows, "controller.f_d", "environment.k_e")
    assert fail.axes[0].get_xlabel() == "controller.f_d (N)"
