"""drake_grind.cell.simulation.cell_metrics on a constructed cell run with known answers."""

import numpy as np

from drake_grind.cell.simulation import CellResult, cell_metrics
from drake_grind.scenarios import load_scenario

DT = 1e-3
F_D = 5.0


def _cell_result():
    """A 2 s program (contact at 0.5 s, 5 N) and 0.5 s of retract after it (contact gone by
    2.1 s). Compensation residual |F_comp - F_true| (3-vector): 2 mN everywhere, except
    5 mN at one free-space sample and 50 mN over 100 samples in contact. The compensated
    normal force reads 0.7 mN high at the program's end and 0.3 N off after the retract.
    A unwraps from 179 deg through 180 to -179 deg (a span of 2 deg), C sweeps 30 deg."""
    sc = load_scenario("arm-position-step", ["duration=2.0"])
    t = np.arange(2501) * DT
    n = t.size
    force = np.where((t > 0.5 - DT / 2) & (t < 2.1 - DT / 2), F_D, 0.0)
    F_true = np.column_stack([np.zeros(n), np.zeros(n), -force])
    resid = np.tile([0.002, 0.0, 0.0], (n, 1))
    resid[200] = [0.003, -0.004, 0.0]                 # 5 mN, before contact
    resid[1000:1100] = [0.0, 0.0, 0.05]               # 50 mN, in contact
    wrench_comp = np.hstack([F_true + resid, np.zeros((n, 3))])
    force_measured = force.copy()
    force_measured[2000] += 7e-4                      # t = 2.0 s, the program's last sample
    force_measured[-1] = 0.3                          # after the retract
    saturated = np.zeros(n)
    saturated[[1200, 1201, 1500]] = 1.0
    limited = np.cumsum(np.where(np.arange(n) % 500 == 1, 1.0, 0.0))
    a_deg = np.interp(t, [0.0, 2.5], [179.0, 181.0])
    a_deg = (a_deg + 180.0) % 360.0 - 180.0            # as reported: wraps at 180 deg
    abc = np.radians(np.column_stack([a_deg, np.full(n, 10.0), np.linspace(0.0, 30.0, n)]))
    z = np.zeros(n)
    r = CellResult(
        scenario=sc, t=t, force=force, force_measured=force_measured,
        wrench_raw=wrench_comp.copy(), wrench_compensated=wrench_comp, contact_force_S=F_true,
        position=z, command=z, reference=z, k_e_hat=np.full(n, 2e4), x_e_hat=np.full(n, 0.01),
        k_e=np.full(n, 15000.0), x_e=np.full(n, 0.01), sensor_abc=abc, saturated=saturated,
        limited_cycles=limited, metrics={})
    return r, resid


def test_cell_metrics_on_a_constructed_run():
    r, resid = _cell_result()
    m = cell_metrics(r, wall_time_s=5.0)
    # In free space (before first contact at 0.5 s) the largest residual is the 5 mN one;
    # the 50 mN in contact is not gravity compensation's.
    np.testing.assert_allclose(m["gravity_residual_max_N"], 0.005, rtol=1e-12)
    # The RMS of |residual| over the whole run (the mean would be 3.9 mN).
    norm = np.linalg.norm(resid, axis=1)
    np.testing.assert_allclose(m["compensation_error_rms_N"], np.sqrt(np.mean(norm**2)),
                               rtol=1e-12)
    np.testing.assert_allclose(m["compensation_error_rms_N"], 0.0101886, rtol=1e-4)
    # Measured at the program's end, in contact; not after the retract (0.3 N off there).
    np.testing.assert_allclose(m["measured_force_error_N"], 7e-4, rtol=1e-9)
    assert m["sensor_saturated_samples"] == 3
    assert m["interface_limited_cycles"] == 5
    np.testing.assert_allclose(m["sensor_abc_span_deg"], [2.0, 0.0, 30.0], atol=1e-3)
    # The 1-D keys on the program: contact at 0.5 s and settled at once; the retract that
    # ends the run is not a loss of contact.
    np.testing.assert_allclose(m["t_first_contact_s"], 0.5, rtol=0, atol=1e-12)
    assert m["settling_time_contact_s"] == 0.0
    assert m["contact_lost"] is False
    np.testing.assert_allclose(m["t_end_s"], 2.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(m["real_time_factor"], 2.001 / 5.0, rtol=1e-9)


def test_cell_metrics_flags_a_contact_loss_in_the_program():
    r, _ = _cell_result()
    r.force[1500:1510] = 0.0
    assert cell_metrics(r, None)["contact_lost"] is True
