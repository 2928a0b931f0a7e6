"""The README's examples: its Python blocks run, and every example command line parses
with the real argument parser and loads its scenario with its --set overrides."""

import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from drake_grind.cli import build_parser
from drake_grind.models.workpiece import HeightGridSurface
from drake_grind.scenarios import load_scenario

README = Path(__file__).resolve().parents[1] / "README.md"
TEXT = README.read_text()


def _blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", TEXT, flags=re.S)


def _example_commands():
    """``drake-grind ...`` lines of the bash blocks that are examples (no [placeholders])."""
    out = []
    for block in _blocks("bash"):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            if line.startswith("drake-grind ") and "[" not in line and "SCENARIO" not in line:
                out.append(line)
    return out


COMMANDS = _example_commands()


def test_the_readme_has_examples():
    assert len(_blocks("python")) >= 1
    assert len(COMMANDS) >= 8


@pytest.mark.parametrize("code", _blocks("python"), ids=lambda c: c.splitlines()[0][:40])
def test_python_examples_run(code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {"__name__": "__readme__"})


@pytest.mark.parametrize("line", COMMANDS)
def test_example_commands_parse_and_load_their_scenario(line, tmp_path):
    argv = shlex.split(line)[1:]
    args = build_parser().parse_args(argv)
    if getattr(args, "scenario", None) is None:
        return
    overrides = list(getattr(args, "set", []) or [])
    if any("grid_file=my_blade.csv" in s for s in overrides):
        # the user's own height grid: a 2 m trough in mm, as a user would save one
        x, y = np.arange(0.0, 1001.0, 10.0), np.arange(0.0, 681.0, 10.0)
        Z = 2000.0 - np.sqrt(2000.0**2 - (y[:, None] - 340.0) ** 2) + 0.0 * x
        grid = tmp_path / "my_blade.csv"
        HeightGridSurface.from_arrays(x, y, Z).save(grid)
        overrides = [o.replace("my_blade.csv", str(grid)) for o in overrides]
    if getattr(args, "passes", None) is not None:
        overrides.append(f"passes={args.passes}")
    load_scenario(args.scenario, overrides)
