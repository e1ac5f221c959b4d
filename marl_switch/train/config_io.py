"""Frozen dataclass configs to and from JSON, and from ``--section.field value`` flags.

Nested dataclasses flatten to dotted names (``env.cube.model``). Values are checked
against the field's type here and against its allowed range by the dataclass itself,
so a bad value fails with a message that names the dotted field.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import types
import typing
from collections.abc import Mapping
from typing import Any, Literal, TypeVar, get_args, get_origin

T = TypeVar("T")


@functools.cache
def _cached_hints(cls: Any) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def _hints(cls: type) -> dict[str, Any]:
    return _cached_hints(cls)


def to_dict(config: Any) -> dict[str, Any]:
    """A JSON-ready dict (tuples become lists)."""
    result: dict[str, Any] = {}
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        if dataclasses.is_dataclass(value):
            result[field.name] = to_dict(value)
        elif isinstance(value, tuple):
            result[field.name] = list(value)
        else:
            result[field.name] = value
    return result


def _check_scalar(kind: Any, value: Any, where: str) -> Any:
    """``value`` as the annotated type, or a TypeError naming the field."""
    origin = get_origin(kind)
    if origin is Literal:
        if value not in get_args(kind):
            raise ValueError(f"{where} must be one of {get_args(kind)}, got {value!r}")
        return value
    if origin in (types.UnionType, typing.Union):
        options = [arg for arg in get_args(kind) if arg is not type(None)]
        if value is None and type(None) in get_args(kind):
            return None
        return _check_scalar(options[0], value, where)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise TypeError(f"{where} must be a list, got {value!r}")
        args = get_args(kind)
        item_kinds = [args[0]] * len(value) if len(args) == 2 and args[1] is Ellipsis else list(args)
        if len(item_kinds) != len(value):
            raise ValueError(f"{where} must have {len(item_kinds)} entries, got {len(value)}: {value!r}")
        return tuple(
            _check_scalar(k, v, f"{where}[{i}]") for i, (k, v) in enumerate(zip(item_kinds, value, strict=True))
        )
    if kind is bool:
        if not isinstance(value, bool):
            raise TypeError(f"{where} must be true or false, got {value!r}")
        return value
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise TypeError(f"{where} must be an integer, got {value!r}")
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise TypeError(f"{where} must be a number, got {value!r}")
        return float(value)
    if kind is str:
        if not isinstance(value, str):
            raise TypeError(f"{where} must be a string, got {value!r}")
        return value
    raise TypeError(f"{where}: unsupported config type {kind!r}")


def from_dict(cls: type[T], data: Mapping[str, Any], where: str = "") -> T:
    """Build ``cls`` from a (JSON) dict; missing fields keep their defaults."""
    if not isinstance(data, Mapping):
        raise TypeError(f"{where or cls.__name__} must be a mapping of fields, got {data!r}")
    hints = _hints(cls)
    names = {field.name for field in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - names)
    if unknown:
        raise ValueError(
            f"unknown field(s) {[where + name for name in unknown]} for {cls.__name__}; valid: {sorted(names)}"
        )
    values = {}
    for name, value in data.items():
        kind = hints[name]
        dotted = f"{where}{name}"
        if dataclasses.is_dataclass(kind):
            values[name] = from_dict(kind, value, f"{dotted}.")  # type: ignore[arg-type]
        else:
            values[name] = _check_scalar(kind, value, dotted)
    return cls(**values)


def save_json(config: Any) -> str:
    return json.dumps(to_dict(config), indent=2, sort_keys=True) + "\n"


def flat_fields(cls: type, prefix: str = "") -> list[tuple[str, Any]]:
    """(dotted name, type) of every leaf field, nested dataclasses expanded."""
    leaves: list[tuple[str, Any]] = []
    for name, kind in _hints(cls).items():
        if dataclasses.is_dataclass(kind):
            leaves.extend(flat_fields(kind, f"{prefix}{name}."))  # type: ignore[arg-type]
        else:
            leaves.append((f"{prefix}{name}", kind))
    return leaves


def parse_text(kind: Any, text: str, where: str) -> Any:
    """A command-line string as a value of ``kind`` (JSON, or a bare word / comma list)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError:
        value = text
    origin = get_origin(kind)
    if origin is tuple and isinstance(value, str | int | float):
        value = [json.loads(part) for part in str(value).split(",") if part.strip()]
    if kind is str or (origin is Literal and all(isinstance(a, str) for a in get_args(kind))):
        value = text
    if kind is float and isinstance(value, int):
        value = float(value)
    return _check_scalar(kind, value, where)


def apply_overrides(config: T, overrides: Mapping[str, Any]) -> T:
    """A copy of ``config`` with dotted fields replaced (values already typed)."""
    nested: dict[str, Any] = {}
    for dotted, value in overrides.items():
        head, _, rest = dotted.partition(".")
        if rest:
            nested.setdefault(head, {})[rest] = value
        else:
            nested[head] = value
    changes = {}
    for name, value in nested.items():
        current = getattr(config, name)
        changes[name] = apply_overrides(current, value) if isinstance(value, dict) else value
    return dataclasses.replace(config, **changes)  # type: ignore[type-var]
