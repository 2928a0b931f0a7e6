"""Dotted keys into a scenario: the type of the value a key names, reading and setting it.

A key is what ``--set`` and ``--vary`` take: ``controller.impedance.b_d``, and into an
existing list item ``environment.x_e_steps[0].value``. Only keys that name one value (a
float, an int, a bool or a string field) are accepted here; an unknown key, or one that
names a mapping or a list, is an error naming it.
"""

from __future__ import annotations

import dataclasses as dc
import re
import types
import typing

__all__ = ["parse_key", "key_type", "key_allows_none", "get_value", "set_value", "set_in_dict",
           "coerce_value"]

_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


def parse_key(key: str) -> list[str | int]:
    """``"a.b[0].c"`` -> ``["a", "b", 0, "c"]``; raises ValueError on a malformed key."""
    parts: list[str | int] = []
    for piece in str(key).strip().split("."):
        m = _PART.match(piece)
        if not m:
            raise ValueError(f"key '{key}' is not a dotted key (like controller.f_d or "
                             "environment.x_e_steps[0].value)")
        parts.append(m.group(1))
        parts += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return parts


def _hints(cls) -> dict:
    return typing.get_type_hints(cls)


def _unwrap_optional(tp):
    """``X | None`` -> ``X`` (a field that may be null takes X's values when set)."""
    args = typing.get_args(tp)
    if type(None) in args and len(args) == 2 and typing.get_origin(tp) in (typing.Union,
                                                                            types.UnionType):
        return next(a for a in args if a is not type(None))
    return tp


def _annotation(schema, key: str):
    """The schema's annotation of the field ``key`` names (``X | None`` kept as it is);
    raises ValueError for an unknown key, or an index or a field where there is none."""
    tp = schema
    where: list[str] = []
    for part in parse_key(key):
        tp = _unwrap_optional(tp)
        if isinstance(part, int):
            if typing.get_origin(tp) is not list:
                raise ValueError(f"key '{key}': '{'.'.join(where)}' is not a list")
            (tp,) = typing.get_args(tp)
            where[-1] += f"[{part}]"
            continue
        if not (isinstance(tp, type) and dc.is_dataclass(tp)):
            raise ValueError(f"key '{key}': '{'.'.join(where)}' is a single value, it has no "
                             f"key '{part}'")
        fields = {f.name for f in dc.fields(tp)}
        if part not in fields:
            here = ".".join(where)
            raise ValueError(f"unknown key '{key}'" + (f" ('{here}' has no '{part}')" if here
                                                       else "")
                             + f"; allowed keys here: {', '.join(sorted(fields))}")
        tp = _hints(tp)[part]
        where.append(part)
    return tp


def key_allows_none(schema, key: str) -> bool:
    """Whether the field ``key`` names may be null (``X | None`` in the schema)."""
    return type(None) in typing.get_args(_annotation(schema, key))


def key_type(schema, key: str) -> type:
    """The type (float, int, bool or str) of the value ``key`` names in the dataclass
    ``schema`` (``X`` of a field that may be null, ``X | None``); list indices are not
    checked against a length here (see :func:`get_value`).

    Raises
    ------
    ValueError
        For an unknown key or one that does not name a single value.
    """
    tp = _unwrap_optional(_annotation(schema, key))
    if tp not in (float, int, bool, str):
        kind = "a list" if typing.get_origin(tp) is list else "a mapping"
        raise ValueError(f"key '{key}' names {kind}, not a single value; name one of its "
                         "values (e.g. environment.x_e_steps[0].value)")
    return tp


def get_value(obj, key: str):
    """The value ``key`` names in the scenario dataclass ``obj``."""
    node = obj
    for part in parse_key(key):
        if isinstance(part, int):
            if part >= len(node):
                raise ValueError(f"key '{key}': the list has {len(node)} item(s), no [{part}]")
            node = node[part]
        else:
            node = getattr(node, part)
    return node


def set_value(obj, key: str, value) -> None:
    """Set the value ``key`` names in the scenario dataclass ``obj`` (in place)."""
    parts = parse_key(key)
    node = obj
    for part in parts[:-1]:
        node = node[part] if isinstance(part, int) else getattr(node, part)
    last = parts[-1]
    if isinstance(last, int):
        node[last] = value
    else:
        setattr(node, last, value)


def set_in_dict(data: dict, key: str, value) -> None:
    """Set ``key`` in a scenario's parsed YAML (a resolved dict: list items must exist)."""
    parts = parse_key(key)
    node = data
    for part in parts[:-1]:
        if isinstance(part, int):
            if not isinstance(node, list) or part >= len(node):
                raise ValueError(f"key '{key}': no list item [{part}] in the scenario")
            node = node[part]
        else:
            nxt = node.get(part)
            if nxt is None:
                nxt = node[part] = {}
            node = nxt
    node[parts[-1]] = value


def coerce_value(key: str, tp: type, value):
    """``value`` as the field's type ``tp`` (an int-valued float for an int, any real
    number for a float); raises ValueError naming the key."""
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()  # a NumPy scalar
    if tp is bool:
        if isinstance(value, bool):
            return value
    elif tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
    elif tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif tp is str:
        if isinstance(value, str):
            return value
    raise ValueError(f"{key}: expected {tp.__name__}, got {value!r}")
