"""The package's layers: each folder imports only the folders below it, never a private name
of another folder (the design's models -> systems -> line / cell -> job -> cli)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "drake_grind"

#: Rank of each layer; a module may import from its own layer or a lower one. The
#: top-level modules beside the folders are shared infrastructure: the typed
#: configuration and its YAML loader (config, scenarios, validation), the run loop and
#: its helpers (running, signal_spool, parallel), the metrics and the plots of results
#: (metrics, plotting); analysis and the CLI sit on top.
RANK = {
    "validation": 0, "config": 0, "scenarios": 1, "scenario_keys": 1,
    "models": 1,
    "running": 2, "signal_spool": 2, "parallel": 2, "metrics": 2, "plotting": 2,
    "results": 2, "outputs": 2, "tables": 2, "systems": 2,
    "line": 3, "cell": 3,
    "analysis": 4, "job": 4,
    "faults": 5, "sweep": 5, "controller_comparison": 5, "io": 5, "replay": 5,
    "cli": 6, "__main__": 7,
}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _imports(path: Path):
    """(imported module, imported names) of every ``drake_grind`` import in a file."""
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and \
                node.module.startswith("drake_grind"):
            yield node.module, [a.name for a in node.names], node.lineno
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("drake_grind"):
                    yield a.name, [], node.lineno


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    return ".".join(rel.parts).removesuffix(".__init__")


FILES = sorted(PACKAGE.rglob("*.py"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_follow_the_layers(path):
    me = _module_name(path)
    mine = _layer(me)
    if mine == "__init__":
        return
    for module, _names, line in _imports(path):
        theirs = _layer(module)
        if theirs == "__init__":
            continue
        assert theirs in RANK and mine in RANK, f"{me}: unknown layer of {module}"
        assert RANK[theirs] <= RANK[mine], (
            f"{me}:{line} imports {module}: layer '{theirs}' (rank {RANK[theirs]}) is above "
            f"'{mine}' (rank {RANK[mine]})")


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_private_name_crosses_a_folder(path):
    me = _module_name(path)
    for module, names, line in _imports(path):
        same_folder = _layer(module) == _layer(me)
        private_module = any(p.startswith("_") for p in module.split(".")[1:])
        assert same_folder or not private_module, \
            f"{me}:{line} imports the private module {module} of another folder"
        if not same_folder:
            bad = [n for n in names if n.startswith("_") and not n.endswith("__")]
            assert not bad, f"{me}:{line} imports private {bad} from {module}"


def test_every_system_lives_in_systems_one_a_file():
    """A LeafSystem subclass is defined only under systems/, in a file named after it."""
    found = {}
    for path in FILES:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef):
                bases = {getattr(b, "id", getattr(b, "attr", "")) for b in node.bases}
                bases |= {getattr(getattr(b, "value", None), "id", "") for b in node.bases}
                if bases & {"LeafSystem", "LeafSystem_"}:
                    found.setdefault(path.relative_to(PACKAGE).as_posix(), []).append(node.name)
    assert found, "no LeafSystem found: the scan is broken"
    for rel, classes in found.items():
        assert rel.startswith("systems/"), f"{classes} defined outside systems/: {rel}"
    named = {"adaptive_impedance", "environment_spring", "robot_position_loop", "ft_sensor",
             "gravity_compensator", "environment_spring_3d", "tool_axis_target",
             "robot_interface", "trajectory_manager", "material_removal"}
    assert named <= {Path(r).stem for r in found}
