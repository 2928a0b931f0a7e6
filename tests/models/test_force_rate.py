"""The rise rate's closed forms: the least-squares slope weights and the noise threshold."""

import math

import numpy as np
import pytest

from drake_grind.models.force_rate import rate_threshold, rate_weights

T = 1e-3


@pytest.mark.parametrize("n", [2, 5, 10])
def test_the_weights_give_the_slope_of_a_line(n):
    w = rate_weights(n, T)
    f = [3.0 + 250.0 * T * i for i in range(n)]  # 250 N/s from 3 N
    np.testing.assert_allclose(sum(wi * fi for wi, fi in zip(w, f, strict=True)), 250.0, rtol=1e-9)
    np.testing.assert_allclose(sum(w), 0.0, atol=1e-9)  # a constant has no slope


def test_the_threshold_is_the_floor_or_k_times_the_slope_noise():
    # sigma_r = sigma sqrt(12 / (n (n^2 - 1))) / T: n = 10, sigma = 0.5 N -> 55.05 N/s
    sigma_r = 0.5 * math.sqrt(12.0 / 990.0) / T
    np.testing.assert_allclose(rate_threshold(100.0, 5.0, 0.5, 10, T), 5.0 * sigma_r,
                               rtol=1e-12)
    assert rate_threshold(100.0, 5.0, 0.0, 10, T) == 100.0  # an ideal sensor: the floor
    assert rate_threshold(300.0, 5.0, 0.5, 10, T) == 300.0
