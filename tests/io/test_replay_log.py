"""A recorded run through the compensator, the supervisor and the controller: a simulated
run written as a ROS 2 bag (or a CSV) replays to the simulation's estimates and metrics;
the compensator path recovers a known contact force; faults in a log are detected."""

import math

import numpy as np
import pytest

from drake_grind.io.logs import LogError, RecordedLog, read_log, write_bag
from drake_grind.line.simulation import simulate_line
from drake_grind.models.gravity import ToolGravityModel, kuka_abc_to_rotation
from drake_grind.replay.replay_log import replay_log
from drake_grind.scenarios import load_scenario

#: Metrics that measure the computer, not the run.
WALL = {"wall_time_s", "real_time_factor"}


@pytest.fixture(scope="module")
def line_run():
    scenario = load_scenario("position-step", [
        "duration=1.0", "environment.x_e_steps=[{time: 0.5, value: 0.009}]"])
    return scenario, simulate_line(scenario)


def _assert_same_run(sim, rep):
    for name in ("k_e_hat", "x_e_hat", "command", "reference", "force_measured", "status"):
        a, b = getattr(sim, name), getattr(rep, name)
        assert a.shape == b.shape, name
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-12, err_msg=name)
    for key, v in sim.metrics.items():
        if key in WALL:
            continue
        w = rep.metrics[key]
        if isinstance(v, float) and v is not None and w is not None:
            np.testing.assert_allclose(w, v, rtol=1e-9, atol=1e-12, err_msg=key)
        else:
            assert w == v, key


def test_bag_round_trip_gives_the_simulations_estimates_and_metrics(line_run, tmp_path):
    scenario, sim = line_run
    wrench = np.zeros((sim.t.size, 6))
    wrench[:, 2] = -sim.force  # the wrench the tool exerts on the sensor: -f along +z
    tcp = np.column_stack([np.zeros_like(sim.t), np.zeros_like(sim.t), sim.position])
    write_bag(tmp_path / "run", sim.t, wrench=wrench, tcp_xyz=tcp)
    log = read_log(tmp_path / "run")
    np.testing.assert_allclose(log.t, sim.t, rtol=0, atol=1e-9)
    rep = replay_log(log, scenario)
    _assert_same_run(sim, rep)
    assert sim.metrics["settling_time_step_s"] > 0.05  # the step is in the run
    assert rep.metrics["replay_samples"] == sim.t.size


def test_csv_round_trip_through_a_column_map_in_mm_and_ms(line_run, tmp_path):
    scenario, sim = line_run
    rows = "\n".join(f"{float(1e3 * t)!r},{float(f)!r},{float(1e3 * x)!r}" for t, f, x in
                     zip(sim.t, sim.force, sim.position, strict=True))
    (tmp_path / "cell.csv").write_text("# exported by the cell\ntime_ms,Fn,x_mm\n" + rows + "\n")
    (tmp_path / "map.yaml").write_text(
        "time: time_ms\nforce: Fn\nposition: x_mm\nunits: {time: ms, length: mm}\n")
    rep = replay_log(read_log(tmp_path / "cell.csv", tmp_path / "map.yaml"), scenario)
    # mm and ms back to SI rounds the last bit: the estimates agree to 1e-9, not exactly
    _assert_same_run(sim, rep)


def test_raw_wrench_through_the_compensator_gives_the_contact_force():
    """A raw reading = the tool's weight + bias + a known contact force over changing
    orientations: the replay's force is the contact force (EQUATIONS.md 4.1)."""
    tool = ToolGravityModel(weight=34.3, com_S=(0.02, -0.01, 0.09),
                            force_bias_S=(0.8, -0.5, 1.2), torque_bias_S=(0.02, -0.01, 0.03))
    scenario = load_scenario("arm-position-step", ["duration=0.3", "safety.enabled=false",
                                                   "approach.mode=controller"])
    t = np.arange(300) * 1e-3
    abc = np.column_stack([0.3 * np.sin(4 * t), math.pi - 0.2 * t, 0.1 * np.cos(3 * t)])
    f_n = 5.0 + 2.0 * np.sin(20 * t)
    wrench = np.array([tool.gravity_wrench_from_abc(*a) for a in abc])
    wrench += np.r_[tool.force_bias_S, tool.torque_bias_S]
    wrench[:, 2] -= f_n
    R = np.array([kuka_abc_to_rotation(*a) for a in abc])
    log = RecordedLog(source="synthetic", t=t, wrench=wrench, tcp_xyz=np.zeros((t.size, 3)),
                      tcp_R=R)
    rep = replay_log(log, scenario, tool=tool)
    np.testing.assert_allclose(rep.force, f_n, rtol=0, atol=1e-9)
    with pytest.raises(LogError, match=r"needs the tool's weight .* --tool"):
        replay_log(log, scenario)


def test_a_spike_and_an_overload_in_a_log_are_detected(line_run):
    scenario, sim = line_run
    x = sim.position
    f = sim.force.copy()
    k = int(np.searchsorted(sim.t, 0.4))
    f[k] += 8.0  # one sample 8 N off: the supervisor rejects it (a jump above 3 N)
    strict = load_scenario("position-step", ["duration=1.0", "safety.spike_step=3"])
    rep = replay_log(RecordedLog(source="spike", t=sim.t, force=f, position=x), strict)
    messages = [e["message"] for e in rep.metrics["safety_event_log"]]
    assert any("spike rejected" in m for m in messages), messages
    assert rep.metrics["status"] == "completed"
    f2 = sim.force.copy()
    f2[k:] = 30.0  # above the 22 N limit
    rep2 = replay_log(RecordedLog(source="overload", t=sim.t, force=f2, position=x), scenario)
    assert rep2.metrics["status"].startswith("stopped: force limit"), rep2.metrics["status"]
    limit = [e for e in rep2.metrics["safety_event_log"] if "force limit" in e["message"]]
    np.testing.assert_allclose(limit[0]["t_s"], sim.t[k], atol=1.5e-3)  # the sample it read


def test_an_arm_run_replays_through_the_compensator_to_the_same_estimates():
    """A cell run (raw 6-axis wrench with 0.05 N noise, the sensor's A/B/C, the tool-axis
    position) replayed with the cell's tool model: the compensated force, the estimates,
    the commands and the supervisor's status are the run's, sample for sample. (Without
    the IMU in the log the compensation is static: ``compensation.inertia=false``.)"""
    from drake_grind.cell.simulation import simulate_cell
    from drake_grind.io.job_program import tool_data
    from drake_grind.models.gravity import STANDARD_GRAVITY

    scenario = load_scenario("arm-position-step", [
        "duration=0.6", "surface.x_e=0.003", "compensation.mode=model",
        "compensation.inertia=false", "sensor.force_noise_std_N=0.05"])
    sim = simulate_cell(scenario)
    td = tool_data()
    tool = ToolGravityModel(weight=td.mass * STANDARD_GRAVITY, com_S=tuple(td.com_S),
                            force_bias_S=tuple(scenario.sensor.force_bias_N),
                            torque_bias_S=tuple(scenario.sensor.torque_bias_Nm))
    R = np.array([kuka_abc_to_rotation(*a) for a in sim.sensor_abc])
    log = RecordedLog(source="cell", t=sim.t, wrench=sim.wrench_raw, position=sim.position,
                      tcp_R=R)
    rep = replay_log(log, scenario, tool=tool)
    for name in ("force_measured", "k_e_hat", "x_e_hat", "command", "status"):
        np.testing.assert_allclose(getattr(rep, name), getattr(sim, name), rtol=1e-9,
                                   atol=1e-12, err_msg=name)
    assert np.std(sim.force_measured) > 0.01  # the noise is in the replayed reading


def test_joint_positions_give_the_tcp_by_the_arms_kinematics(tmp_path):
    """At the home joints (a JointState topic) the TCP is HOME_TCP_POSITION_B with the tool
    axis down, and a TCP at rest is at 0 along the tool axis."""
    from drake_grind.cell.robot_models import HOME_TCP_POSITION_B, home_joint_positions
    from drake_grind.replay.replay_log import log_signals

    q = home_joint_positions()
    t = np.arange(3) * 1e-3
    w = np.zeros((3, 6))
    write_bag(tmp_path / "j", t, wrench=w, joints=np.array([q, q, q]))
    log = read_log(tmp_path / "j")
    assert log.tcp_xyz is None and log.joints.shape == (3, 6)
    sig = log_signals(log, load_scenario("arm-position-step"))
    np.testing.assert_allclose(log.tcp_xyz[0], HOME_TCP_POSITION_B, rtol=0, atol=1e-9)
    np.testing.assert_allclose(log.tcp_R[0][:, 2], [0.0, 0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(kuka_abc_to_rotation(*sig["sensor_abc"][0]), log.tcp_R[0],
                               atol=1e-12)  # the sensor's A, B, C are the TCP's
    np.testing.assert_allclose(sig["position"], 0.0, atol=1e-12)


@pytest.mark.parametrize("kind", ["fixed", "rls", "variable-impedance", "pi-force"])
def test_every_force_law_replays_to_its_own_run(kind):
    scenario = load_scenario("stiffness-step", [
        "duration=0.8", "environment.k_e_steps=[{time: 0.4, value: 10000}]",
        f"controller.kind={kind}"] + (["controller.adaptation.enabled=false"]
                                      if kind == "fixed" else []))
    sim = simulate_line(scenario)
    rep = replay_log(RecordedLog(source=kind, t=sim.t, force=sim.force, position=sim.position),
                     scenario)
    _assert_same_run(sim, rep)
