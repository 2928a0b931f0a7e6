"""The three commands end to end: export, a bag from outside replayed and calibrated
through the CLI, bad input as exit status 2 with one line."""

import json

import numpy as np
import pytest
import yaml

from drake_grind.cli import main
from drake_grind.io.logs import write_bag
from drake_grind.line.simulation import simulate_line
from drake_grind.results import load_result
from drake_grind.scenarios import load_scenario

SETS = ["duration=0.6", "environment.x_e_steps=[{time: 0.3, value: 0.0095}]"]


def _record(tmp_path_factory, sets):
    """A simulated 1-D run 'recorded' as a bag by a cell: noise on the force, seeded."""
    scenario = load_scenario("position-step", sets)
    sim = simulate_line(scenario)
    rng = np.random.default_rng(11)
    w = np.zeros((sim.t.size, 6))
    w[:, 2] = -(sim.force + rng.normal(0.0, 0.02, sim.t.size) * (sim.force > 0))
    bag = tmp_path_factory.mktemp("bags") / "run"
    write_bag(bag, sim.t, wrench=w, tcp_xyz=np.column_stack([0 * sim.t, 0 * sim.t,
                                                             sim.position]))
    return sim, bag


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    return _record(tmp_path_factory, SETS)


@pytest.fixture(scope="module")
def contact_run(tmp_path_factory):
    """The approach, the impact and the settling on one surface (the step comes at 2.5 s)."""
    return _record(tmp_path_factory, ["duration=0.6"])


def test_export_command_writes_the_program(tmp_path, capsys):
    assert main(["export", "blade-patch", "--format", "krl", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "blade_patch.src").is_file() and (tmp_path / "blade_patch.dat").is_file()
    assert "146 points" in capsys.readouterr().out  # stand-off, slow start, 143 taught, retract
    assert main(["export", "blade-patch", "--format", "krl", "--blend-mm", "99",
                 "--out", str(tmp_path)]) == 2


def test_replay_log_command_writes_a_run_folder(recorded, tmp_path, capsys):
    sim, bag = recorded
    out = tmp_path / "replay"
    args = ["replay-log", str(bag), "--scenario", "position-step", "--out", str(out),
            "--no-plots"] + [a for s in SETS for a in ("--set", s)]
    assert main(args) == 0
    r = load_result(out)
    assert r.metrics["status"] == "completed" and r.metrics["replay_samples"] == sim.t.size
    assert r.k_e_hat.size == sim.t.size
    # the 0.02 N noise moves the settling and the estimates only a little
    np.testing.assert_allclose(r.metrics["x_e_hat_final_m"], sim.metrics["x_e_hat_final_m"],
                               rtol=0, atol=2e-6)
    assert main(args) == 2  # the folder holds a run now: refused without --overwrite
    assert "already holds a run" in capsys.readouterr().err
    assert not list(tmp_path.glob(".replay.*"))  # no temporary folder left behind


def test_calibrate_command_writes_a_calibrated_scenario(contact_run, tmp_path):
    sim, bag = contact_run
    out = tmp_path / "cal"
    assert main(["calibrate", str(bag), "--scenario", "position-step", "--out", str(out),
                 "--set", "duration=0.6"]) == 0
    report = json.loads((out / "calibration.json").read_text())
    k = report["k_e_N_per_m"]
    assert k["low"] <= 15000.0 <= k["high"] and abs(k["value"] / 15000 - 1) < 0.02
    x = report["x_e_m"]
    assert x["low"] <= 0.010 <= x["high"]
    cal = yaml.safe_load((out / "scenario.yaml").read_text())
    np.testing.assert_allclose(cal["environment"]["k_e"], k["value"], rtol=1e-12)
    assert load_scenario(str(out / "scenario.yaml")).environment.k_e == cal["environment"]["k_e"]


def test_bad_logs_exit_2_with_one_line(tmp_path, capsys):
    (tmp_path / "x.csv").write_text("t_s,position_m\n0,0\n0.001,0\n")
    assert main(["replay-log", str(tmp_path / "x.csv"), "--scenario", "position-step",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing the force" in err[0]
    assert main(["calibrate", str(tmp_path / "x.csv"), "--scenario", "position-step",
                 "--before", "a.npz", "--out", str(tmp_path / "c")]) == 2
    assert "needs --before, --after, --duration and --area-mm2" in capsys.readouterr().err


def test_calibrate_a_static_pose_bag_writes_the_tool(tmp_path):
    """A bag of the 12 identification poses (raw wrench, PoseStamped): tool.yaml within 2 %,
    then the same bag replays with --tool."""
    from pydrake.math import RotationMatrix

    from drake_grind.models.gravity import (
        ToolGravityModel,
        identification_poses_abc,
        kuka_abc_to_rotation,
    )
    from drake_grind.replay.calibration import read_tool_yaml

    tool = ToolGravityModel(weight=34.335, com_S=(0.0238, 0.0, 0.0868),
                            force_bias_S=(0.8, -0.5, 1.2), torque_bias_S=(0.02, -0.01, 0.03))
    abc = np.repeat(identification_poses_abc(), 40, axis=0)
    R = [kuka_abc_to_rotation(*a) for a in abc]
    rng = np.random.default_rng(4)
    W = np.array([tool.gravity_wrench_S(r) for r in R]) + np.r_[tool.force_bias_S,
                                                             tool.torque_bias_S]
    W += rng.normal(0.0, [0.05] * 3 + [0.002] * 3, W.shape)
    quat = np.array([RotationMatrix(r).ToQuaternion().wxyz() for r in R])
    t = np.arange(len(abc)) * 1e-3
    write_bag(tmp_path / "static", t, wrench=W, tcp_xyz=np.zeros((t.size, 3)), tcp_quat=quat)
    out = tmp_path / "cal"
    assert main(["calibrate", str(tmp_path / "static"), "--scenario", "arm-position-step",
                 "--out", str(out)]) == 0
    got = read_tool_yaml(out / "tool.yaml")
    assert abs(got.weight / tool.weight - 1) < 0.02
    np.testing.assert_allclose(got.com_S, tool.com_S, rtol=0, atol=0.02 * 0.0868)
    report = json.loads((out / "calibration.json").read_text())
    assert report["tool_weight"]["low"] <= tool.weight <= report["tool_weight"]["high"]
    assert "not fitted" in report["contact"]  # no contact in a static log: nothing to fit
    rep = tmp_path / "rep"
    # a log with no grinding contact in it is, for the program, an incomplete run:
    # exit 1, its folder <out>.incomplete
    assert main(["replay-log", str(tmp_path / "static"), "--scenario", "arm-position-step",
                 "--tool", str(out / "tool.yaml"), "--out", str(rep), "--no-plots"]) == 1
    r = load_result(tmp_path / "rep.incomplete")
    assert r.metrics["status"].startswith("incomplete: ")
    # compensated with the identified tool, 34 N of weight over 12 poses reads as nothing
    assert np.max(np.abs(r.force)) < 0.3


def test_calibrate_preston_from_height_maps_writes_removal_k_p(tmp_path):
    """Heights before and after (npz, z_mm) and a log at 16 N: removal.k_p of the job's
    scenario is the closed form d A / (F (<v> + v_f) T); a log at one depth fits no
    stiffness, and says so."""
    from drake_grind.models.removal import mean_sliding_speed
    from drake_grind.models.removal_map import DEFAULT_SPIN_RPS

    n = 500
    t = np.arange(n) * 1e-3
    rows = np.column_stack([t, np.full(n, 16.0), np.full(n, 0.0011)])
    (tmp_path / "run.csv").write_text("t_s,force_N,position_m\n" + "\n".join(
        ",".join(repr(float(v)) for v in r) for r in rows) + "\n")
    before = 0.05 * np.abs(np.sin(np.linspace(0, 40, 2000))).reshape(40, 50)  # mm
    depth_mm = 0.008
    np.savez(tmp_path / "h0.npz", z_mm=before)
    np.savez(tmp_path / "h1.npz", z_mm=before - depth_mm)
    out = tmp_path / "cal"
    assert main(["calibrate", str(tmp_path / "run.csv"), "--scenario", "blade-patch",
                 "--before", str(tmp_path / "h0.npz"), "--after", str(tmp_path / "h1.npz"),
                 "--duration", "40", "--area-mm2", "6000", "--out", str(out)]) == 0
    v = mean_sliding_speed(0.0225, 0.0375, DEFAULT_SPIN_RPS) + 0.09  # blade-patch's feed
    k_p = 1e-3 * depth_mm * 6e-3 / (16.0 * v * 40.0)
    cal = yaml.safe_load((out / "scenario.yaml").read_text())
    np.testing.assert_allclose(cal["removal"]["k_p"], k_p, rtol=1e-9)
    report = json.loads((out / "calibration.json").read_text())
    assert "not fitted" in report["contact"] and "span 0 um" in report["contact"]
