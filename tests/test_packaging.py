"""What a non-editable install carries: every package folder, the scenarios and the models."""

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_the_package_list_names_every_package_folder():
    folders = {".".join(p.parent.relative_to(ROOT).parts)
               for p in (ROOT / "drake_grind").rglob("__init__.py")}
    listed = set(CONFIG["packages"])
    assert folders <= listed, f"not listed in pyproject.toml: {sorted(folders - listed)}"
    assert listed - folders == {"drake_grind.urdf"}


def test_the_models_are_installed_inside_the_package():
    assert CONFIG["package-dir"]["drake_grind.urdf"] == "urdf"
    patterns = CONFIG["package-data"]["drake_grind.urdf"]
    models = ROOT / "urdf"
    shipped = {p.relative_to(models).as_posix() for p in models.rglob("*") if p.is_file()}
    matched = {s for s in shipped if any(Path(s).match(pat) for pat in patterns)}
    assert "package.xml" in matched and "kr16/kr16.urdf" in matched
    assert matched == shipped, f"model files the wheel would leave out: {shipped - matched}"
