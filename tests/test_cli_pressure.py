"""``drake-grind pressure``: the Fig. 7b table and plots (a file of its own beside test_cli.py,
which other subcommands share)."""

import json
import math

import pytest

from drake_grind.cli import build_parser, main


def test_pressure_writes_the_table_and_the_plots(tmp_path, capsys):
    out = tmp_path / "p"
    argv = ["pressure", "--out", str(out), "--mesh", "coarse", "--radii", "500", "inf",
            "--multiples", "0", "2"]
    assert main(argv) == 0
    rows = json.loads((out / "pressure_table.json").read_text())
    assert [(r["label"], r["tilt_over_min"]) for r in rows] == [
        ("R500", 0.0), ("R500", 2.0), ("plane", 0.0), ("plane", 2.0)]
    for r in rows:
        assert abs(r["force_N"] - 16.0) < 1e-6
    # theta_min(500 mm) = 2.15 deg (EQUATIONS.md 2.2); the plane's tilts scale with 1 m.
    assert abs(rows[1]["tilt_deg"] - 2 * 2.150611) < 1e-5
    assert abs(rows[3]["tilt_deg"] - 2 * 1.074548) < 1e-5
    md = (out / "pressure_table.md").read_text()
    assert md.count("\n") == 2 + len(rows) and md.startswith("| surface | tilt (deg) |")
    for name in ("fig7b_R500.png", "fig7b_plane.png"):
        assert (out / name).stat().st_size > 10_000, name
    text = capsys.readouterr().out
    assert "36000 tetrahedra" in text and "hydroelastic modulus 1e+09 Pa" in text


def test_pressure_help_and_defaults(capsys):
    args = build_parser().parse_args(["pressure"])
    assert args.radii == [200, 300, 500, 1000, math.inf]
    assert args.multiples == [0, 0.5, 1, 2, 4] and args.force == 16.0
    assert args.mesh == "default" and not args.blade
    with pytest.raises(SystemExit):
        build_parser().parse_args(["pressure", "--help"])
    help_text = capsys.readouterr().out
    for words in ("Fig. 7b", "theta_min", "'inf' for the plane", "normal force, N"):
        assert words in help_text.replace("\n", " ") or words in help_text, words


@pytest.mark.parametrize("argv, match", [
    (["pressure", "--force", "-3"], "normal_force must be > 0 N, got -3.0 N"),
    (["pressure", "--radii", "30"], "radius must be in (0.0375, inf) m, got 0.03 m"),
    (["pressure", "--multiples", "-1"], "tilt multiple must be in [0.0, 100.0], got -1.0"),
])
def test_pressure_errors_are_one_line(argv, match, capsys):
    assert main([*argv, "--mesh", "coarse"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("drake-grind: error: ") and match in err and err.count("\n") == 1
