"""The guarded RLS of models.rls: a hand computation of its first step, its guards, and
the recovery of a known environment from synthetic data."""

import numpy as np
import pytest

from drake_grind.config import RlsConfig
from drake_grind.models.rls import rls_initial_covariance, rls_step, rls_trusted

P0 = rls_initial_covariance(1e4, 100.0, 0.1)  # diag(1e10, 1e6)
Q = 0.1**2 * 1e-3 / 0.1**2  # k_x_walk 0.1 N/sqrt(s) over T = 1 ms, normalised by 0.1 N


def _kw(**over):
    kw = dict(forgetting=1.0, k_x_walk=Q, dead_zone=0.05, excitation_min=0.05,
              reset_error=1.0, reset_sigmas=5.0, force_std=0.1, P0=P0, covariance_limit=1.0,
              k_e_min=100.0)
    kw.update(over)
    return kw


def test_initial_covariance_is_the_prior_over_the_noise():
    np.testing.assert_allclose(P0, (1e10, 0.0, 1e6), rtol=1e-14)


def test_first_step_against_a_hand_computation():
    # theta0 = [2e4 N/m, 2e4 * 0.013 = 260 N], one sample x = 10.5 mm, f = 7.5 N.
    x, f = 0.0105, 7.5
    eps = 7.5 - (2e4 * 0.0105 - 260.0)  # 57.5 N
    g1, g2 = 1e10 * x - 0.0, 0.0 * x - 1e6  # P phi
    r = x * g1 - g2  # 2.1025e6
    K1, K2 = g1 / (1.0 + r), g2 / (1.0 + r)
    expected = (2e4 + K1 * eps, 260.0 + K2 * eps, 1e10 - K1 * g1, 0.0 - K1 * g2,
                1e6 - K2 * g2 + Q)
    got = rls_step(2e4, 260.0, *P0, x, f, **_kw())
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    # the sample is fitted: the new prediction error is eps / (1 + r)
    np.testing.assert_allclose(f - (got[0] * x - got[1]), eps / (1.0 + r), rtol=1e-6)


def test_without_forgetting_it_is_the_batch_least_squares_with_its_prior():
    # lambda = 1, q = 0: RLS after n samples minimises sum eps^2 + (theta - theta0)' P0^-1
    # (theta - theta0), exactly (the batch normal equations, solved here directly).
    xs = np.array([0.0102, 0.0104, 0.0103])
    fs = 15000.0 * (xs - 0.010) + np.array([0.03, -0.05, 0.02])
    th = (2e4, 260.0, *P0)
    for x, f in zip(xs, fs, strict=True):
        th = rls_step(*th, float(x), float(f), **_kw(k_x_walk=0.0, dead_zone=0.0))
    Phi = np.column_stack([xs, -np.ones(3)])
    W0 = np.diag([1.0 / P0[0], 1.0 / P0[2]])
    batch = np.linalg.solve(Phi.T @ Phi + W0, Phi.T @ fs + W0 @ [2e4, 260.0])
    np.testing.assert_allclose(th[:2], batch, rtol=1e-8)


def test_a_tool_at_rest_on_a_predicted_surface_updates_nothing():
    # eps = 0 and phi' P phi = 1e-6 x^2 + 1e-3 below excitation_min: no update, no forgetting
    P = (1e-6, 0.0, 1e-3)
    state = (15000.0, 150.0, *P)
    assert rls_step(*state, 0.0103333, 15000.0 * 0.0003333, **_kw()) == state


def test_out_of_contact_nothing_is_updated():
    state = (2e4, 260.0, *P0)
    assert rls_step(*state, 0.005, 0.0, **_kw()) == state


def test_a_significant_misprediction_resets_the_covariance():
    # An identified model (small P) that mispredicts by 1.67 N (a stiffness step at 5 N)
    # starts again from P0: its next covariance is P0's update, not the small one's.
    P = (2.5e4, 290.0, 3.3)
    x = 0.0103333
    reset = rls_step(15000.0, 150.0, *P, x, 10000.0 * (x - 0.010), **_kw())
    fresh = rls_step(15000.0, 150.0, *P0, x, 10000.0 * (x - 0.010), **_kw())
    np.testing.assert_allclose(reset, fresh, rtol=1e-12)
    # the same error within the model's own uncertainty (P = P0, not yet identified) or
    # below reset_error does not reset
    small = rls_step(15000.0, 150.0, *P, x, 15000.0 * (x - 0.010) - 0.5, **_kw())
    assert small[2] < 2.6e4


def test_the_stiffness_estimate_is_projected_above_its_floor():
    th = rls_step(150.0, 1.0, *P0, 0.0101, 0.01, **_kw(k_e_min=1000.0))
    assert th[0] == 1000.0


def test_the_covariance_bound_stops_the_forgetting():
    # exponential forgetting 0.9 with a bound at P0: a P at the bound is not inflated
    P = (1e10, 0.0, 1e6)
    th = rls_step(2e4, 260.0, *P, 0.0, 0.06, **_kw(forgetting=0.9, excitation_min=0.5,
                                                   contact_force_threshold=0.0))
    assert th[4] <= 1e6 and th[2] <= 1e10


def test_trusted_once_both_deviations_are_a_tenth_of_the_prior():
    assert rls_trusted(0.99e8, 0.99e4, P0, 0.1)
    assert not rls_trusted(1.01e8, 0.99e4, P0, 0.1)
    assert not rls_trusted(0.99e8, 1.01e4, P0, 0.1)


def test_recovers_a_known_environment_from_noisy_data():
    """k_e = 15000 N/m, x_e = 10 mm, the tool moving +-0.2 mm around 10.3 mm, 0.1 N of
    noise (seeded), 2000 samples: the estimate's standard deviations are about 16 N/m and
    1 um (the k_x random walk keeps x_e tracking), so 1 % and 5 um are 9 and 4 of them."""
    rng = np.random.default_rng(7)
    n = 2000
    t = np.arange(n) * 1e-3
    x = 0.0103 + 2e-4 * np.sin(2 * np.pi * 3.0 * t)
    f = 15000.0 * (x - 0.010) + 0.1 * rng.standard_normal(n)
    th = (2e4, 260.0, *P0)
    for xi, fi in zip(x, f, strict=True):
        th = rls_step(*th, float(xi), float(fi), **_kw())
    np.testing.assert_allclose(th[0], 15000.0, rtol=0.01)
    np.testing.assert_allclose(th[1] / th[0], 0.010, atol=5e-6)
    assert rls_trusted(th[2], th[4], P0, RlsConfig().trust_std_ratio)


def test_symbolic_step_is_the_float_step():
    from pydrake.symbolic import Variable

    xs, fs = Variable("x"), Variable("f")
    sym = rls_step(2e4, 260.0, *P0, xs, fs, **_kw())
    env = {xs: 0.0105, fs: 7.5}
    num = rls_step(2e4, 260.0, *P0, 0.0105, 7.5, **_kw())
    np.testing.assert_allclose([e.Evaluate(env) for e in sym], num, rtol=1e-12)


@pytest.mark.parametrize("field, value, match", [
    ("forgetting", 0.5, r"rls.forgetting must be in \[0.9, 1.0\]"),
    ("excitation_min", 0.01, r"rls.excitation_min must be above"),
    ("reset_error", 0.02, r"rls.reset_error must be 0 \(off\) or > rls.dead_zone"),
    ("trust_std_ratio", 0.0, r"rls.trust_std_ratio must be in \(0.0, 1.0\]"),
])
def test_bad_rls_settings_name_the_field(field, value, match):
    cfg = RlsConfig(**{field: value})
    with pytest.raises(ValueError, match=match):
        cfg.validate(period=1e-3)
