"""Every notebook runs top to bottom (short mode), and is committed without outputs."""

import json
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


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
def test_notebook_runs(path, tmp_path):
    nb = nbformat.read(path, as_version=4)
    # Short runs under test: a notebook that defines SHORT gets it overridden
    # right after the cell that sets it.
    where = next((i + 1 for i, c in enumerate(nb.cells)
                  if c.cell_type == "code" and "SHORT =" in c.source), 0)
    nb.cells.insert(where, nbformat.v4.new_code_cell("SHORT = True"))
    client = NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors
