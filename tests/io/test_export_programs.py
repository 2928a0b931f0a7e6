"""Each export read back by a small reader and compared with the job it came from: points
within 0.01 mm, orientations, speeds, blends and gains within 1e-9."""

import json
import math
import re

import numpy as np
import pytest
import yaml
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RotationMatrix

from drake_grind.io.export import EXPORT_FORMATS, export_job, load_job_scenario
from drake_grind.io.job_program import job_program, reference_offset
from drake_grind.models.gravity import kuka_abc_to_rotation


@pytest.fixture(scope="module")
def scenario():
    return load_job_scenario("blade-patch", ["passes=2"])


@pytest.fixture(scope="module")
def exported(scenario, tmp_path_factory):
    out = tmp_path_factory.mktemp("export")
    files = {}
    for fmt in EXPORT_FORMATS:
        program, written = export_job(scenario, fmt, out, blend_mm=1.0)
        files[fmt] = written
    return program, files


def _angle(R1, R2) -> float:
    return AngleAxis((RotationMatrix(R1).inverse() @ RotationMatrix(R2)).ToQuaternion()).angle()


def _check_poses(program, p_mm, rotations):
    p_mm = np.asarray(p_mm)
    assert p_mm.shape == (program.n_points, 3)
    np.testing.assert_allclose(p_mm, 1e3 * program.p_BT, rtol=0, atol=0.01)
    for i, R in enumerate(rotations):
        assert _angle(R, program.X_BT[i].rotation().matrix()) < 1e-9 * 1e3, i


def test_timing_is_the_path_at_feed_speed_with_stops(scenario):
    """The path points carry the simulation's timed path (job.timing.plan_timing): no
    segment faster than the feed speed, most at it (the blended, jerk-limited profile slows
    only out of rest, into the pass reversal and where a limit binds), the reversal a stop;
    the approach takes the stand-off at the approach speed."""
    p = job_program(scenario)
    v = scenario.path.feed_speed
    i_path = [i for i, k in enumerate(p.kind) if k in ("path", "stop", "end")]
    i0 = p.kind.index("contact")
    seg = np.linalg.norm(np.diff(p.p_BT[i0:i_path[-1] + 1], axis=0), axis=1)
    n_stops = p.kind.count("stop")
    assert n_stops == 1
    dt = np.diff(p.t[i0:i_path[-1] + 1])
    dt[0] -= p.dwell
    # a point is passed in the middle of its blend, which cuts the corner: between two
    # corners the time is the blended arc over v, a few % below the chord's
    assert np.all(dt >= 0.95 * seg / v)
    assert np.mean(np.isclose(dt, seg / v, rtol=1e-3)) > 0.5
    # out of rest and into the stop: slower than the feed
    stop = p.kind.index("stop") - i0
    assert dt[0] > seg[0] / v * (1 + 1e-3) and dt[stop - 1] > seg[stop - 1] / v * (1 + 1e-3)
    # the two-stage approach: 9 mm at 10 mm/s, 1 mm at 2 mm/s, the touch-down to 0.9 F_d
    # into k_nominal at 2 mm/s and below ((ln 4 + 1) f_t / (k v_f), the supervisor's law)
    ap = scenario.approach
    assert p.kind[:3] == ("approach", "standoff", "contact")
    np.testing.assert_allclose(p.t[1], 0.009 / ap.speed, rtol=1e-12)
    f_t = ap.touchdown_fraction * scenario.controller.f_d
    np.testing.assert_allclose(p.t[i0] - p.t[1], 0.001 / ap.final_speed + (math.log(4) + 1)
                               * f_t / (scenario.path.k_nominal * ap.final_speed), rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(p.p_BT[2] - p.p_BT[0]), 0.01, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(p.p_BT[2] - p.p_BT[1]), 0.001, rtol=1e-9)
    np.testing.assert_allclose(p.speed[:3], [0.0, ap.speed, ap.final_speed], rtol=0)


def test_tilt_is_the_angle_of_the_tool_axis_from_the_normal(scenario):
    from drake_grind.job.planning import plan_job

    plan = plan_job(scenario)
    p = job_program(scenario)
    xy = plan.path.xy
    n_P = np.asarray(plan.surface.normal(xy[:, 0], xy[:, 1]))
    n_W = n_P @ plan.X_WP.rotation().matrix().T
    i0 = p.kind.index("contact")
    z = p.tool_axis_B[i0:i0 + len(xy)]
    np.testing.assert_allclose(np.arccos(np.clip(-np.sum(z * n_W, axis=1), -1, 1)),
                               p.tilt[i0:i0 + len(xy)], rtol=0, atol=1e-7)
    assert p.tilt.max() > math.radians(0.4)  # the blade is curved: the wheel is tilted


def test_csv_and_json_read_back(exported):
    program, files = exported
    data = np.genfromtxt(files["csv"][0], delimiter=",", names=True, skip_header=2,
                         dtype=None, encoding="utf-8")
    p = np.column_stack([data["x_mm"], data["y_mm"], data["z_mm"]])
    R = [kuka_abc_to_rotation(*np.radians([r["A_deg"], r["B_deg"], r["C_deg"]])) for r in data]
    _check_poses(program, p, R)
    np.testing.assert_allclose(data["t_s"], program.t, rtol=1e-12)
    np.testing.assert_allclose(1e-3 * data["speed_mm_per_s"], program.speed, rtol=1e-9)
    np.testing.assert_allclose(data["f_d_N"], program.f_d, rtol=1e-12)
    np.testing.assert_allclose(np.radians(data["tilt_deg"]), program.tilt, rtol=1e-12)
    assert "frame: robot base" in files["csv"][0].read_text().splitlines()[1]
    js = json.loads(files["json"][0].read_text())
    q = [RotationMatrix(__import__("pydrake").common.eigen_geometry.Quaternion(
        [r["qw"], r["qx"], r["qy"], r["qz"]])).matrix() for r in js["points"]]
    _check_poses(program, [[r["x_mm"], r["y_mm"], r["z_mm"]] for r in js["points"]], q)
    np.testing.assert_allclose(js["tool"]["tcp_in_flange_mm"], [0, 0, 255], atol=1e-9)


def _krl(src: str, dat: str):
    frames = {m[0]: [float(v) for v in m[1:]] for m in re.findall(
        r"DECL (?:POS|FRAME) (\w+)=\{X ([-\d.e]+),Y ([-\d.e]+),Z ([-\d.e]+),"
        r"A ([-\d.e]+),B ([-\d.e]+),C ([-\d.e]+)\}", dat)}
    vel, apo, moves = None, None, []
    for line in src.splitlines():
        code = line.split(";")[0].strip()
        if m := re.fullmatch(r"\$VEL\.CP = ([-\d.e]+)", code):
            vel = float(m[1])
        elif m := re.fullmatch(r"\$APO\.CDIS = ([-\d.e]+)", code):
            apo = float(m[1])
        elif m := re.fullmatch(r"(PTP|LIN) (\w+)( C_DIS)?", code):
            moves.append((m[2], vel if m[1] == "LIN" else 0.0, apo if m[3] else 0.0))
    return frames, moves


def test_krl_reads_back(exported):
    program, files = exported
    src, dat = (f.read_text() for f in files["krl"])
    assert src.startswith("&ACCESS") and "\nEND\n" in src and dat.rstrip().endswith("ENDDAT")
    assert "$BASE = BASE_GRIND" in src and "$TOOL = TOOL_GRIND" in src
    frames, moves = _krl(src, dat)
    assert [m[0] for m in moves] == [f"XP{i + 1}" for i in range(program.n_points)]
    p = [frames[m[0]][:3] for m in moves]
    R = [kuka_abc_to_rotation(*np.radians(frames[m[0]][3:])) for m in moves]
    _check_poses(program, p, R)
    np.testing.assert_allclose([m[1] for m in moves], program.speed, rtol=1e-9)
    np.testing.assert_allclose([1e-3 * m[2] for m in moves], program.blend, rtol=1e-9)
    np.testing.assert_allclose(frames["TOOL_GRIND"], [0, 0, 255, 0, 0, 0], atol=1e-9)
    assert f"F_d = {program.controller.f_d:g} N" in src
    assert re.search(r"WAIT SEC ([\d.]+)", src)[1] == f"{program.dwell:g}"


def test_rapid_reads_back(exported):
    program, files = exported
    mod = files["rapid"][0].read_text()
    targets = {m[0]: [float(v) for v in m[1:]] for m in re.findall(
        r"CONST robtarget (\w+) := \[\[([-\d.e]+), ([-\d.e]+), ([-\d.e]+)\], "
        r"\[([-\d.e]+), ([-\d.e]+), ([-\d.e]+), ([-\d.e]+)\]", mod)}
    speeds = {m[0]: float(m[1]) for m in re.findall(r"CONST speeddata (\w+) := \[([\d.e]+),", mod)}
    zones = {m[0]: float(m[1]) for m in re.findall(r"CONST zonedata (\w+) := \[FALSE, ([\d.e]+),",
                                                  mod)}
    zones["fine"] = 0.0
    moves = re.findall(r"Move([JL]) (\w+), (\w+), (\w+), tGrind \\WObj:=wGrind;", mod)
    assert [m[1] for m in moves] == [f"p{i + 1}" for i in range(program.n_points)]
    from pydrake.common.eigen_geometry import Quaternion

    _check_poses(program, [targets[m[1]][:3] for m in moves],
                 [RotationMatrix(Quaternion(targets[m[1]][3:])).matrix() for m in moves])
    np.testing.assert_allclose([1e-3 * speeds[m[2]] for m in moves[1:]], program.speed[1:],
                               rtol=1e-9)
    np.testing.assert_allclose([1e-3 * zones[m[3]] for m in moves], program.blend, rtol=1e-9)
    tool = re.search(r"PERS tooldata tGrind := \[TRUE, \[\[([-\d.e]+), ([-\d.e]+), ([-\d.e]+)\].*?"
                     r"\]\], \[([\d.e]+), \[([-\d.e]+), ([-\d.e]+), ([-\d.e]+)\]", mod)
    vals = [float(v) for v in tool.groups()]
    np.testing.assert_allclose(vals[:3], [0, 0, 255], atol=1e-9)
    np.testing.assert_allclose(vals[3], program.tool.mass, rtol=1e-9)
    np.testing.assert_allclose(vals[4:], 1e3 * program.tool.com_F, rtol=1e-9, atol=1e-9)
    assert mod.rstrip().endswith("ENDMODULE") and "ConfL \\Off;" in mod


def test_urscript_reads_back(exported):
    program, files = exported
    script = files["urscript"][0].read_text()
    moves = re.findall(r"movel\(p\[([^\]]+)\], a=([\d.e]+), v=([\d.e]+), r=([\d.e]+)\)", script)
    first = re.search(r"movej\(get_inverse_kin\(p\[([^\]]+)\]\)", script)[1]
    poses = [[float(v) for v in first.split(",")]] + \
        [[float(v) for v in m[0].split(",")] for m in moves]

    def rot(rv):
        rv = np.asarray(rv)
        ang = np.linalg.norm(rv)
        return RotationMatrix(AngleAxis(ang, rv / ang)).matrix()

    _check_poses(program, [1e3 * np.array(p[:3]) for p in poses], [rot(p[3:]) for p in poses])
    np.testing.assert_allclose([float(m[2]) for m in moves], program.speed[1:], rtol=1e-9)
    np.testing.assert_allclose([float(m[3]) for m in moves], program.blend[1:], rtol=1e-9)
    fm = re.search(r"force_mode\(get_actual_tcp_pose\(\), \[0, 0, 1, 0, 0, 0\], "
                   r"\[0, 0, ([\d.e]+), 0, 0, 0\], 2,", script)
    np.testing.assert_allclose(float(fm[1]), program.controller.f_d, rtol=1e-12)
    # force mode is on from the approach to the end, off before the retract
    assert script.index("force_mode(") < script.index("# contact") < \
        script.index("end_force_mode()") < script.index("# retract")


def test_ros2_admittance_parameters_read_back(exported):
    program, files = exported
    text = files["ros2-admittance"][0].read_text()
    params = yaml.safe_load(text)["admittance_controller"]["ros__parameters"]
    c = program.controller.impedance
    adm = params["admittance"]
    assert adm["selected_axes"] == [False, False, True, False, False, False]
    np.testing.assert_allclose(adm["mass"][2], c.m_d, rtol=1e-9)
    np.testing.assert_allclose(adm["stiffness"][2], c.k_d, rtol=1e-9)
    # zeta = D / (2 sqrt(M S)) as the controller defines it: D back is b_d
    np.testing.assert_allclose(adm["damping_ratio"][2] * 2 * math.sqrt(c.m_d * c.k_d), c.b_d,
                               rtol=1e-9)
    gc = params["gravity_compensation"]
    np.testing.assert_allclose(gc["CoG"]["pos"], program.tool.com_S, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(gc["CoG"]["force"], 3.5 * 9.81, rtol=1e-9)  # the tool: 3.5 kg
    assert params["ft_sensor"]["frame"]["id"] == "tool"
    # the offset the reference needs: F_d / k_nominal + F_d / k_d (16/15000 + 16/20000 m)
    np.testing.assert_allclose(reference_offset(program), 16 / 15000 + 16 / 20000, rtol=1e-12)
    assert "NOT MAPPED" in text and "estimator" in text
    shift = re.search(r"reference trajectory\s+#\s+([\d.]+) mm", text)
    np.testing.assert_allclose(1e-3 * float(shift[1]), reference_offset(program), rtol=1e-9)


def test_fzi_parameters_read_back(exported):
    program, files = exported
    text = files["fzi-force"][0].read_text()
    params = yaml.safe_load(text)["cartesian_force_controller"]["ros__parameters"]
    np.testing.assert_allclose(params["solver"]["mass"], program.controller.impedance.m_d,
                               rtol=1e-9)
    assert params["pd_gains"]["trans_z"]["p"] == 1.0
    assert params["pd_gains"]["trans_x"]["p"] == 0.0
    assert "NOT MAPPED" in text and "target_wrench" in text


def test_the_parsers_format_names_are_the_writers():
    from drake_grind.io import EXPORT_FORMAT_NAMES

    assert tuple(EXPORT_FORMATS) == EXPORT_FORMAT_NAMES


def test_bad_export_requests_are_one_line(scenario, tmp_path):
    with pytest.raises(ValueError, match=r"--format must be one of csv, json, krl"):
        export_job(scenario, "gcode", tmp_path)
    with pytest.raises(ValueError, match=r"--blend-mm must be"):
        export_job(scenario, "krl", tmp_path, blend_mm=-1)
    with pytest.raises(ValueError, match=r"export needs a grinding job"):
        load_job_scenario("position-step")
    with pytest.raises(ValueError, match=r"no scenario.yaml"):
        load_job_scenario(tmp_path)


def test_a_runs_folder_exports_the_job_it_ran(tmp_path):
    from drake_grind.scenarios import scenario_to_yaml

    ran = load_job_scenario("blade-patch", ["controller.f_d=12", "path.feed_speed=0.06"])
    (tmp_path / "scenario.yaml").write_text(scenario_to_yaml(ran))
    program, _ = export_job(load_job_scenario(tmp_path), "csv", tmp_path / "out")
    assert program.controller.f_d == 12.0
    np.testing.assert_allclose(program.speed[program.kind.index("contact") + 1:-1], 0.06, rtol=0)
    np.testing.assert_allclose(program.p_BT, job_program(ran).p_BT, rtol=0, atol=0)


def test_poses_are_in_the_robots_base_not_the_world():
    """blade-patch-ur10e stands its arm on a pedestal at (0.3, 0, 0.3) m in the world: the
    program's points are the world's shifted by it, and its joints are the UR's."""
    kr = job_program(load_job_scenario("blade-patch"))
    ur = job_program(load_job_scenario("blade-patch-ur10e"))
    np.testing.assert_allclose(ur.p_BT, kr.p_BT - [0.3, 0.0, 0.3], rtol=0, atol=1e-12)
    assert ur.tool.joint_names[0] == "shoulder_pan_joint"
    assert kr.tool.joint_names[0] == "joint_a1"
