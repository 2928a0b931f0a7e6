"""Tests for drake_grind.models.removal (paper Section 2.3, Eq. 4-9, Section 5 efficiency)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from drake_grind.models.contact import BowlWheel, contact_sector_area
from drake_grind.models.removal import (
    DEFAULT_MU,
    PAPER_GRINDING_TIME,
    PAPER_PATCH_AREA,
    WernerForceModel,
    calibrate_werner_k,
    contact_pressure,
    equivalent_wheel_diameter,
    grinding_efficiency,
    grinding_efficiency_cm2_per_s,
    mean_removal_rate,
    mean_sliding_speed,
    pass_removal_depth,
    preston_removal_rate,
    removal_depth_history,
    sliding_speed,
    tangential_force,
    werner_normal_force,
    wheel_surface_speed,
)

K_P = 2e-13     # m^2/N, an illustrative Preston coefficient
R1, R2 = 0.0225, 0.0375
WERNER = dict(k=3e6, c=2.0, gamma=0.8, eps=0.6)
OP = dict(feed_speed=0.02, wheel_speed=25.0, depth_of_cut=2e-5, equivalent_diameter=0.075,
          contact_width=0.015)


# --- Preston --------------------------------------------------------------------------------

def test_pressure_and_rate_hand_values():
    area = BowlWheel().face_area                           # 900 pi mm^2
    np.testing.assert_allclose(contact_pressure(16.0, area), 16.0 / (900e-6 * math.pi),
                               rtol=1e-14, atol=0)
    np.testing.assert_allclose(preston_removal_rate(1e-12, 1e4, 10.0), 1e-7, rtol=1e-14, atol=0)


@pytest.mark.parametrize("force", [4.0, 8.0, 12.0, 16.0])   # the paper's target forces
def test_flat_plate_constant_force_and_speed_closed_form(force):
    """Flat plate, full-annulus contact, constant F and V: h(t) = K_p F/A V t."""
    area = BowlWheel().face_area
    speed = 12.0
    t = np.linspace(0.0, 30.0, 301)
    h = removal_depth_history(K_P, t, force, area, speed)
    np.testing.assert_allclose(h, K_P * force / area * speed * t, rtol=1e-12, atol=1e-22)


def test_depth_history_linear_force_ramp_is_exact():
    area, speed = 1e-3, 8.0
    t = np.linspace(0.0, 5.0, 11)
    f = 2.0 + 4.0 * t                                       # N, linear ramp
    h = removal_depth_history(K_P, t, f, area, speed)
    np.testing.assert_allclose(h, K_P * speed / area * (2.0 * t + 2.0 * t**2),
                               rtol=1e-12, atol=1e-22)


def test_pass_depth_equals_rate_times_dwell():
    force, area, speed, length, feed = 16.0, 1.2e-3, 15.0, 0.05, 0.02
    depth = pass_removal_depth(K_P, force, area, speed, length, feed)
    np.testing.assert_allclose(depth, K_P * force / area * speed * (length / feed),
                               rtol=1e-14, atol=0)
    # Same as integrating the constant rate over the dwell time.
    t = np.linspace(0.0, length / feed, 5)
    np.testing.assert_allclose(removal_depth_history(K_P, t, force, area, speed)[-1], depth,
                               rtol=1e-12, atol=0)


# --- sliding speed ---------------------------------------------------------------------------

@pytest.mark.parametrize("phase, expected", [
    (0.0, 2 * math.pi * 50 * 0.03 + 0.02),
    (math.pi / 2, math.hypot(2 * math.pi * 50 * 0.03, 0.02)),
    (math.pi, 2 * math.pi * 50 * 0.03 - 0.02),
])
def test_sliding_speed_with_feed(phase, expected):
    np.testing.assert_allclose(sliding_speed(0.03, 50.0, 0.02, phase), expected,
                               rtol=1e-13, atol=0)


def test_sliding_speed_pure_spin_and_rim_speed():
    r = np.array([0.0, 0.0225, 0.0375])
    np.testing.assert_allclose(sliding_speed(r, 100.0), 2 * math.pi * 100.0 * r,
                               rtol=1e-15, atol=0)
    np.testing.assert_allclose(wheel_surface_speed(0.075, 100.0), 23.561944901923447,
                               rtol=1e-14, atol=0)


@pytest.mark.parametrize("r1, r2", [(0.0, 0.0375), (0.0225, 0.0375), (0.03, 0.0375)])
def test_mean_sliding_speed_matches_area_weighted_quadrature(r1, r2):
    n = 80.0
    edges = np.linspace(r1, r2, 4001)
    rm = 0.5 * (edges[1:] + edges[:-1])
    w = rm * np.diff(edges)                                 # dA / dtheta
    numeric = np.sum(2 * math.pi * n * rm * w) / np.sum(w)
    np.testing.assert_allclose(mean_sliding_speed(r1, r2, n), numeric, rtol=1e-7, atol=0)


def test_mean_sliding_speed_full_disc():
    np.testing.assert_allclose(mean_sliding_speed(0.0, 0.0375, 100.0),
                               2 * math.pi * 100.0 * (2.0 / 3.0) * 0.0375, rtol=1e-14, atol=0)


@pytest.mark.parametrize("angle", [0.3, 1.0, math.pi, 2 * math.pi])
def test_mean_removal_rate_closed_form(angle):
    force, n = 16.0, 100.0
    expected = (K_P * force * (8 * math.pi * n / 3) * (R2**3 - R1**3)
                / (angle * (R2**2 - R1**2) ** 2))
    np.testing.assert_allclose(mean_removal_rate(K_P, force, R1, R2, angle, n), expected,
                               rtol=1e-13, atol=0)
    # and the rate scales inversely with the patch area at fixed force
    np.testing.assert_allclose(
        mean_removal_rate(K_P, force, R1, R2, angle, n) * contact_sector_area(R1, R2, angle),
        K_P * force * mean_sliding_speed(R1, R2, n), rtol=1e-13, atol=0)


# --- grinding force ---------------------------------------------------------------------------

@pytest.mark.parametrize("mu", [0.2, DEFAULT_MU, 0.5, 1.0])
def test_tangential_over_normal_is_mu(mu):
    fn = np.array([4.0, 8.0, 12.0, 16.0])
    np.testing.assert_allclose(tangential_force(fn, mu) / fn, mu, rtol=1e-15, atol=0)


@pytest.mark.parametrize("eps", [0.0, 0.5, 0.6, 1.0])
def test_werner_force_closed_form(eps):
    p = dict(WERNER, eps=eps)
    kc = p["k"] * p["c"] ** p["gamma"]
    expected = (kc * (OP["feed_speed"] / OP["wheel_speed"]) ** (2 * eps - 1)
                * OP["depth_of_cut"] ** eps * OP["equivalent_diameter"] ** (1 - eps)
                * OP["contact_width"])
    np.testing.assert_allclose(werner_normal_force(**OP, **p), expected, rtol=1e-13, atol=0)


def test_werner_special_cases():
    kc = WERNER["k"] * WERNER["c"] ** WERNER["gamma"]
    # eps = 1/2: speed ratio drops out, F_n = K C^g sqrt(a_p D_eq) b
    np.testing.assert_allclose(
        werner_normal_force(**OP, **dict(WERNER, eps=0.5)),
        kc * math.sqrt(OP["depth_of_cut"] * OP["equivalent_diameter"]) * OP["contact_width"],
        rtol=1e-13, atol=0)
    # eps = 1: proportional to the removal rate per width v_f a_p (over v_s)
    np.testing.assert_allclose(
        werner_normal_force(**OP, **dict(WERNER, eps=1.0)),
        kc * OP["feed_speed"] / OP["wheel_speed"] * OP["depth_of_cut"] * OP["contact_width"],
        rtol=1e-13, atol=0)


@pytest.mark.parametrize("factor", [0.5, 2.0, 4.0])
def test_werner_scaling_laws(factor):
    eps = WERNER["eps"]
    f0 = werner_normal_force(**OP, **WERNER)
    for key, power in (("contact_width", 1.0), ("depth_of_cut", eps),
                       ("equivalent_diameter", 1 - eps), ("feed_speed", 2 * eps - 1),
                       ("wheel_speed", 1 - 2 * eps)):
        f1 = werner_normal_force(**dict(OP, **{key: OP[key] * factor}), **WERNER)
        np.testing.assert_allclose(f1 / f0, factor**power, rtol=1e-12, atol=0, err_msg=key)


def test_werner_vectorises_over_depth():
    ap = np.array([1e-5, 2e-5, 4e-5])
    f = werner_normal_force(**dict(OP, depth_of_cut=ap), **WERNER)
    np.testing.assert_allclose(f[1:] / f[:-1], 2.0 ** WERNER["eps"], rtol=1e-12, atol=0)


def test_calibration_round_trip_and_model_class():
    target = 16.0
    c, g, e = WERNER["c"], WERNER["gamma"], WERNER["eps"]
    k = calibrate_werner_k(target, *OP.values(), c=c, gamma=g, eps=e)
    model = WernerForceModel(k=k, c=c, gamma=g, eps=e, mu=0.3)
    np.testing.assert_allclose(model.normal_force(*OP.values()), target, rtol=1e-13, atol=0)
    np.testing.assert_allclose(model.tangential_force(*OP.values()), 0.3 * target,
                               rtol=1e-13, atol=0)


@pytest.mark.parametrize("radius, surface, expected", [
    (math.inf, "concave", 0.075),
    (0.5, "concave", 0.075 / (1 - 0.075)),
    (0.5, "convex", 0.075 / (1 + 0.075)),
])
def test_equivalent_diameter(radius, surface, expected):
    np.testing.assert_allclose(equivalent_wheel_diameter(0.075, radius, surface), expected,
                               rtol=1e-14, atol=0)


# --- efficiency (paper Section 5) --------------------------------------------------------------

def test_paper_grinding_efficiency():
    # 600 cm^2 / 672 s = 0.892857 cm^2/s; the paper reports about 0.89 cm^2/s.
    np.testing.assert_allclose(grinding_efficiency(PAPER_PATCH_AREA, PAPER_GRINDING_TIME),
                               0.06 / 672.0, rtol=1e-14, atol=0)
    eff = grinding_efficiency_cm2_per_s(PAPER_PATCH_AREA, PAPER_GRINDING_TIME)
    np.testing.assert_allclose(eff, 600.0 / 672.0, rtol=1e-14, atol=0)
    np.testing.assert_allclose(eff, 0.89, rtol=0, atol=0.005)


# --- bad inputs -------------------------------------------------------------------------------

@pytest.mark.parametrize("call, match", [
    (lambda: tangential_force(10.0, 0.0), r"mu must be in \(0.0, 1.0\]"),
    (lambda: tangential_force(10.0, 1.2), r"mu must be in \(0.0, 1.0\]"),
    (lambda: tangential_force(-1.0), r"normal_force must be >= 0 N"),
    (lambda: preston_removal_rate(0.0, 1e4, 1.0), r"k_p must be > 0 m\^2/N"),
    (lambda: preston_removal_rate(1e-12, -1.0, 1.0), r"pressure must be >= 0 Pa"),
    (lambda: contact_pressure(10.0, 0.0), r"area must be > 0 m\^2"),
    (lambda: sliding_speed(-0.01, 50.0), r"r must be >= 0 m"),
    (lambda: sliding_speed(0.01, 50.0, -0.1), r"feed_speed must be >= 0 m/s"),
    (lambda: mean_sliding_speed(0.03, 0.02, 50.0), r"r_outer must be > r_inner"),
    (lambda: mean_removal_rate(K_P, 10.0, R1, R2, 0.0, 50.0), r"angle must be in \(0, 2 pi\]"),
    (lambda: pass_removal_depth(K_P, 10.0, 1e-3, 10.0, 0.05, 0.0), r"feed_speed must be > 0"),
    (lambda: removal_depth_history(K_P, [0.0, 1.0, 1.0], 1.0, 1.0, 1.0),
     r"times must be strictly increasing"),
    (lambda: removal_depth_history(K_P, [0.0, 1.0, 2.0], [1.0, 2.0], 1.0, 1.0),
     r"force must be a scalar or have one value per sample"),
    (lambda: werner_normal_force(**OP, **dict(WERNER, eps=1.5)), r"eps must be in \[0, 1\]"),
    (lambda: werner_normal_force(**OP, **dict(WERNER, k=-1.0)), r"k must be > 0"),
    (lambda: werner_normal_force(**dict(OP, wheel_speed=0.0), **WERNER),
     r"wheel_speed must be > 0 m/s"),
    (lambda: WernerForceModel(k=1.0, c=1.0, gamma=1.0, eps=0.5, mu=0.0), r"mu must be in"),
    (lambda: equivalent_wheel_diameter(0.075, 0.03), r"workpiece_radius must be > wheel_diam"),
    (lambda: equivalent_wheel_diameter(0.075, 0.5, "flat"), r"surface must be one of"),
    (lambda: grinding_efficiency(0.06, 0.0), r"duration must be > 0 s"),
])
def test_bad_inputs_name_the_field(call, match):
    with pytest.raises(ValueError, match=match):
        call()
