"""What is read off a job's result (drake_grind.job.metrics helpers, the experiment table),
on constructed results with known answers."""

from types import SimpleNamespace

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from drake_grind.job.experiment import experiment_table
from drake_grind.job.metrics import corrected_points, fluctuation_from_point


def _result():
    """Three taught points along x, tool axis down (z_T = -z_W); the TCP passes point 1 at
    sample 4 and point 2 at sample 7, 0.2 mm and 0.3 mm below its taught point."""
    R = RotationMatrix.MakeXRotation(np.pi)  # z_T = -z_W
    taught = [RigidTransform(R, [x, 0.0, 0.5]) for x in (0.0, 0.1, 0.2)]
    t = np.arange(10) * 0.1
    index = np.array([0, 0, 0, 0, 1, 1, 1, 1, 1, 1], dtype=float)
    progress = np.array([0, 0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0, 1.0, 1.0])
    tcp = np.array([[0.0, 0, 0.5]] * 10)
    tcp[2] = [0.0, 0, 0.5 - 1e-4]      # motion starts at sample 2 (dwell 0.2 s)
    tcp[4] = [0.1, 0, 0.5 - 2e-4]
    tcp[7] = [0.2, 0, 0.5 - 3e-4]
    force = np.array([0, 0, 16.0, 19.0, 15.0, 15.5, 16.2, 16.0, 0, 0])
    scenario = SimpleNamespace(path=SimpleNamespace(dwell=0.2),
                               controller=SimpleNamespace(f_d=16.0))
    return SimpleNamespace(motion_start_s=0.2, t=t, index=index, progress=progress,
                           tcp_position=tcp, force=force,
                           taught_W=np.array([X.translation() for X in taught]),
                           plan=SimpleNamespace(X_WT_all=taught), scenario=scenario)


def test_corrected_points_are_the_passages_along_the_tool_axis():
    ids, samples, dist = corrected_points(_result())
    np.testing.assert_array_equal(ids, [0, 1, 2])
    np.testing.assert_array_equal(samples, [2, 4, 7])
    # below the taught point along -z_W is +z_T: into the part
    np.testing.assert_allclose(dist, [1e-4, 2e-4, 3e-4], rtol=1e-9)


def test_fluctuation_from_point_leaves_out_the_start_up():
    r = _result()
    # moving while progress < 1: samples 2..6; from point 1 on (index >= 1): 4..6
    assert fluctuation_from_point(r, 0) == pytest.approx(3.0)   # 19 N at sample 3 (start-up)
    assert fluctuation_from_point(r, 1) == pytest.approx(1.0)   # 15 N at sample 4
    assert fluctuation_from_point(r, 2) is None


def test_experiment_table_puts_each_controller_beside_the_paper():
    rows = [{"f_d_N": 16.0, "paper_fluctuation_max_N": 2.7, "paper_fluctuation_pct": 16.9,
             "paper_efficiency_cm2_per_s": 0.89,
             "adaptive_force_fluctuation_max_N": 1.126, "adaptive_force_fluctuation_pct": 7.04,
             "adaptive_force_error_rms_N": 0.253, "fixed_force_fluctuation_max_N": 7.62,
             "fixed_force_fluctuation_pct": 47.6, "fixed_force_error_rms_N": 0.89,
             "adaptive_residual_mark_height_um": 23.51,
             "adaptive_efficiency_cm2_per_s": 14.89,
             "adaptive_efficiency_20_passes_cm2_per_s": 0.7445},
            {"f_d_N": 4.0, "adaptive_efficiency_cm2_per_s": 30.0,
             "adaptive_efficiency_20_passes_cm2_per_s": None}]
    lines = experiment_table(rows).splitlines()
    assert lines[0].split("|")[0].strip() == "F_d"
    assert lines[0].split("|")[-1].split() == ["eff.", "20", "passes", "paper"]
    cells = [c.split() for c in lines[2].split("|")]
    # The efficiency beside the paper's is the one for the paper's 20 passes (0.74), not
    # that of the one pass run (14.89).
    assert cells == [["16"], ["2.70", "16.9"], ["1.13", "7.0", "0.25"],
                     ["7.62", "47.6", "0.89"], ["23.51"], ["0.74", "0.89"]]
    assert lines[3].split("|")[-1].split() == ["n/a", "n/a"]
    assert "paper efficiency: 0.89 cm2/s" in lines[-2]
