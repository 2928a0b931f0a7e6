"""GravityCompensator (a Diagram of C++ primitives and a SymbolicVectorSystem) against its
plain-Python reference GravityCompensatorPython and against closed forms."""

import math

import numpy as np
import pytest

from drake_grind.models.gravity import STANDARD_GRAVITY, ToolGravityModel
from drake_grind.systems.gravity_compensator import (
    GravityCompensator,
    GravityCompensatorPython,
)

G = 3.5 * 9.81  # the paper's 3.5 kg tool, N
COM = (0.012, -0.008, 0.085)  # m
MODEL = ToolGravityModel(weight=G, com_S=COM, force_bias_S=(0.8, -0.5, 1.2),
                         torque_bias_S=(0.03, -0.02, 0.01))
OUTPUTS = ("wrench_compensated", "normal_force", "sensor_zero")


def _set(system, ctx, w, abc, accel=None):
    system.get_wrench_measured_input_port().FixValue(ctx, w)
    system.get_sensor_abc_input_port().FixValue(ctx, abc)
    if accel is not None:
        system.get_tool_acceleration_S_input_port().FixValue(ctx, accel)


def _eval(system, ctx):
    return {name: system.GetOutputPort(name).Eval(ctx).copy() for name in OUTPUTS}


@pytest.mark.parametrize("model, inertia", [(MODEL, False), (MODEL, True), (None, False)],
                         ids=["static", "inertia", "no_model"])
def test_cpp_compensator_equals_the_python_law_on_every_output(model, inertia):
    cpp, ref = GravityCompensator(model, inertia=inertia), \
        GravityCompensatorPython(model, inertia=inertia)
    cc, rc = cpp.CreateDefaultContext(), ref.CreateDefaultContext()
    rng = np.random.default_rng(5)
    zeros_seen = 0
    for k in range(3000):
        w = rng.normal(size=6) * [40, 40, 40, 2, 2, 2]
        if k % 50 == 7:
            w = np.zeros(6)  # a zeroed data stream (sensor_zero with a tool)
        elif k % 50 == 9:
            w[2] = np.nan  # the sensor's NaN passes through
        abc = rng.uniform(-math.pi, math.pi, 3)
        accel = rng.normal(size=3) * 3.0 if inertia else None
        _set(cpp, cc, w, abc, accel)
        _set(ref, rc, w, abc, accel)
        got, want = _eval(cpp, cc), _eval(ref, rc)
        for name in OUTPUTS:
            np.testing.assert_allclose(got[name], want[name], rtol=0, atol=1e-12,
                                       err_msg=f"{name} at sample {k}")
        zeros_seen += int(want["sensor_zero"][0])
    assert zeros_seen == (60 if model is not None else 0)


def test_tool_down_reading_of_the_weight_and_bias_compensates_to_zero():
    """abc = 0: g_S = [0, 0, -1], the weight [0, 0, -G] with moment c x F_G."""
    cpp = GravityCompensator(MODEL)
    ctx = cpp.CreateDefaultContext()
    cx, cy, _ = COM
    reading = np.array([0.8, -0.5, 1.2 - G, -G * cy + 0.03, G * cx - 0.02, 0.01])
    _set(cpp, ctx, reading, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(cpp.get_wrench_compensated_output_port().Eval(ctx), np.zeros(6),
                               rtol=0, atol=1e-12)
    _set(cpp, ctx, reading - [0, 0, 12.5, 0, 0, 0], [0.7, 0.0, 0.0])  # A does not matter
    np.testing.assert_allclose(cpp.get_normal_force_output_port().Eval(ctx), [12.5],
                               rtol=0, atol=1e-12)
    assert cpp.get_sensor_zero_output_port().Eval(ctx)[0] == 0.0


def test_inertia_removes_m_a():
    """abc = 0 (g_S = [0, 0, -1]: +z of S is up), accelerating up at a: the sensor
    feels m (g + a) along -z."""
    cpp = GravityCompensator(ToolGravityModel(weight=G, com_S=(0.0, 0.0, 0.1)), inertia=True)
    ctx = cpp.CreateDefaultContext()
    a = 2.0  # m/s^2 upwards: a_S = [0, 0, a]
    m = G / STANDARD_GRAVITY
    _set(cpp, ctx, [0.0, 0.0, -(G + m * a), 0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, a])
    np.testing.assert_allclose(cpp.get_wrench_compensated_output_port().Eval(ctx), np.zeros(6),
                               rtol=0, atol=1e-12)


def test_sensor_zero_only_for_an_exact_zero_with_a_tool():
    cpp = GravityCompensator(MODEL)
    ctx = cpp.CreateDefaultContext()
    _set(cpp, ctx, np.zeros(6), [0.1, 0.2, 0.3])
    assert cpp.get_sensor_zero_output_port().Eval(ctx)[0] == 1.0
    _set(cpp, ctx, [0.0, 0.0, 0.0, 0.0, 0.0, 1e-300], [0.1, 0.2, 0.3])
    assert cpp.get_sensor_zero_output_port().Eval(ctx)[0] == 0.0
    _set(cpp, ctx, [np.nan] * 6, [0.1, 0.2, 0.3])
    assert cpp.get_sensor_zero_output_port().Eval(ctx)[0] == 0.0
    none = GravityCompensator(None)
    nctx = none.CreateDefaultContext()
    _set(none, nctx, np.zeros(6), [0.1, 0.2, 0.3])
    assert none.get_sensor_zero_output_port().Eval(nctx)[0] == 0.0


def test_a_nan_angle_gives_nan_outputs():
    """The C++ law passes a robot's NaN angle on (the Python reference raises)."""
    cpp = GravityCompensator(MODEL)
    ctx = cpp.CreateDefaultContext()
    _set(cpp, ctx, np.ones(6), [0.0, np.nan, 0.0])
    assert np.isnan(cpp.get_normal_force_output_port().Eval(ctx)[0])
