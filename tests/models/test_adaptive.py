"""drake_grind.models.adaptive: the online estimator of k_e and x_e (paper Section 3.3), in
its plain-Python form, against hand-computed steps and the law's closed-form limit."""

import math

import numpy as np
import pytest

from drake_grind.models.adaptive import (
    OnlineEnvironmentEstimator,
    estimate_force,
    estimator_step,
)

K_E, X_E = 15000.0, 0.010        # the true environment, N/m and m
R1, R2, T = 10.0, 20.0, 1e-3     # the paper's gains, the controller period


def _estimator(**kw):
    return OnlineEnvironmentEstimator(2e4, 0.013, R1, R2, T, **kw)


def test_one_update_by_hand():
    # x = 10.5 mm, f = 7.5 N: f^ = 2e4 (0.0105 - 0.013) = -50 N, f^ - f = -57.5 N.
    est = _estimator()
    est.update(x=0.0105, f=7.5)
    # k^_e' = -r1 x (f^ - f) = 6.0375 N/(m s); x^_e' = (f^ - f)(r1 x x^_e + r2) / k^_e.
    np.testing.assert_allclose(est.k_e_hat, 2e4 + 1e-3 * 6.0375, rtol=1e-15)
    dx = -57.5 * (10.0 * 0.0105 * 0.013 + 20.0) / 2e4
    np.testing.assert_allclose(est.x_e_hat, 0.013 + 1e-3 * dx, rtol=1e-14)
    np.testing.assert_allclose(est.x_e_hat, 0.012942496, rtol=1e-8)


def test_held_contact_converges_onto_the_equilibrium_line():
    """At a fixed x in contact, f^ - f decays by 1 - T (r1 x^2 + r2) a step, so the
    estimates move a finite way: k^_e by -r1 x e0 / (r1 x^2 + r2), k^_x = k^_e x^_e by
    r2 e0 / (r1 x^2 + r2), onto k^_e (x - x^_e) = f, not to the true k_e, x_e."""
    x = 0.0105
    f = K_E * (x - X_E)                          # 7.5 N
    est = _estimator()
    e0 = estimate_force(2e4, 0.013, x) - f       # -57.5 N
    for _ in range(3000):
        est.update(x, f)
    np.testing.assert_allclose(estimate_force(est.k_e_hat, est.x_e_hat, x), f, rtol=0,
                               atol=1e-9)
    gain = R1 * x * x + R2
    np.testing.assert_allclose(est.k_e_hat, 2e4 - R1 * x * e0 / gain, rtol=1e-9)
    np.testing.assert_allclose(est.k_e_hat * est.x_e_hat, 2e4 * 0.013 + R2 * e0 / gain,
                               rtol=1e-6)
    assert abs(est.k_e_hat - K_E) > 4000.0       # no persistent excitation: k_e not found
    # The reference then gives F_d at this x plus what the next F_d - f asks for.
    np.testing.assert_allclose(est.reference(10.0), x + (10.0 - f) / est.k_e_hat, rtol=1e-12)


def test_gate_holds_the_estimates_out_of_contact():
    est = _estimator(contact_force_threshold=1.0)
    for x, f in [(0.002, 0.0), (0.009, 0.0), (0.01, 1.0)]:   # free space and at the gate
        est.update(x, f)
    assert (est.k_e_hat, est.x_e_hat) == (2e4, 0.013)
    est.update(0.0105, 7.5)
    assert est.x_e_hat < 0.013
    # Ungated, x^_e follows the tool through free space (f = 0, f^ = k^ (x - x^_e) < 0).
    free = _estimator(gate_on_contact=False)
    free.update(0.002, 0.0)
    assert free.x_e_hat < 0.013


def test_projection_keeps_the_stiffness_estimate_above_its_floor():
    est = OnlineEnvironmentEstimator(2e4, 0.013, 1e9, R2, T, k_e_min=500.0)
    est.update(0.02, 0.1)                        # the raw step would take k^_e below 0
    assert est.k_e_hat == 500.0
    assert math.isfinite(est.x_e_hat)


@pytest.mark.parametrize("kw, match", [
    ({"k_e_hat": 0.0}, "k_e_hat must be > 0"),
    ({"T": -1e-3}, "T must be > 0"),
    ({"k_e_min": 0.0}, "k_e_min must be > 0"),
    ({"x_e_hat": float("nan")}, "x_e_hat is NaN"),
])
def test_bad_parameters_raise(kw, match):
    args = {"k_e_hat": 2e4, "x_e_hat": 0.013, "r1": R1, "r2": R2, "T": T} | kw
    with pytest.raises(ValueError, match=match):
        OnlineEnvironmentEstimator(**args)


def test_non_finite_measurement_raises():
    with pytest.raises(ValueError, match="x is NaN"):
        _estimator().update(float("nan"), 1.0)


# The estimator's plain-float path (the 1 kHz controller's) against its scalar-generic twin.
GAINS = dict(r1=10.0, r2=20.0, T=1e-3, k_e_min=100.0, contact_force_threshold=0.5)


def test_float_path_is_bit_identical_to_the_generic_path():
    rng = np.random.default_rng(7)
    for _ in range(500):
        k, xe, x, f = (float(rng.uniform(50.0, 5e4)), float(rng.uniform(-0.02, 0.02)),
                       float(rng.uniform(-0.02, 0.02)), float(rng.uniform(-5.0, 40.0)))
        fast = estimator_step(k, xe, x, f, **GAINS)
        # numpy scalars are not `float`, so they take the Drake scalar-generic branches
        slow = estimator_step(np.float64(k), np.float64(xe), np.float64(x), np.float64(f),
                              **GAINS)
        assert fast == (float(slow[0]), float(slow[1]))


def test_float_path_projects_the_stiffness_onto_its_floor():
    # k' = k + T(-r1 x (k (x - xe) - f)) = 200 - 1e-3 * 10 * 10 * (200 * 10 - 1) = 0.1 N/m,
    # below k_e_min = 100 N/m, so the projection returns the floor.
    k, xe = estimator_step(200.0, 0.0, 10.0, 1.0, **GAINS)
    assert k == 100.0


def test_float_path_holds_estimates_out_of_contact_and_refuses_nonpositive_stiffness():
    assert estimator_step(2e4, 0.01, 0.02, 0.4, **GAINS) == (2e4, 0.01)
    with pytest.raises(ValueError, match="k_e_hat must be > 0"):
        estimator_step(0.0, 0.01, 0.02, 5.0, **GAINS)
