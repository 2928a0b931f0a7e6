"""Bad inputs: each is one clear line naming the field (or the file) and what is allowed;
good inputs the YAML 1.1 reader used to refuse are read."""

import numpy as np
import pytest

from drake_grind.cli import main
from drake_grind.models.height_grid import HeightGridSurface
from drake_grind.scenarios import ScenarioError, load_scenario


@pytest.mark.parametrize("key, value, expected", [
    ("environment.k_e", "1.5e7", 1.5e7), ("environment.x_e", "1e-3", 1e-3),
    ("environment.x_e", "-2E-3", -2e-3), ("controller.adaptation.r1", "1e6", 1e6)])
def test_scientific_notation_is_a_number(key, value, expected):
    sc = load_scenario("position-step", [f"{key}={value}"])
    node = sc
    for part in key.split("."):
        node = getattr(node, part)
    assert node == expected and isinstance(node, float)


BAD_SCENARIO = [
    (["controller.f_d=0"], r"controller.f_d must be in \(0, 22\) N, below safety.force_limit"),
    (["controller.f_d=-3"], r"controller.f_d must be in \(0, 22\) N"),
    (["controller.f_d=1e6"], r"controller.f_d must be in \(0, 22\) N, .*got 1e\+06 N"),
    (["controller.adaptation.k_e_hat0=0.001", "controller.adaptation.k_e_min=1e-6"],
     r"k_e_hat0 = 0.001 N/m puts the reference f_d / k\^_e = 5e\+03 m beyond x\^_e; it must "
     r"be >= f_d / 1 m = 5 N/m"),
    (["duration=100000"], r"duration must be in \(0.0, 3600.0\] s, got 100000.0 s"),
    (["name=../.."], r"name must be a plain name .* got '../..'"),
    (["name=/abs/path"], r"name must be a plain name"),
    (["controller.impedance.k_dd=3"], r"unknown key 'controller.impedance.k_dd'"),
    (["safety.force_limit=0"], r"safety.force_limit must be in \(0.0, 10000.0\] N"),
    (["faults=[{kind: spik}]"], r"faults\[0\].kind must be one of"),
    (["faults=[{kind: spike, duration: 0}]"], r"faults\[0\].duration must be > 0 s"),
]


@pytest.mark.parametrize("overrides, match", BAD_SCENARIO, ids=lambda v: str(v)[:40])
def test_bad_1d_inputs_name_the_field(overrides, match):
    with pytest.raises(ScenarioError, match=match):
        load_scenario("position-step", overrides)


@pytest.mark.parametrize("overrides, match", [
    (["arm.tilt_deg=25"], r"unknown key 'arm.tilt_deg'; allowed keys here: base_frame, "
     r"base_pose, flange_frame, interface_period"),
    (["arm.tcp_start_xyz=[1, 0, 0.5]"], r"unknown key 'arm.tcp_start_xyz'"),
    (["sensor.rate_hz=0.5"], r"sensor.rate_hz must be in \[100.0, 100000.0\] Hz, got 0.5 Hz"),
    (["passes=1000"], r"passes must be an integer in \[1, 100\]"),
    (["removal.resolution_mm=0.4"],
     r"disturbances.mark_width_mm = 2.0 mm must be an even number of "
     r"removal.resolution_mm = 0.4 mm cells \(it is 5\)"),
    (["path.max_acceleration=0"],
     r"path.max_acceleration must be in \(0.0, 50.0\] m/s\^2, got 0"),
    (["path.blend_zone_mm=-1"], r"path.blend_zone_mm must be in \[0.0, 200.0\] mm, got -1"),
    (["path.exact_stops=[0]"], r"path.exact_stops\[0\] must be an integer in \[1, 100000\]"),
    (["path.joint_acceleration_limits_deg=[1, 2]"],
     r"path.joint_acceleration_limits_deg must have 6 entries"),
    (["path.turnaround_acceleration=0.5"], r"unknown key 'path.turnaround_acceleration'"),
])
def test_bad_job_inputs_name_the_field(overrides, match):
    with pytest.raises(ScenarioError, match=match):
        load_scenario("blade-patch", overrides)


@pytest.mark.parametrize("text, match", [
    ("name: x\nduration: 1.0\nduration: 2.0\n",
     r"line 3, column 1: not valid YAML: duplicate key 'duration' \(first at line 2\)"),
    ("name: x\ncontroller: {f_d: [1, 2}\n", r"line 2, column 24: not valid YAML"),
])
def test_yaml_errors_give_the_line_and_column(tmp_path, text, match):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=match):
        load_scenario(str(path))


def test_a_binary_scenario_file_is_named(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_bytes(b"name: x\n\xff\xfe\x00")
    with pytest.raises(ScenarioError, match=r"s.yaml: not a text file \(not UTF-8 at byte 8\)"):
        load_scenario(str(path))


def _grid(tmp_path, name, x, y):
    path = tmp_path / name
    np.savez(path, x_mm=x, y_mm=y, z_mm=np.zeros((y.size, x.size)))
    return path


@pytest.mark.parametrize("make, match", [
    (lambda d: (d / "l.csv").write_bytes("y\\x,0,10\n0,1,\xb5\n".encode("latin-1")) and
     d / "l.csv", r"l.csv: not a UTF-8 text file \(byte 13\)"),
    (lambda d: (d / "b.npz").write_text("not a zip") and d / "b.npz",
     r"b.npz: not an .npz \(zip\) archive"),
    (lambda d: np.save(d / "o.npy", np.array([{}], dtype=object), allow_pickle=True) or
     d / "o.npy", r"o.npy: holds Python objects \(pickled\)"),
    (lambda d: _grid(d, "m.npz", np.linspace(0, 0.2, 41), np.linspace(0, 0.1, 21)),
     r"m.npz: x_mm spans only 0.2 mm .* in metres .* multiplied by 1000"),
])
def test_height_grid_files_are_named_with_what_is_wrong(tmp_path, make, match):
    with pytest.raises(ValueError, match=match):
        HeightGridSurface.load(make(tmp_path))


def test_a_concave_cylinder_narrower_than_the_wheel_is_refused(capsys, tmp_path):
    assert main(["simulate", "arm-reorient", "--out", str(tmp_path / "c"),
                 "--set", "surface.radius=0.02"]) == 2
    err = capsys.readouterr().err
    assert "surface.radius = 20 mm: the wheel's 75 mm face does not fit" in err


def test_a_wheel_starting_inside_the_surface_is_refused(capsys, tmp_path):
    assert main(["simulate", "arm-position-step", "--out", str(tmp_path / "x"),
                 "--set", "surface.x_e=-0.001", "--set", "compensation.mode=model"]) == 2
    assert "the wheel would start 1.00 mm inside the surface" in capsys.readouterr().err


def test_k_e_above_the_stability_limit_is_a_warning_that_names_the_limit(tmp_path, capsys):
    rc = main(["simulate", "position-step", "--out", str(tmp_path / "w"), "--set",
               "duration=0.3", "--set", "environment.k_e=1.5e7", "--set",
               "safety.enabled=false"])
    err = capsys.readouterr().err
    assert "environment.k_e = 1.5e+07 N/m is above the corrected law's stability limit " \
           "1.302e+07 N/m (corrected_stability_limit)" in err
    # past the limit the loop bounces off the part: out of contact most of the time, the run
    # is incomplete (exit 1), not completed
    assert rc == 1
