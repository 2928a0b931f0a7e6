"""Scenarios: typed dataclasses loaded from YAML with pydrake's ``yaml_load_typed``.

A scenario is named by a shipped name (``drake-grind show position-step``) or a
path to a YAML file. Keys not in the schema and values of the wrong type are
rejected with a message naming the key (``controller.impedance.k_dd``), before
``yaml_load_typed`` builds the dataclass. Overrides use dotted keys,
``controller.f_d=8``.
"""

from __future__ import annotations

import dataclasses as dc
import re
import types
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from drake_grind.config import ArmScenario, JobScenario, LineScenario

__all__ = [
    "ScenarioError",
    "shipped_scenarios",
    "load_scenario",
    "scenario_from_dict",
    "scenario_to_yaml",
    "scenario_kind",
    "apply_overrides",
    "scenario_warnings",
]

_HERE = Path(__file__).parent

#: The schema for each scenario ``kind`` (the YAML's optional top-level ``kind`` key).
SCHEMAS: dict[str, type] = {"line": LineScenario, "arm": ArmScenario, "job": JobScenario}


class _Loader(yaml.SafeLoader):
    """YAML 1.2 floats: ``1e6``, ``1.5e7`` and ``1e-3`` are numbers (PyYAML's YAML 1.1
    resolver wants a dot and a sign: ``1.0e+6``)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                    |[-+]?\.(?:inf|Inf|INF)
                    |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."))


def _mapping_without_duplicates(loader, node, deep=False):
    """A mapping whose keys are unique (YAML says they must be; PyYAML keeps the last)."""
    seen = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key '{key}' (first at line {seen[key] + 1})",
                key_node.start_mark)
        seen[key] = key_node.start_mark.line
    return loader.construct_mapping(node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                        _mapping_without_duplicates)


def _load_yaml(text: str):
    return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)


def _yaml_error(label: str, e: yaml.YAMLError) -> str:
    """One line: the file, the line and column, and what is wrong."""
    mark = getattr(e, "problem_mark", None)
    where = f" line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    problem = getattr(e, "problem", None) or str(e).splitlines()[0]
    context = getattr(e, "context", None)
    return f"{label}:{where}: not valid YAML: {problem}" + (f" ({context})" if context else "")


class ScenarioError(ValueError):
    """A scenario could not be found, parsed or validated; the message names the key."""


def shipped_scenarios() -> dict[str, Path]:
    """Names and files of the scenarios shipped with the package."""
    return {p.stem: p for p in sorted(_HERE.glob("*.yaml"))}


def _type_name(tp) -> str:
    return getattr(tp, "__name__", str(tp))


def _check_node(value, tp, path: str) -> None:
    """Check ``value`` (parsed YAML) against the annotation ``tp``; raise ScenarioError."""
    where = path or "<top level>"
    if dc.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ScenarioError(f"{where}: expected a mapping of {_type_name(tp)} fields, "
                                f"got {type(value).__name__} {value!r}")
        hints = typing.get_type_hints(tp)
        fields = {f.name for f in dc.fields(tp)}
        for key, sub in value.items():
            sub_path = f"{path}.{key}" if path else str(key)
            if key not in fields:
                raise ScenarioError(f"unknown key '{sub_path}'; allowed keys here: "
                                    f"{', '.join(sorted(fields))}")
            _check_node(sub, hints[key], sub_path)
        return
    origin = typing.get_origin(tp)
    if origin in (list, typing.List):  # noqa: UP006
        (item_tp,) = typing.get_args(tp)
        if not isinstance(value, list):
            raise ScenarioError(f"{where}: expected a list, got {value!r}")
        for i, item in enumerate(value):
            _check_node(item, item_tp, f"{path}[{i}]")
        return
    if origin in (typing.Union, types.UnionType):
        errors = []
        for alt in typing.get_args(tp):
            if alt is type(None):
                if value is None:
                    return
                continue  # only null matches None (not any value)
            try:
                _check_node(value, alt, path)
                return
            except ScenarioError as e:
                errors.append(str(e))
        raise ScenarioError(errors[0])
    if tp is bool:
        ok = isinstance(value, bool)
    elif tp is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif tp is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif tp is str:
        ok = isinstance(value, str)
    else:
        ok = True
    if not ok:
        raise ScenarioError(f"{where}: expected {_type_name(tp)}, got {value!r}")


def _read_yaml(source: str) -> tuple[dict, str]:
    """Read a shipped name or a YAML path into a dict; return (data, label)."""
    shipped = shipped_scenarios()
    if source in shipped:
        path = shipped[source]
    else:
        path = Path(source)
        if not path.is_file():
            raise ScenarioError(f"no scenario named '{source}' and no such file; shipped "
                                f"scenarios: {', '.join(shipped) or '(none)'}")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{path}: not a text file (not UTF-8 at byte {e.start}); a "
                            "scenario is a YAML text file") from None
    except OSError as e:
        raise ScenarioError(f"{path}: cannot be read ({e.strerror})") from None
    try:
        data = _load_yaml(text) or {}
    except yaml.YAMLError as e:
        raise ScenarioError(_yaml_error(str(path), e)) from None
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: the top level must be a mapping of keys")
    if source not in shipped and "name" not in data:
        # a user's file without a name is named after the file (its output folder too)
        data = {"name": path.stem, **data}
    return data, str(path)


def scenario_from_dict(data: dict, label: str = "scenario"):
    """Build and validate the scenario dataclass from parsed YAML.

    Raises
    ------
    ScenarioError
        On an unknown ``kind``, an unknown key, a wrong type, or a value out of
        range; the message names the key.
    """
    data = dict(data)
    kind = data.pop("kind", "line")
    if kind not in SCHEMAS:
        raise ScenarioError(f"{label}: unknown kind '{kind}'; known kinds: "
                            f"{', '.join(SCHEMAS)}")
    schema = SCHEMAS[kind]
    try:
        _check_node(data, schema, "")
    except ScenarioError as e:
        raise ScenarioError(f"{label}: {e}") from None
    scenario = yaml_load_typed(schema=schema, data=yaml.safe_dump(data))
    try:
        scenario.validate()
    except ValueError as e:
        raise ScenarioError(f"{label}: {e}") from None
    return scenario


def _parse_override(item: str) -> tuple[list[str], object]:
    if "=" not in item:
        raise ScenarioError(f"override '{item}' must look like dotted.key=value")
    key, text = item.split("=", 1)
    keys = key.strip().split(".")
    if not all(keys):
        raise ScenarioError(f"override '{item}': empty key")
    try:
        value = _load_yaml(text)
    except yaml.YAMLError as e:
        raise ScenarioError(_yaml_error(f"override '{item}'", e)) from None
    return keys, value


def apply_overrides(data: dict, overrides) -> dict:
    """Apply ``dotted.key=value`` strings to parsed YAML (values parsed as YAML scalars)."""
    for item in overrides or ():
        keys, value = _parse_override(item)
        node = data
        for k in keys[:-1]:
            nxt = node.get(k)
            if nxt is None:
                nxt = node[k] = {}
            if not isinstance(nxt, dict):
                raise ScenarioError(f"override '{item}': '{k}' is not a mapping")
            node = nxt
        node[keys[-1]] = value
    return data


def _resolved_dict(scenario) -> dict:
    return yaml.safe_load(yaml_dump_typed(scenario))


def load_scenario(source: str, overrides=None):
    """Load a scenario by shipped name or YAML path, with optional dotted overrides.

    The file is merged onto the schema's defaults, so a file lists only what
    differs from them; ``drake-grind show`` prints the fully resolved result.

    Parameters
    ----------
    source : str
        A shipped name (see :func:`shipped_scenarios`) or a path to a YAML file.
    overrides : list of str, optional
        ``dotted.key=value`` items applied after the file, e.g. ``controller.f_d=8``.
    """
    data, label = _read_yaml(source)
    kind = data.get("kind", "line")
    if kind in SCHEMAS:
        # Resolve the file first so that overrides of list items and of keys the
        # file leaves out land on the defaults.
        base = scenario_from_dict(data, label)
        if not overrides:
            return base
        resolved = _resolved_dict(base)
        if "kind" in data:
            resolved["kind"] = kind
        apply_overrides(resolved, overrides)
        return scenario_from_dict(resolved, f"{label} (with --set)")
    return scenario_from_dict(data, label)


def scenario_kind(scenario) -> str:
    """The ``kind`` key of a scenario dataclass."""
    for kind, schema in SCHEMAS.items():
        if isinstance(scenario, schema):
            return kind
    raise ScenarioError(f"not a scenario: {type(scenario).__name__}")


def scenario_to_yaml(scenario) -> str:
    """The fully resolved scenario as YAML (every key a user can ``--set``)."""
    text = yaml_dump_typed(scenario)
    kind = scenario_kind(scenario)
    return text if kind == "line" else f"kind: {kind}\n{text}"


def scenario_warnings(scenario) -> list[str]:
    """What a scenario asks for that will not behave: an environment stiffer than the
    discrete law's stability limit (EQUATIONS.md 4.2; computed with one sample of loop
    delay, so through the arm the margin is smaller still). One line each."""
    from drake_grind.models.impedance import (
        corrected_stability_limit,
        printed_eq38_stability_limit,
    )

    c = scenario.controller
    imp = c.impedance
    if c.discretisation == "corrected":
        limit = corrected_stability_limit(imp.m_d, imp.b_d, imp.k_d, c.period)
        law = "corrected_stability_limit"
    else:
        limit = printed_eq38_stability_limit(imp.m_d, imp.b_d, imp.k_d)
        law = "printed_eq38_stability_limit"
    kind = scenario_kind(scenario)
    env = (scenario.environment if kind == "line" else scenario.surface if kind == "arm"
           else scenario.workpiece)
    where = {"line": "environment", "arm": "surface", "job": "workpiece"}[kind]
    values = [(f"{where}.k_e", env.k_e)]
    values += [(f"{where}.k_e_steps[{i}]", s.value)
               for i, s in enumerate(getattr(env, "k_e_steps", []))]
    values += [(f"faults[{i}] (stiffness x{f.factor:g})", env.k_e * f.factor)
               for i, f in enumerate(scenario.faults) if f.kind == "stiffness_step"]
    return [f"{name} = {k:.4g} N/m is above the {c.discretisation} law's stability limit "
            f"{limit:.4g} N/m ({law}): the loop will not settle"
            for name, k in values if k > limit]
