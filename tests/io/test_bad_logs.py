"""Bad logs get one clear line: missing columns (named), time not increasing (row), gaps,
units that look wrong (with the unit to set), a bag without the named topics (listed)."""

import numpy as np
import pytest

from drake_grind.io.logs import (
    LogError,
    RecordedLog,
    check_log,
    read_column_map,
    read_log,
    write_bag,
)


def _csv(path, header, rows):
    path.write_text(header + "\n" + "\n".join(",".join(repr(float(v)) for v in r)
                                              for r in rows) + "\n")
    return path


def _good(n=200):
    t = np.arange(n) * 1e-3
    return t, 5.0 + 0.1 * np.sin(t), 0.01 + 1e-4 * t


def test_missing_columns_are_named_with_those_the_file_has(tmp_path):
    t, f, x = _good()
    p = _csv(tmp_path / "a.csv", "t_s,position_m", np.column_stack([t, x]))
    with pytest.raises(LogError, match=r"missing the force: no column 'force_N' .* the file "
                                       r"has: t_s, position_m"):
        read_log(p)
    p = _csv(tmp_path / "b.csv", "time,force_N,position_m", np.column_stack([t, f, x]))
    with pytest.raises(LogError, match=r"missing column\(s\) 't_s' \(map key 'time'\)"):
        read_log(p)
    (tmp_path / "m.yaml").write_text("wrench: [Fx, Fy, Fz, Tx, Ty, Tz]\n")
    p = _csv(tmp_path / "c.csv", "t_s,Fx,Fy,Fz,Tx,Ty,position_m",
             np.column_stack([t] + [f] * 5 + [x]))
    with pytest.raises(LogError, match=r"missing column\(s\) 'Tz' \(map key 'wrench'\)"):
        read_log(p, tmp_path / "m.yaml")


def test_bad_maps_name_the_key(tmp_path):
    (tmp_path / "m.yaml").write_text("forse: F\n")
    with pytest.raises(LogError, match=r"unknown key 'forse'; allowed: time, force"):
        read_column_map(tmp_path / "m.yaml")
    (tmp_path / "u.yaml").write_text("units: {force: lbf}\n")
    with pytest.raises(LogError, match=r"units.force must be one of N, kN, mN, got 'lbf'"):
        read_column_map(tmp_path / "u.yaml")


def test_time_must_increase_and_have_no_gaps():
    t, f, x = _good()
    t2 = t.copy()
    t2[57] = t2[56]
    with pytest.raises(LogError, match=r"time is not increasing at row 57 \(t = 0.056000 s "
                                       r"after 0.056000 s\)"):
        check_log(RecordedLog("log", t2, force=f, position=x))
    t3 = t.copy()
    t3[120:] += 0.05  # 50 ms lost
    with pytest.raises(LogError, match=r"a gap of 0.051 s before row 120 .* samples were lost"):
        check_log(RecordedLog("log", t3, force=f, position=x))
    with pytest.raises(LogError, match=r"position is not finite at row 3"):
        x2 = x.copy()
        x2[3] = np.nan
        check_log(RecordedLog("log", t, force=f, position=x2))


def test_units_that_look_wrong_say_which_unit_to_set():
    t, f, x = _good()
    with pytest.raises(LogError, match=r"is it in kN\? set units: \{force: kN\}"):
        check_log(RecordedLog("log", t, force=f / 1e3, position=x), f_d=5.0)
    with pytest.raises(LogError, match=r"is it in mN\? set units: \{force: mN\}"):
        check_log(RecordedLog("log", t, force=f * 1e3, position=x), f_d=5.0)
    with pytest.raises(LogError, match=r"is it in mm\? set units: \{length: mm\}"):
        check_log(RecordedLog("log", t, force=f, position=1e3 * x + 900.0), f_d=5.0)
    with pytest.raises(LogError, match=r"is the time in ms\? set units: \{time: ms\}"):
        check_log(RecordedLog("log", 1e3 * t, force=f, position=x), f_d=5.0, period=1e-3)
    check_log(RecordedLog("log", t, force=f, position=x), f_d=5.0, period=1e-3)  # SI: fine


def test_a_bag_without_the_named_topics_lists_those_it_has(tmp_path):
    t, f, x = _good(20)
    w = np.zeros((t.size, 6))
    w[:, 2] = -f
    write_bag(tmp_path / "bag", t, wrench=w, tcp_xyz=np.zeros((t.size, 3)),
              topics={"wrench": "/ft_sensor/wrench", "pose": "/robot/tcp"})
    with pytest.raises(LogError, match=r"no wrench topic '/wrench' \(geometry_msgs/msg/"
                                       r"WrenchStamped\); the bag has: /ft_sensor/wrench "
                                       r"\(geometry_msgs/msg/WrenchStamped\), /robot/tcp "
                                       r"\(geometry_msgs/msg/PoseStamped\)"):
        read_log(tmp_path / "bag")
    (tmp_path / "m.yaml").write_text("topics: {wrench: /ft_sensor/wrench, pose: /robot/tcp}\n")
    log = read_log(tmp_path / "bag", tmp_path / "m.yaml")
    np.testing.assert_allclose(log.wrench[:, 2], -f, rtol=0, atol=0)
    (tmp_path / "m2.yaml").write_text("topics: {wrench: /ft_sensor/wrench, pose: /x}\n")
    with pytest.raises(LogError, match=r"no pose topic '/x' nor joints topic '/joint_states'"):
        read_log(tmp_path / "bag", tmp_path / "m2.yaml")


def test_csv_units_convert_to_si(tmp_path):
    (tmp_path / "m.yaml").write_text(
        "time: t\nforce: F\ntcp: [X, Y, Z]\ntcp_abc: [A, B, C]\n"
        "units: {time: ms, force: kN, length: mm, angle: deg}\n")
    _csv(tmp_path / "u.csv", "t,F,X,Y,Z,A,B,C", [[0, 0.005, 1000, 0, 500, 0, 180, 0],
                                                  [2, 0.006, 1000, 0, 501, 0, 180, 0]])
    log = read_log(tmp_path / "u.csv", tmp_path / "m.yaml")
    np.testing.assert_allclose(log.t, [0.0, 0.002])
    np.testing.assert_allclose(log.force, [5.0, 6.0])
    np.testing.assert_allclose(log.tcp_xyz[1], [1.0, 0.0, 0.501])
    np.testing.assert_allclose(log.tcp_R[0][:, 2], [0.0, 0.0, -1.0], atol=1e-15)  # B = 180
    # the travel along the first pose's tool axis (pointing down): 1 mm up is -1 mm
    np.testing.assert_allclose(log.tool_axis_position(0.0), [0.0, -0.001], atol=1e-15)


def test_a_bag_holds_a_slower_pose_until_its_next_sample(tmp_path):
    t = np.arange(10) * 1e-3
    w = np.zeros((10, 6))
    w[:, 2] = -np.arange(10.0)
    z = np.arange(10.0) * 1e-4
    write_bag(tmp_path / "bag", t, wrench=w, tcp_xyz=np.column_stack([0 * z, 0 * z, z]),
              pose_stride=4)
    log = read_log(tmp_path / "bag")
    np.testing.assert_allclose(log.tcp_xyz[:, 2], z[[0, 0, 0, 0, 4, 4, 4, 4, 8, 8]], atol=0)
    np.testing.assert_allclose(log.wrench[:, 2], -np.arange(10.0), atol=0)
    write_bag(tmp_path / "wrench_only", t, wrench=w)
    with pytest.raises(LogError, match=r"no pose topic '/tcp_pose' nor joints topic"):
        read_log(tmp_path / "wrench_only")
