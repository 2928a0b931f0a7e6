"""The batched loop's stability boundary in (k_e, b_d) against the discrete law's Jury
limit (EQUATIONS.md 4.2), every set started in steady contact and nudged by 10 nm."""

import numpy as np

from drake_grind.scenarios import load_scenario
from drake_grind.sweep import batch_rows, limit_along, measured_boundary, steady_contact_sweep


def test_measured_boundary_brackets_the_jury_limit():
    base = load_scenario("position-step", ["duration=0.7"])
    k_e = np.geomspace(6e6, 3e7, 25)  # 7 % steps
    b_d = [0.0, 2000.0, 5000.0]
    result = steady_contact_sweep(base, k_e, "controller.impedance.b_d", b_d)
    rows = batch_rows(result)
    outcome = np.array([r["outcome"] for r in rows])
    assert {"settled", "stopped: force limit"} <= set(outcome)
    others, k_stable, k_unstable = measured_boundary(
        [r["environment.k_e"] for r in rows], [r["controller.impedance.b_d"] for r in rows],
        outcome, stable=("settled", "not settled"))
    limit = limit_along(result.batch.base, "controller.impedance.b_d", others)
    np.testing.assert_allclose(limit, [1.2e7 + 2e4, 1.6e7 + 2e4, 2.2e7 + 2e4], rtol=1e-12)
    assert np.all(k_stable <= limit) and np.all(limit <= k_unstable), (k_stable, limit,
                                                                       k_unstable)
    # a set well inside the limit comes back to F_d; one well beyond it is stopped
    i_in = len(k_e) + int(np.argmin(np.abs(k_e - 8e6)))  # b_d = 2000 (b_d = 0 rings on)
    assert rows[i_in]["controller.impedance.b_d"] == 2000.0
    assert rows[i_in]["outcome"] == "settled"
    assert abs(rows[i_in]["steady_state_error_N"]) < 1e-3
    assert rows[len(k_e) - 1]["status"].startswith("stopped: force limit")
