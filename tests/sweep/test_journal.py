"""The journal sweep_rows.jsonl: whole lines, a torn or undecodable line reported with the
file and line and skipped (the next row is not lost), and --resume refusing a different
design by naming what differs."""

import json

import pytest

from drake_grind.results import OutputDirError
from drake_grind.sweep import SweepSpec, plan_sweep, prepare_sweep_dir, run_sweep
from drake_grind.sweep.runner import fingerprint_differences
from drake_grind.sweep.table import Journal


def test_rows_round_trip_and_a_torn_last_line_does_not_eat_the_next_row(tmp_path):
    path = tmp_path / "sweep_rows.jsonl"
    j = Journal(path)
    j.append([{"set": 0, "x": 1.5}, {"set": 1, "x": 2.5}])
    j.close()
    with open(path, "ab") as fh:  # a sweep killed while writing set 2
        fh.write(b'{"set": 2, "x": 3.')
    j = Journal(path)  # the resumed sweep appends set 3
    j.append([{"set": 3, "x": 4.5}])
    j.close()
    lines = path.read_bytes().split(b"\n")
    assert lines[2] == b'{"set": 2, "x": 3.' and json.loads(lines[3]) == {"set": 3, "x": 4.5}
    rows = Journal(path).read()
    assert [r["set"] for r in rows] == [0, 1, 3]
    r = Journal(path)
    r.read()
    assert len(r.problems) == 1  # the '.' at char 17 of line 3 ends the number badly
    assert r.problems[0].startswith(f"{path}:3: not a JSON row (Expecting ',' delimiter: "
                                    "line 1 column 18 (char 17))")


def test_a_torn_unterminated_line_and_bad_bytes_are_named(tmp_path, caplog):
    path = tmp_path / "sweep_rows.jsonl"
    path.write_bytes(b'{"set": 0}\n{"set": 1, "s": "\xff\xfe"}\n[1, 2]\n{"set": 3')
    j = Journal(path)
    assert [r["set"] for r in j.read()] == [0]
    assert j.problems == [
        f"{path}:2: not UTF-8 (byte 18); line skipped (its set runs again)",
        f"{path}:3: not a JSON row (not a row (no 'set')); line skipped (its set runs again)",
        f"{path}:4: torn (the sweep stopped while writing it); line skipped (its set runs "
        "again)"]
    assert f"{path}:2: not UTF-8" in caplog.text


SPEC = ["environment.k_e=1e4:3e4:3"]


def _sweep(tmp_path, overrides=("duration=0.2",), varies=SPEC):
    plan = plan_sweep(SweepSpec("position-step", list(overrides), list(varies)))
    return plan


def test_resume_skips_the_torn_line_and_runs_that_set_again(tmp_path):
    out = tmp_path / "sw"
    plan = _sweep(tmp_path)
    prepare_sweep_dir(out, plan)
    first = run_sweep(plan, out, plots=False)
    assert first.done == 3
    lines = (out / "sweep_rows.jsonl").read_bytes().splitlines(keepends=True)
    (out / "sweep_rows.jsonl").write_bytes(lines[0] + lines[1][:25])  # set 1 torn, 2 lost
    again = run_sweep(plan, prepare_sweep_dir(out, plan, resume=True), resume=True,
                      plots=False)
    assert again.resumed == 1 and again.done == 3
    assert [r["set"] for r in again.rows] == [0, 1, 2]
    assert [r["set"] for r in Journal(out / "sweep_rows.jsonl").read()] == [0, 1, 2]


def test_resume_with_a_different_design_names_what_differs(tmp_path):
    out = tmp_path / "sw"
    plan = _sweep(tmp_path)
    prepare_sweep_dir(out, plan)
    run_sweep(plan, out, plots=False)
    other = _sweep(tmp_path, overrides=("duration=0.3",))
    with pytest.raises(OutputDirError, match=r"different design \(duration: 0\.2 there, "
                                             r"0\.3 now\)"):
        prepare_sweep_dir(out, other, resume=True)
    other = _sweep(tmp_path, varies=["environment.k_e=1e4:3e4:4"])
    with pytest.raises(OutputDirError, match=r"--vary 'environment.k_e=1e4:3e4:3' there, "
                                             r"'environment.k_e=1e4:3e4:4' now; sets 3 there, "
                                             r"4 now"):
        prepare_sweep_dir(out, other, resume=True)


def test_fingerprint_differences_by_hand():
    a = {"scenario_yaml": "a: 1\nb:\n  c: 2\n", "engine": "batch", "sets": 3}
    assert fingerprint_differences(a, dict(a)) == []
    b = {"scenario_yaml": "a: 1\nb:\n  c: 5\n", "engine": "drake", "sets": 3}
    assert fingerprint_differences(a, b) == ["b.c: 2 there, 5 now",
                                             "engine 'batch' there, 'drake' now"]
