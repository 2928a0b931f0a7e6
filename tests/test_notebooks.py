"""Every notebook runs top to bottom with its short parameters, and is committed clean.

The parameters convention (papermill's): each notebook's first code cell is tagged
``parameters`` and holds only assignments of literals, one a line, each with a comment
saying what it does (its unit, and what a longer setting costs). It defines at least

    SHORT = False   # True: the tests' short run (...)

and may define more (``JOBS = 2`` processes for independent runs, ``INTERACTIVE = True``
for sliders, ...). Later cells derive everything from these names. A run overrides them
the way papermill does, with a cell tagged ``injected-parameters`` right after the
``parameters`` cell: this test injects :data:`SHORT_PARAMETERS` (``SHORT = True``) there,
and ``papermill notebooks/05_dynamic_trajectory.ipynb out.ipynb -p SHORT True`` does the
same from a shell. The kernel is checked to import the ``drake_grind`` under test (the
test process's), so a worktree run with ``PYTHONPATH`` tests that worktree's code.
"""

import ast
import json
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

import drake_grind

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))

#: What every notebook runs with under test (injected after its ``parameters`` cell).
SHORT_PARAMETERS = {"SHORT": True}


def parameters_cell(nb) -> tuple[int, dict]:
    """Index of the notebook's ``parameters`` cell and the values it assigns."""
    tagged = [i for i, c in enumerate(nb.cells)
              if c.cell_type == "code" and "parameters" in c.metadata.get("tags", [])]
    assert len(tagged) == 1, f"{len(tagged)} cells tagged 'parameters' (need exactly one)"
    i = tagged[0]
    first_code = next(k for k, c in enumerate(nb.cells) if c.cell_type == "code")
    assert i == first_code, "the 'parameters' cell must be the first code cell"
    values = {}
    for node in ast.parse(nb.cells[i].source).body:
        assert isinstance(node, ast.Assign) and len(node.targets) == 1 and \
            isinstance(node.targets[0], ast.Name), \
            f"line {node.lineno}: only 'NAME = literal' assignments in the parameters cell"
        values[node.targets[0].id] = ast.literal_eval(node.value)
    return i, values


def inject_parameters(nb, values: dict) -> None:
    """Papermill's injection: a cell tagged ``injected-parameters`` after ``parameters``."""
    i, _ = parameters_cell(nb)
    source = "\n".join(f"{k} = {v!r}" for k, v in values.items())
    cell = nbformat.v4.new_code_cell(source)
    cell.metadata["tags"] = ["injected-parameters"]
    nb.cells.insert(i + 1, cell)


def test_there_are_notebooks():
    names = {p.name for p in NOTEBOOKS}
    assert {"01_contact_and_removal.ipynb", "02_adaptive_impedance.ipynb",
            "03_gravity_compensation.ipynb", "04_grinding_cell.ipynb",
            "05_dynamic_trajectory.ipynb", "06_blade_grinding.ipynb",
            "07_faults.ipynb", "08_controller_comparison.ipynb", "09_sweeps.ipynb",
            "10_contact_pressure.ipynb"} <= names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_committed_without_outputs(path):
    nb = json.loads(path.read_text())
    for cell in nb["cells"]:
        if cell["cell_type"] == "code":
            assert not cell.get("outputs") and cell.get("execution_count") is None


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_parameters_follow_the_convention(path):
    nb = nbformat.read(path, as_version=4)
    i, values = parameters_cell(nb)
    assert values.get("SHORT") is False, "the parameters cell must set SHORT = False"
    lines = [ln for ln in nb.cells[i].source.splitlines() if ln.strip()]
    for ln in lines:
        assert ln.lstrip().startswith("#") or "#" in ln, f"no comment on: {ln}"
    others = [c.source for c in nb.cells[i + 1:] if c.cell_type == "code"]
    for name in values:
        assert not any(f"\n{name} =" in "\n" + s or s.startswith(f"{name} =") for s in others), \
            f"{name} is assigned again after the parameters cell: an override would be lost"
    last = next(c for c in reversed(nb.cells) if c.source.strip())
    assert last.cell_type == "markdown" and "conclusion" in last.source.lower()[:200], \
        "the notebook must end with its conclusion"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs_with_its_short_parameters(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    inject_parameters(nb, SHORT_PARAMETERS)
    # First of all, the kernel must import the drake_grind under test.
    expected = str(Path(drake_grind.__file__).resolve())
    nb.cells.insert(0, nbformat.v4.new_code_cell(
        "import pathlib, drake_grind\n"
        f"assert str(pathlib.Path(drake_grind.__file__).resolve()) == {expected!r}, "
        "drake_grind.__file__"))
    client = NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors
    injected = [c for c in nb.cells if "injected-parameters" in c.metadata.get("tags", [])]
    assert len(injected) == 1 and injected[0].get("execution_count"), "not run"
