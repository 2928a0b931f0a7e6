"""The job on a mesh workpiece against the same job on the analytic surface it was made of."""

import numpy as np
import pytest

from drake_grind.job.run import run_job
from drake_grind.models.mesh_files import grid_mesh, save_mesh
from drake_grind.models.workpiece import BladeSurface, Plane
from drake_grind.scenarios import ScenarioError, load_scenario

pytest.importorskip("trimesh")

# Short runs: the tool identified from the model, a 3 mm stand-off and a short dwell.
QUIET = ["compensation.mode=model", "path.approach_mm=3", "path.dwell=0.3"]


def _mesh_keys(point_mm, normal, size_mm=(60, 40), extra=()):
    p, n = point_mm, normal
    return QUIET + [f"workpiece.patch_point_mm=[{p[0]:.6f}, {p[1]:.6f}, {p[2]:.6f}]",
                    f"workpiece.patch_normal=[{n[0]:.9f}, {n[1]:.9f}, {n[2]:.9f}]",
                    f"workpiece.patch_size_mm=[{size_mm[0]}, {size_mm[1]}]", *extra]


def test_plane_mesh_job_equals_the_analytic_plane_job(tmp_path):
    # The plane meshed at 4 mm and read back: the fit is exact, the fit frame is the plane's
    # frame, and so the whole job (path, contact, removal) is the analytic one's.
    V, F = grid_mesh(Plane(), (-0.1, -0.1, 0.2, 0.2), 0.004)
    path = tmp_path / "plane.stl"
    save_mesh(path, V, F, units="mm")
    common = QUIET + ["disturbances.milling_marks=false"]
    mesh = run_job(load_scenario("blade-mesh", _mesh_keys(
        (0, 0, 0), (0, 0, 1), (40, 20), extra=["disturbances.milling_marks=false",
                                               f"workpiece.mesh_file={path}"])))
    plane = run_job(load_scenario("blade-patch", common + [
        "workpiece.kind=plate", "workpiece.patch_mm=[-20, -10, 40, 20]"]))
    assert mesh.completed and plane.completed
    for key in ("force_mean_N", "force_fluctuation_max_N", "removed_volume_mm3",
                "removal_depth_mean_um", "path_length_m", "t_first_contact_s"):
        np.testing.assert_allclose(mesh.metrics[key], plane.metrics[key], rtol=1e-6,
                                   err_msg=key)
    assert mesh.metrics["mesh_fit_max_um"] < 0.01


def test_blade_mesh_job_holds_the_analytic_blade_jobs_force():
    # The shipped scan (20 um noise) on a 60 x 40 mm patch against the analytic blade's
    # 60 x 40 mm patch at the same place (x 800 to 860 mm, y 300 to 340 mm).
    b = BladeSurface()
    c = (0.83, 0.32)
    p_mm = 1e3 * np.asarray(b.point(*c), dtype=float)
    n = np.asarray(b.normal(*c), dtype=float)
    # 5 mm corner zones: the mesh's segments are exactly 20 mm (its patch lies in the
    # tangent plane), so 10 mm zones would leave no straight piece between two blends and
    # job.timing, which changes speed only on straight pieces, would crawl at ~20 mm/s
    # there (a limit of the timing, not of the mesh route; see the README): both routes
    # are timed alike here
    zone = ["path.blend_zone_mm=5"]
    mesh = run_job(load_scenario("blade-mesh", _mesh_keys(p_mm, n, extra=zone)))
    blade = run_job(load_scenario("blade-patch", QUIET + zone + [
        "workpiece.patch_mm=[800, 300, 60, 40]"]))
    a, m = blade.metrics, mesh.metrics
    np.testing.assert_allclose(m["grinding_time_s"], a["grinding_time_s"], rtol=0.05)
    assert mesh.completed and m["contact_lost_samples"] == 0
    # Measured (mesh vs analytic): mean force 15.912 vs 15.916 N, max fluctuation 1.18 vs
    # 0.93 N, RMS error 0.178 vs 0.167 N, first contact 0.189 vs 0.192 s, impact 18.98 vs
    # 18.85 N, path 0.2200 vs 0.2220 m (the analytic patch is 60 x 40 mm in the blade's xy,
    # 16 deg off its tangent plane; the mesh's in the tangent plane), residual marks 47.87
    # vs 48.02 um, removed volume 1.29 vs 1.21 mm^3.
    assert abs(m["force_mean_N"] - a["force_mean_N"]) < 0.05
    assert abs(m["force_fluctuation_max_N"] - a["force_fluctuation_max_N"]) < 0.5
    assert abs(m["t_first_contact_s"] - a["t_first_contact_s"]) < 0.01
    assert abs(m["impact_peak_N"] - a["impact_peak_N"]) < 0.5
    np.testing.assert_allclose(m["path_length_m"], a["path_length_m"], rtol=0.02)
    np.testing.assert_allclose(m["residual_mark_height_um"], a["residual_mark_height_um"],
                               atol=1.0)
    np.testing.assert_allclose(m["removed_volume_mm3"], a["removed_volume_mm3"], rtol=0.15)
    # The fit residual reported is the scan's noise (20 um std).
    np.testing.assert_allclose(m["mesh_fit_rms_um"], 20.0, rtol=0.1)


def test_mesh_scenario_keys_are_checked_where_the_scenario_is_loaded(tmp_path):
    with pytest.raises(ScenarioError, match="workpiece.mesh_file: no such file '/no/part.stl'"):
        load_scenario("blade-mesh", ["workpiece.mesh_file=/no/part.stl"])
    with pytest.raises(ScenarioError, match="workpiece.mesh_file must end in one of .stl"):
        load_scenario("blade-mesh", ["workpiece.mesh_file=part.step"])
    with pytest.raises(ScenarioError, match=r"workpiece.mesh_units must be one of \['m', 'mm'\]"):
        load_scenario("blade-mesh", ["workpiece.mesh_units=inch"])
    with pytest.raises(ScenarioError, match=r"workpiece.patch_size_mm must be \[width, height\]"):
        load_scenario("blade-mesh", ["workpiece.patch_size_mm=[200]"])
    with pytest.raises(ScenarioError, match=r"workpiece.patch_size_mm\[1\] must be > 0 mm"):
        load_scenario("blade-mesh", ["workpiece.patch_size_mm=[200, 0]"])
    with pytest.raises(ScenarioError, match="workpiece.patch_normal must be a non-zero"):
        load_scenario("blade-mesh", ["workpiece.patch_normal=[0, 0, 0]"])
    with pytest.raises(ScenarioError, match="workpiece.patch_point_mm must have 3 entries"):
        load_scenario("blade-mesh", ["workpiece.patch_point_mm=[1, 2]"])
    with pytest.raises(ScenarioError, match="workpiece.patch_mm is for the analytic"):
        load_scenario("blade-mesh", ["workpiece.patch_mm=[0, 0, 10, 10]"])
    with pytest.raises(ScenarioError, match="workpiece.mesh_file is only used by kind: mesh"):
        load_scenario("blade-patch", ["workpiece.mesh_file=x.stl"])
    with pytest.raises(ScenarioError, match="only package://drake_grind/"):
        load_scenario("blade-mesh", ["workpiece.mesh_file=package://other/x.stl"])
    # A mesh in mm read as m is found when the job is planned, with the hint.
    with pytest.raises(ValueError, match="looks like a mesh in mm; set workpiece.mesh_units"):
        from drake_grind.job.planning import plan_job
        plan_job(load_scenario("blade-mesh", ["workpiece.mesh_units=m"]))


def test_polygon_keys_are_checked_where_the_scenario_is_loaded():
    poly = "workpiece.patch_polygon_mm=[[800, 220, 84], [960, 200, 85], [960, 470, 100]]"
    with pytest.raises(ScenarioError, match="patch_polygon_mm replaces patch_point_mm"):
        load_scenario("blade-mesh", [poly, "path.kind=slicer"])
    with pytest.raises(ScenarioError, match="patch_polygon_mm needs 3 or more points"):
        load_scenario("blade-mesh", ["workpiece.patch_point_mm=[]", "workpiece.patch_size_mm=[]",
                                     "workpiece.patch_polygon_mm=[[0, 0, 0], [1, 0, 0]]",
                                     "path.kind=slicer"])
    with pytest.raises(ScenarioError, match=r"patch_polygon_mm\[1\] must have 3 entries"):
        load_scenario("blade-mesh", ["workpiece.patch_point_mm=[]", "workpiece.patch_size_mm=[]",
                                     "workpiece.patch_polygon_mm=[[0, 0, 0], [1, 0], [0, 1, 0]]",
                                     "path.kind=slicer"])
