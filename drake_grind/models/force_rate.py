"""The rise rate of a sampled force: the least-squares slope of a window of samples and
the smallest rate that stands out of the sensor's noise (the safety supervisor's rate
check, :class:`~drake_grind.systems.safety_supervisor.SafetySupervisor`)."""

from __future__ import annotations

import math

__all__ = ["rate_weights", "rate_threshold"]


def rate_weights(n: int, period: float) -> list[float]:
    """Weights ``w`` of the least-squares slope of ``n`` samples ``period`` apart:
    ``r = sum_i w_i f_i``, N/s, with ``w_i = (i - (n - 1) / 2) / (S_xx T)`` and
    ``S_xx = n (n^2 - 1) / 12``."""
    sxx = n * (n * n - 1) / 12.0
    return [(i - (n - 1) / 2.0) / (sxx * period) for i in range(n)]


def rate_threshold(floor: float, noise_sigmas: float, sigma: float, n: int,
                   period: float) -> float:
    """``r_min``, N/s: the smallest rise rate acted on, ``max(floor, noise_sigmas
    sigma_r)``, with ``sigma_r = sigma sqrt(12 / (n (n^2 - 1))) / T`` the standard
    deviation of an ``n``-sample least-squares slope of white noise ``sigma`` (N)."""
    return max(floor, noise_sigmas * sigma * math.sqrt(12.0 / (n * (n * n - 1))) / period)
