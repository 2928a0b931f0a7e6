"""Calibration from synthetic logs with known values: recovered within 2 % without noise,
and with noise the 95 % interval covers the truth (and does so about 95 % of the time)."""

import numpy as np
import pytest

from drake_grind.io.logs import LogError, RecordedLog
from drake_grind.models.gravity import (
    ToolGravityModel,
    identification_poses_abc,
    kuka_abc_to_rotation,
)
from drake_grind.models.removal import mean_sliding_speed
from drake_grind.models.removal_map import DEFAULT_SPIN_RPS
from drake_grind.replay.calibration import (
    fit_contact,
    fit_preston,
    identify_tool_from_log,
    read_tool_yaml,
    tool_yaml,
)

K_E, X_E = 15000.0, 0.010


def _contact(seed=None, sigma=0.0, n=400):
    x = np.linspace(0.0095, 0.0115, n)  # an impact and a step: depths from 0 to 1.5 mm
    f = K_E * np.maximum(x - X_E, 0.0)
    if seed is not None:
        f = f + np.random.default_rng(seed).normal(0.0, sigma, n)
    return x, f


def test_contact_fit_recovers_stiffness_and_position():
    fit = fit_contact(*_contact())
    np.testing.assert_allclose(fit["k_e"].value, K_E, rtol=1e-9)
    np.testing.assert_allclose(fit["x_e"].value, X_E, rtol=1e-9)
    noisy = fit_contact(*_contact(seed=3, sigma=0.2))
    assert abs(noisy["k_e"].value / K_E - 1) < 0.02
    assert noisy["k_e"].covers(K_E) and noisy["x_e"].covers(X_E)
    assert noisy["k_e"].high - noisy["k_e"].low < 0.05 * K_E


def test_contact_interval_has_its_coverage():
    hits = [fit_contact(*_contact(seed=s, sigma=0.2, n=200)) for s in range(300)]
    cover_k = np.mean([h["k_e"].covers(K_E) for h in hits])
    cover_x = np.mean([h["x_e"].covers(X_E) for h in hits])
    assert 0.92 <= cover_k <= 0.98 and 0.92 <= cover_x <= 0.98, (cover_k, cover_x)


def test_contact_fit_refuses_a_log_without_depth_variation():
    with pytest.raises(ValueError, match=r"span 0 um"):
        fit_contact(np.full(50, 0.0105), np.full(50, 7.5))
    with pytest.raises(ValueError, match=r"0 samples above 0.5 N"):
        fit_contact(np.zeros(50), np.zeros(50))


TOOL = ToolGravityModel(weight=34.335, com_S=(0.0238, 0.0, 0.0868),
                        force_bias_S=(0.8, -0.5, 1.2), torque_bias_S=(0.02, -0.01, 0.03))


def _static_log(seed=None, hold=60, move=15):
    """The 12 identification poses held ``hold`` samples each, ``move`` samples between."""
    rng = np.random.default_rng(seed)
    poses = identification_poses_abc()
    abc = []
    for i, p in enumerate(poses):
        abc += [p] * hold
        if i + 1 < len(poses):
            abc += list(np.linspace(p, poses[i + 1], move + 2)[1:-1])
    abc = np.array(abc)
    R = np.array([kuka_abc_to_rotation(*a) for a in abc])
    W = np.array([TOOL.gravity_wrench_S(r) for r in R]) + np.r_[TOOL.force_bias_S,
                                                             TOOL.torque_bias_S]
    if seed is not None:
        W = W + rng.normal(0.0, [0.05] * 3 + [0.002] * 3, W.shape)
    t = np.arange(len(abc)) * 1e-3
    return RecordedLog(source="static", t=t, wrench=W, tcp_xyz=np.zeros((len(t), 3)), tcp_R=R)


def test_tool_from_static_poses_in_a_log(tmp_path):
    ident, est = identify_tool_from_log(_static_log())
    assert ident.n_poses == 12
    np.testing.assert_allclose(ident.model.weight, TOOL.weight, rtol=1e-9)
    np.testing.assert_allclose(ident.model.com_S, TOOL.com_S, rtol=0, atol=1e-9)
    ident, est = identify_tool_from_log(_static_log(seed=1))
    assert abs(ident.model.weight / TOOL.weight - 1) < 0.02
    assert np.linalg.norm(np.subtract(ident.model.com_S, TOOL.com_S)) < 0.02 * 0.0868
    assert est["weight"].covers(TOOL.weight)
    for k, a in enumerate("xyz"):
        assert est[f"com_{a}"].covers(TOOL.com_S[k]), a
    (tmp_path / "tool.yaml").write_text(tool_yaml(ident, est))
    assert f"weight_N: {ident.model.weight!r}" in (tmp_path / "tool.yaml").read_text()
    back = read_tool_yaml(tmp_path / "tool.yaml")
    assert back == ident.model
    with pytest.raises(LogError, match=r"0 static pose\(s\)"):
        identify_tool_from_log(_static_log(hold=5))


F, T, AREA, VF = 16.0, 40.0, 0.006, 0.09
K_P = 3.4e-12


def test_tool_intervals_have_their_coverage():
    truth = {"weight": TOOL.weight, **{f"com_{a}": TOOL.com_S[k] for k, a in enumerate("xyz")}}
    hits = {k: [] for k in truth}
    for seed in range(100):
        _, est = identify_tool_from_log(_static_log(seed=seed))
        for k in truth:
            hits[k].append(est[k].covers(truth[k]))
    cover = {k: float(np.mean(v)) for k, v in hits.items()}
    assert all(0.9 <= c <= 0.99 for c in cover.values()), cover


def _removal(seed=None, sigma=0.0, n=2000):
    v = mean_sliding_speed(0.0225, 0.0375, DEFAULT_SPIN_RPS) + VF
    depth = K_P * F * v * T / AREA  # the volume's mean depth, closed form
    rng = np.random.default_rng(seed)
    before = 50e-6 * np.abs(np.sin(np.linspace(0, 60, n)))  # milling marks
    after = before - depth
    force = np.full(500, F)
    if seed is not None:
        after = after + rng.normal(0.0, sigma, n)
        force = force + rng.normal(0.0, 0.3, 500)
    return before, after, force


def test_preston_from_a_measured_removal():
    b, a, f = _removal()
    fit = fit_preston(b, a, force=f, duration=T, area=AREA, feed_speed=VF)
    np.testing.assert_allclose(fit["k_p"].value, K_P, rtol=1e-9)
    b, a, f = _removal(seed=0, sigma=1e-6)  # 1 um profilometer noise on ~9 um of removal
    fit = fit_preston(b, a, force=f, duration=T, area=AREA, feed_speed=VF)
    assert abs(fit["k_p"].value / K_P - 1) < 0.02 and fit["k_p"].covers(K_P)
    cover = np.mean([fit_preston(*_removal(seed=s, sigma=1e-6, n=300)[:2],
                                 force=_removal(seed=s, sigma=1e-6, n=300)[2], duration=T,
                                 area=AREA, feed_speed=VF)["k_p"].covers(K_P)
                     for s in range(300)])
    assert 0.92 <= cover <= 0.98, cover
    with pytest.raises(ValueError, match=r"no removal measured"):
        fit_preston(a, b, force=F, duration=T, area=AREA, feed_speed=VF)
