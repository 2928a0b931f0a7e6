"""The estimator's plain-float path (the 1 kHz controller's) against its scalar-generic twin."""
import numpy as np
import pytest

from drake_grind.models.adaptive import estimator_step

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
