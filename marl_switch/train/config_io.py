"""Frozen dataclass configs to and from JSON, and declared as command-line flags.

Nested dataclasses flatten to dotted names (``env.cube.model``). A config's fields say
everything a flag needs: the type gives the parser and the choices (``Literal``), the
field's docstring gives the help, the default instance gives the default. Values are
checked against the field's type here and against its allowed range by the dataclass
itself; either failure is a ``ConfigError`` whose message names the dotted field.

Why not tyro (CleanRL's choice), measured with tyro 1.0.17 on ``TrainConfig``: its import and
parse are quick (about 45 ms and 60-85 ms), but it refuses the comma-separated values users
type and the docs show (``--network.head-hidden 512,100``; tyro wants ``512 100``), and what
this module does beyond flags would stay anyway: reading config.json files of older versions
(renamed fields, fields added since, ``TrainConfig.upgrade``), ``--config`` files as a base,
the resume check that names each changed field, and refusing the fields a run sets with who
sets them. Declaring the flags is the small part (``add_config_flags``); it stays here.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import functools
import inspect
import itertools
import json
import math
import textwrap
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin

from marl_switch.choices import check_choice

T = TypeVar("T")


class ConfigError(ValueError):
    """A configuration value, file or flag that cannot be used (bad input, not a bug)."""


@functools.cache
def _hints(cls: Any) -> dict[str, Any]:  # Any: functools.cache types its argument as Hashable
    hints = typing.get_type_hints(cls)
    if dataclasses.is_dataclass(cls):  # fields only, not ClassVars such as RENAMED_FIELDS
        return {field.name: hints[field.name] for field in dataclasses.fields(cls)}
    return hints


def renamed_fields(cls: type) -> Mapping[str, str]:
    """Old field name -> new of ``cls`` (its ``RENAMED_FIELDS``), so files written before a rename load."""
    return getattr(cls, "RENAMED_FIELDS", {})


def added_fields(cls: type) -> Mapping[str, Any]:
    """Field -> the value that runs had before ``cls`` had the field (its ``ADDED_FIELDS``)."""
    return getattr(cls, "ADDED_FIELDS", {})


def _completed(cls: type, data: Mapping[str, Any]) -> Mapping[str, Any]:
    """A section saved before fields were added: every other field given, the added ones missing.

    Such a section is a whole config.json written by an older version, so the missing fields
    take the value that version ran with (``ADDED_FIELDS``), not today's default. A partial
    section (a user's override file) keeps today's defaults for what it omits.
    """
    added = added_fields(cls)
    if not added:
        return data
    names = {field.name for field in dataclasses.fields(cls)}
    missing = names - set(data)
    if not missing or not missing <= set(added):
        return data
    return {**data, **{name: added[name] for name in missing}}


def _renamed(cls: type, data: Mapping[str, Any], where: str) -> Mapping[str, Any]:
    """``data`` with ``cls``'s old field names replaced by the new ones; both at once is refused."""
    renames = renamed_fields(cls)
    if not any(old in data for old in renames):
        return data
    updated = dict(data)
    for old, new in renames.items():
        if old in updated:
            if new in updated:
                raise ConfigError(f"{where}{old} is the old name of {where}{new}; give only {where}{new}")
            updated[new] = updated.pop(old)
    return updated


@functools.cache
def field_docs(cls: type) -> dict[str, str]:
    """Each field's docstring (the string literal right below it in the class body), as one line."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
        for statement, following in itertools.pairwise(body):
            if (
                isinstance(statement, ast.AnnAssign)
                and isinstance(statement.target, ast.Name)
                and isinstance(following, ast.Expr)
                and isinstance(following.value, ast.Constant)
                and isinstance(following.value.value, str)
            ):
                docs[statement.target.id] = " ".join(following.value.value.split())
    return docs


def to_dict(config: Any) -> dict[str, Any]:
    """A JSON-ready dict (tuples become lists)."""
    result: dict[str, Any] = {}
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        if dataclasses.is_dataclass(value):
            result[field.name] = to_dict(value)
        elif isinstance(value, tuple):
            result[field.name] = [to_dict(item) if dataclasses.is_dataclass(item) else item for item in value]
        else:
            result[field.name] = value
    return result


def _check_scalar(kind: Any, value: Any, where: str) -> Any:
    """``value`` as the annotated type, or a ``ConfigError`` naming the field."""
    origin = get_origin(kind)
    if origin is Literal:
        try:
            check_choice(where, value, kind)
        except ValueError as error:
            raise ConfigError(str(error)) from None
        return value
    if dataclasses.is_dataclass(kind):  # an entry of a tuple of configs (SimConfig.cameras)
        return _built(kind, value, where)  # type: ignore[arg-type]
    if origin in (types.UnionType, typing.Union):
        options = [arg for arg in get_args(kind) if arg is not type(None)]
        if value is None and type(None) in get_args(kind):
            return None
        if all(dataclasses.is_dataclass(option) for option in options):
            if isinstance(value, tuple(options)):  # already built (an ADDED_FIELDS default)
                return value
            return _built(_tagged_member(options, value, where), value, where)
        return _check_scalar(options[0], value, where)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{where} must be a list, got {value!r}")
        args = get_args(kind)
        item_kinds = [args[0]] * len(value) if len(args) == 2 and args[1] is Ellipsis else list(args)
        if len(item_kinds) != len(value):
            raise ConfigError(f"{where} must have {len(item_kinds)} entries, got {len(value)}: {value!r}")
        return tuple(
            _check_scalar(k, v, f"{where}[{i}]") for i, (k, v) in enumerate(zip(item_kinds, value, strict=True))
        )
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where} must be true or false, got {value!r}")
        return value
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where} must be an integer, got {value!r}")
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{where} must be a number, got {value!r}")
        return float(value)
    if kind is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where} must be a string, got {value!r}")
        return value
    raise TypeError(f"{where}: unsupported config type {kind!r}")


def from_dict(cls: type[T], data: Mapping[str, Any], where: str = "", base: T | None = None) -> T:
    """Build ``cls`` from a (JSON) dict; missing fields keep the values of ``base`` (default: ``cls()``).

    A nested section keeps the enclosing default's values for the fields it omits, so
    ``{"env": {"max_cycles": 5}}`` changes only that field of a ``TrainConfig``'s env.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where or cls.__name__} must be a mapping of fields, got {data!r}")
    upgrade = getattr(cls, "upgrade", None)
    if upgrade is not None:  # files of older versions, in this version's terms (TrainConfig.upgrade)
        data = upgrade(data)
    data = _completed(cls, _renamed(cls, data, where))
    hints = _hints(typing.cast(Any, cls))
    names = {field.name for field in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(
            f"unknown field(s) {[where + name for name in unknown]} for {cls.__name__}; valid: {sorted(names)}"
        )
    start = base if base is not None else cls()
    values = {}
    for name, value in data.items():
        kind = hints[name]
        dotted = f"{where}{name}"
        if dataclasses.is_dataclass(kind):
            values[name] = from_dict(kind, value, f"{dotted}.", getattr(start, name))  # type: ignore[arg-type]
        else:
            values[name] = _check_scalar(kind, value, dotted)
    return _replaced(start, values)


def _tagged_member(options: list[Any], value: Any, where: str) -> Any:
    """The member of a union of config classes that an entry names by its tag: the first field
    all the members share whose default differs from member to member (``mount`` for cameras)."""
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where} must be a mapping of fields, got {value!r}")
    defaults = [{f.name: f.default for f in dataclasses.fields(option)} for option in options]
    tag = next(
        (
            name
            for name in defaults[0]
            if all(name in d for d in defaults) and len({repr(d[name]) for d in defaults}) == len(options)
        ),
        None,
    )
    if tag is None:
        raise TypeError(f"{where}: the config classes {options} share no field that tells them apart")
    tags = {d[tag]: option for d, option in zip(defaults, options, strict=True)}
    if value.get(tag) not in tags:
        raise ConfigError(f"{where}.{tag} must be one of {sorted(map(str, tags))}, got {value.get(tag)!r}")
    return tags[value[tag]]


def _built(cls: type[T], value: Any, where: str) -> T:
    """A config of ``cls`` from a mapping that gives every field without a default (or ``value``
    itself when it is one already)."""
    if isinstance(value, cls):
        return value
    if not isinstance(value, Mapping):
        raise ConfigError(f"{where} must be a mapping of fields, got {value!r}")
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]
    required = [f.name for f in fields if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    missing = [name for name in required if name not in value]
    if missing:
        raise ConfigError(f"{where} ({cls.__name__}) needs the field(s) {missing}, got {dict(value)!r}")
    names = {f.name for f in fields}
    unknown = sorted(set(value) - names)
    if unknown:
        raise ConfigError(f"unknown field(s) {unknown} in {where} ({cls.__name__}); valid: {sorted(names)}")
    hints = _hints(typing.cast(Any, cls))
    values = {name: _check_scalar(hints[name], item, f"{where}.{name}") for name, item in value.items()}
    try:
        return cls(**values)
    except (TypeError, ValueError) as error:
        raise ConfigError(f"{where}: {error}") from error


def _replaced(config: T, changes: Mapping[str, Any]) -> T:
    """``dataclasses.replace``, its validation failures as ``ConfigError``."""
    try:
        return dataclasses.replace(config, **changes)  # type: ignore[type-var]
    except ConfigError:
        raise
    except ValueError as error:
        raise ConfigError(str(error)) from error


def save_json(config: Any) -> str:
    return json.dumps(to_dict(config), indent=2, sort_keys=True) + "\n"


def load_json(cls: type[T], path: Path) -> T:
    """A config from a JSON file; a missing, unreadable or invalid file is a ``ConfigError`` naming it."""
    try:
        data = json.loads(path.read_text())
    except OSError as error:
        raise ConfigError(f"cannot read config file {path}: {error.strerror or error}") from error
    except json.JSONDecodeError as error:
        raise ConfigError(f"config file {path} is not valid JSON: {error}") from error
    try:
        return from_dict(cls, data)
    except ConfigError as error:
        raise ConfigError(f"config file {path}: {error}") from error


def flat_fields(cls: type, prefix: str = "") -> list[tuple[str, Any]]:
    """(dotted name, type) of every leaf field, nested dataclasses expanded."""
    leaves: list[tuple[str, Any]] = []
    for name, kind in _hints(cls).items():
        if dataclasses.is_dataclass(kind):
            leaves.extend(flat_fields(kind, f"{prefix}{name}."))  # type: ignore[arg-type]
        else:
            leaves.append((f"{prefix}{name}", kind))
    return leaves


def field_doc(cls: type, dotted: str) -> str:
    """The docstring of the leaf field ``dotted`` of ``cls`` (empty when it has none)."""
    *parents, leaf = dotted.split(".")
    owner = cls
    for parent in parents:
        owner = _hints(owner)[parent]
    return field_docs(owner).get(leaf, "")


def parse_text(kind: Any, text: str, where: str) -> Any:
    """A command-line string as a value of ``kind``: JSON, a bare word, or a comma list for tuples."""
    origin = get_origin(kind)
    value: Any
    if kind is str or (origin is Literal and all(isinstance(a, str) for a in get_args(kind))):
        value = text
    else:
        try:
            value = json.loads(text)
        except json.JSONDecodeError:
            value = text
        if origin is tuple and isinstance(value, str | int | float):
            parts = [part.strip() for part in str(value).split(",") if part.strip()]
            try:
                value = [json.loads(part) for part in parts]
            except json.JSONDecodeError:
                raise ConfigError(f"{where} must be comma-separated numbers or a JSON list, got {text!r}") from None
    if kind is float and isinstance(value, int):
        value = float(value)
    if kind is float and isinstance(value, str) and value.lower() in ("inf", "infinity"):
        value = math.inf  # as Python's float() reads it (JSON's own spelling is Infinity)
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
    return _replaced(config, changes)


def config_differences(
    before: Mapping[str, Any], after: Mapping[str, Any], labels: tuple[str, str], prefix: str = ""
) -> list[str]:
    """'dotted: LABEL0 a vs LABEL1 b' for every leaf whose value differs between two config dicts."""
    differences = []
    for key in sorted(set(before) | set(after)):
        a, b = before.get(key), after.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            differences += config_differences(a, b, labels, f"{prefix}{key}.")
        elif a != b:
            differences.append(f"{prefix}{key}: {labels[0]} {a!r} vs {labels[1]} {b!r}")
    return differences


# -- command-line flags -----------------------------------------------------------------------
def _metavar(kind: Any) -> str | None:
    origin = get_origin(kind)
    if origin is Literal:
        return None  # argparse shows the choices
    if origin in (types.UnionType, typing.Union):
        return _metavar(next(arg for arg in get_args(kind) if arg is not type(None)))
    if origin is tuple:
        args = get_args(kind)
        if _holds_configs(kind):
            return "JSON"
        if len(args) == 2 and args[1] is Ellipsis:
            item = _metavar(args[0]) or "VALUE"
            return f"{item}[,{item}...]"
        return ",".join(_metavar(arg) or "VALUE" for arg in args)
    return {bool: "{true,false}", int: "INT", float: "FLOAT", str: "TEXT"}.get(kind, "VALUE")


def _holds_configs(kind: Any) -> bool:
    """Whether ``kind`` is a tuple of config dataclasses (or of a union of them): a JSON list on the command line."""
    args = [arg for arg in get_args(kind) if arg is not Ellipsis]
    members = [member for arg in args for member in (get_args(arg) or (arg,))]
    return get_origin(kind) is tuple and bool(members) and all(dataclasses.is_dataclass(m) for m in members)


def _show_default(value: Any) -> str:
    if isinstance(value, list) and any(isinstance(item, dict) for item in value):
        return json.dumps(value)
    if isinstance(value, list):
        return ",".join(str(item) for item in value)
    return json.dumps(value) if isinstance(value, bool) else str(value)


@dataclass(frozen=True, kw_only=True)
class ConfigFlags:
    """The flags ``add_config_flags`` declared: dotted field name -> its type."""

    kinds: dict[str, Any]

    def overrides(self, args: argparse.Namespace) -> dict[str, Any]:
        """The typed values of the config flags given on the command line (dotted name -> value)."""
        return {dotted: getattr(args, dotted) for dotted in self.kinds if getattr(args, dotted) is not None}


def add_config_flags(parser: argparse.ArgumentParser, cls: type, *, title: str) -> ConfigFlags:
    """One flag per leaf field of ``cls``: ``--section.field-name`` (underscores also accepted).

    Help comes from the field's docstring, choices from its ``Literal`` type, the default
    from ``cls()``; a value is parsed (and type-checked) by ``parse_text`` for that field.
    """
    group = parser.add_argument_group(title)
    defaults = to_dict(cls())
    kinds: dict[str, Any] = {}
    set_by_the_run: Mapping[str, str] = getattr(cls, "FIELDS_SET_BY_THE_RUN", {})
    for dotted, kind in flat_fields(cls):
        if dotted in set_by_the_run:  # no flag: say who sets it, instead of argparse's "unrecognized"
            add_dashed_flag(
                group,
                f"--{dotted.replace('_', '-')}",
                dest=dotted,
                type=_refusal(
                    f"--{dotted.replace('_', '-')} is not a choice: a run sets it from {set_by_the_run[dotted]}"
                ),
                default=None,
                help=argparse.SUPPRESS,
            )
            continue
        default: Any = defaults
        for part in dotted.split("."):
            default = default[part]
        dashed = f"--{dotted.replace('_', '-')}"
        doc = field_doc(cls, dotted).replace("``", "'")
        choices = list(get_args(kind)) if get_origin(kind) is Literal else None
        add_dashed_flag(
            group,
            dashed,
            dest=dotted,
            type=_flag_parser(kind, dashed),
            choices=choices,
            default=None,
            metavar=_metavar(kind),
            help=f"{doc} (default: {_show_default(default)})".replace("%", "%%"),
        )
        for old in _old_names(cls, dotted):  # a field's name before a rename still works, unlisted
            add_dashed_flag(
                group,
                f"--{old.replace('_', '-')}",
                dest=dotted,
                type=_flag_parser(kind, dashed),
                choices=choices,
                default=None,
                help=argparse.SUPPRESS,
            )
        kinds[dotted] = kind
    return ConfigFlags(kinds=kinds)


def _old_names(cls: type, dotted: str) -> list[str]:
    """The dotted names ``dotted`` had before its field was renamed (``RENAMED_FIELDS`` of its owner)."""
    *parents, leaf = dotted.split(".")
    owner = cls
    for parent in parents:
        owner = _hints(owner)[parent]
    stem = "".join(f"{parent}." for parent in parents)
    return [stem + old for old, new in renamed_fields(owner).items() if new == leaf]


def add_dashed_flag(parser: argparse.ArgumentParser | argparse._ArgumentGroup, dashed: str, **options: Any) -> None:
    """A ``--dashed-flag``, also accepted as ``--dashed_flag`` (listed once in ``--help``)."""
    action = parser.add_argument(dashed, **options)
    underscored = "--" + dashed.removeprefix("--").replace("-", "_")
    if underscored != dashed:
        alias = {key: value for key, value in options.items() if key != "metavar"}
        parser.add_argument(underscored, **{**alias, "dest": action.dest, "help": argparse.SUPPRESS})


def _refusal(message: str) -> Any:
    def refuse(text: str) -> Any:
        raise argparse.ArgumentTypeError(message)

    return refuse


def _flag_parser(kind: Any, flag: str) -> Any:
    def parse(text: str) -> Any:
        try:
            return parse_text(kind, text, flag)
        except ConfigError as error:
            raise argparse.ArgumentTypeError(str(error).removeprefix(f"{flag} ")) from None

    return parse
