"""The README's examples run as printed and reach the outcome the README states: every
Python block runs (a ``print(...)  # expected`` line prints what its comment says); every
example command line parses, loads its scenario with its --set overrides, and runs to the
exit status its comment states (``(exit N)``, else 0). The ``run`` lines run on a small
patch (:data:`SMALL_PATCH`, as the README says); lines marked "not run in CI" (and the one
that needs a Dask cluster) only parse and load."""

import contextlib
import io
import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from drake_grind.cli import build_parser, main
from drake_grind.models.height_grid import HeightGridSurface
from drake_grind.scenarios import load_scenario

README = Path(__file__).resolve().parents[1] / "README.md"
TEXT = README.read_text()


def _blocks(lang):
    return re.findall(rf"```{lang}\n(.*?)```", TEXT, flags=re.S)


def _example_lines():
    """``(command, comment)`` of the ``drake-grind ...`` lines of the bash blocks that are
    examples (no [placeholders])."""
    out = []
    for block in _blocks("bash"):
        for line in block.splitlines():
            command, _, comment = line.partition("  #")
            command = command.strip()
            usage = re.search(r"\[(-|[A-Z]|\.\.\.)", command)  # a synopsis, not an example
            if command.startswith("drake-grind ") and not usage \
                    and "SCENARIO" not in command and "[key" not in command:
                out.append((command, comment.strip()))
    return out


LINES = _example_lines()
COMMANDS = [c for c, _ in LINES]
#: The documented shortening of the ``run`` examples (README, "Command line").
SMALL_PATCH = ["--set", "workpiece.patch_mm=[800,300,60,40]", "--set", "compensation.mode=model"]
#: The same for a mesh workpiece, whose patch is given by its centre and size.
SMALL_MESH_PATCH = ["--set", "workpiece.patch_size_mm=[60,40]", "--set",
                    "compensation.mode=model"]


def _small(argv):
    """The shortening of a ``run`` line, by the kind of its scenario's workpiece."""
    named = argv[1] if len(argv) > 1 and not argv[1].startswith("-") else "blade-patch"
    mesh = load_scenario(named).workpiece.kind == "mesh"
    return SMALL_MESH_PATCH if mesh else SMALL_PATCH


def test_the_readme_has_examples():
    assert len(_blocks("python")) >= 1
    assert len(COMMANDS) >= 8


def _same_printed(printed: str, expected: str) -> bool:
    """``printed`` says ``expected``: the same words, numbers within 1 % (at the digits
    the README shows)."""
    got, want = printed.split(), expected.split()
    if len(got) != len(want):
        return False
    for g, w in zip(got, want, strict=True):
        try:
            if abs(float(g) - float(w)) > 0.01 * abs(float(w)) + 1e-12:
                return False
        except ValueError:
            if g != w:
                return False
    return True


@pytest.mark.parametrize("code", _blocks("python"), ids=lambda c: c.splitlines()[0][:40])
def test_python_examples_run(code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md", "exec"), {"__name__": "__readme__"})
    expected = [m.group(1).strip() for m in re.finditer(r"^print\(.*\)\s+# (.+)$", code,
                                                           flags=re.M)]
    printed = out.getvalue().splitlines()
    assert "None" not in out.getvalue().split(), out.getvalue()
    for want in expected:
        assert any(_same_printed(line, want) for line in printed), (want, printed)


def test_the_first_python_example_states_its_outcome():
    assert re.search(r"^print\(.*\)\s+# completed", _blocks("python")[0], flags=re.M)


def _expected_exit(comment: str) -> int:
    m = re.search(r"\(exit (\d)\)", comment)
    return int(m.group(1)) if m else 0


def _runs_in_ci(command: str, comment: str) -> bool:
    return "not run in CI" not in comment and "--scheduler" not in command


@pytest.mark.parametrize("line, comment", [lc for lc in LINES if _runs_in_ci(*lc)],
                         ids=[c for c, m in LINES if _runs_in_ci(c, m)])
def test_example_commands_reach_their_stated_exit_status(line, comment, tmp_path,
                                                         monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = shlex.split(line)[1:]
    if any("grid_file=my_blade.csv" in a for a in argv):
        _write_my_blade(tmp_path)
    if argv[0] == "run":
        argv += _small(argv)
    if "--resume" in argv:  # resumes the sweep the line without it starts
        assert main([a for a in argv if a != "--resume"] + ["-q"]) == 0
    assert main(argv + ["-q"]) == _expected_exit(comment), line


def _write_my_blade(folder):
    """The user's own height grid: a 2 m trough in mm, as a user would save one."""
    x, y = np.arange(0.0, 1001.0, 10.0), np.arange(0.0, 681.0, 10.0)
    Z = 2000.0 - np.sqrt(2000.0**2 - (y[:, None] - 340.0) ** 2) + 0.0 * x
    grid = folder / "my_blade.csv"
    HeightGridSurface.from_arrays(x, y, Z).save(grid)
    return grid


@pytest.mark.parametrize("line", COMMANDS)
def test_example_commands_parse_and_load_their_scenario(line, tmp_path):
    argv = shlex.split(line)[1:]
    args = build_parser().parse_args(argv)
    if getattr(args, "scenario", None) is None:
        return
    overrides = list(getattr(args, "set", []) or [])
    if any("grid_file=my_blade.csv" in s for s in overrides):
        grid = _write_my_blade(tmp_path)
        overrides = [o.replace("my_blade.csv", str(grid)) for o in overrides]
    if getattr(args, "passes", None) is not None:
        overrides.append(f"passes={args.passes}")
    load_scenario(args.scenario, overrides)
