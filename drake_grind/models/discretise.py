"""Exact discretisations shared by the Drake systems and the plain-Python reference."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["second_order_zoh"]


def second_order_zoh(bandwidth_hz: float, damping_ratio: float, period: float):
    """Exact zero-order-hold discretisation of ``x'' = w^2 (u - x) - 2 zeta w x'``.

    Parameters
    ----------
    bandwidth_hz : float
        Natural frequency ``w / (2 pi)``, Hz.
    damping_ratio : float
        Damping ratio ``zeta``.
    period : float
        Sample time, s.

    Returns
    -------
    Ad : ndarray, shape (2, 2)
        State transition of ``[x, x']``.
    Bd : ndarray, shape (2,)
        Input column for the held command ``u`` (m).
    """
    w = 2.0 * math.pi * bandwidth_hz
    A = np.array([[0.0, 1.0], [-w * w, -2.0 * damping_ratio * w]])
    B = np.array([[0.0], [w * w]])
    M = np.zeros((3, 3))
    M[:2, :2] = A
    M[:2, 2:] = B
    import scipy.linalg  # only the 1-D second-order robot needs it (140 ms to import)

    E = scipy.linalg.expm(M * period)
    return E[:2, :2], E[:2, 2]
