"""Generic TOML-to-frozen-dataclass loading with key-naming error messages.

One boundary for every scenario type (the ropeway scenario and the cable-way
parameters): tables map to dataclasses, unknown keys and wrong types are
collected as problems that name the dotted key, and ``--set`` overrides are
applied before anything is built.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import re
import tomllib
import types
import typing
from pathlib import Path
from typing import Any

from ropeway_spec.errors import ScenarioError


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file; every file-system, encoding or syntax fault becomes a one-line ScenarioError.

    The message names the path and the problem (missing, a directory,
    unreadable, not UTF-8, malformed TOML).
    """
    try:
        with open(path, "rb") as handle:
            return tomllib.loads(handle.read().decode("utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"scenario file {path} does not exist") from None
    except IsADirectoryError:
        raise ScenarioError(f"scenario file {path}: is a directory, not a TOML file") from None
    except PermissionError:
        raise ScenarioError(f"scenario file {path}: not readable (permission denied)") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"scenario file {path}: not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise ScenarioError(f"scenario file {path}: cannot be read ({exc.strerror or exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: malformed TOML: {exc}") from None


def parse_override(text: str) -> tuple[list[str], Any]:
    """Split ``a.b=VALUE`` into its key path and a TOML-typed value.

    VALUE is read as a TOML value (numbers, booleans, arrays, quoted
    strings); anything that is not valid TOML is taken as a bare string, so
    ``--set support.type=fixed`` works without quotes.
    """
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key or any(not part for part in key.split(".")):
        raise ScenarioError(f"--set {text!r}: expected KEY=VALUE with a dotted key")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return key.split("."), value


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Return a copy of ``data`` with every ``KEY=VALUE`` override applied."""
    merged = _deep_copy(data)
    for text in overrides:
        path, value = parse_override(text)
        try:
            set_dotted(merged, path, value)
        except ValueError as exc:
            raise ScenarioError(f"--set {text!r}: {exc}") from None
    return merged


def set_dotted(data: dict[str, Any], path: list[str], value: Any) -> None:
    """Set ``data[path[0]][path[1]]... = value`` in place, making missing tables.

    A part ``name[i]`` addresses table i (0-based) of an array of tables (``support[1].pivot``,
    ``support.level[0].mass``); a plain name that holds an array of tables is refused.
    """
    node = data
    for part in path[:-1]:
        name, index = _indexed(part)
        child = node.setdefault(name, {}) if index is None else node.get(name)
        if index is not None:
            child = _item(name, child, index)
        elif isinstance(child, list):
            raise ValueError(f"{name} is an array of tables; address one as {name}[i] (0-based)")
        if not isinstance(child, dict):
            raise ValueError(f"{part} is not a table")
        node = child
    name, index = _indexed(path[-1])
    if index is None:
        node[name] = value
        return
    items = node.get(name)
    _item(name, items, index)
    assert isinstance(items, list), "checked by _item"
    items[index] = value


def _indexed(part: str) -> tuple[str, int | None]:
    """``name[i]`` -> (name, i); a plain name -> (name, None)."""
    match = re.fullmatch(r"(.+)\[(\d+)\]", part)
    return (match.group(1), int(match.group(2))) if match else (part, None)


def _item(name: str, items: Any, index: int) -> Any:
    """Element ``index`` of the array ``items`` under ``name``, or ValueError naming what is there."""
    if not isinstance(items, list):
        raise ValueError(f"{name}[{index}]: {name} is not an array")
    if index >= len(items):
        raise ValueError(f"{name}[{index}]: {name} has {len(items)} entries (0-based index)")
    return items[index]


def _deep_copy(data: Any) -> Any:
    """A copy of nested tables and arrays (overrides must not reach the caller's data)."""
    if isinstance(data, dict):
        return {k: _deep_copy(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_deep_copy(v) for v in data]
    return data


def build(cls: type, table: Any, prefix: str, problems: list[str]) -> Any:
    """Build dataclass ``cls`` from a TOML table, appending problems.

    Nested dataclass fields are built from sub-tables. Fields missing from the
    table take their defaults. Returns an instance even when problems were
    found (with defaults in place of bad values) so that all problems of a
    file are reported at once.
    """
    if not isinstance(table, dict):
        problems.append(f"{prefix or 'scenario'}: expected a table")
        table = {}
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    for key in table:
        if key not in names:
            problems.append(f"{_join(prefix, key)}: unknown key")
    values = {}
    for fld in dataclasses.fields(cls):
        if fld.name not in table:
            continue
        key = _join(prefix, fld.name)
        hint = hints[fld.name]
        if dataclasses.is_dataclass(hint):
            values[fld.name] = build(typing.cast(type, hint), table[fld.name], key, problems)
            continue
        converted = _convert(hint, table[fld.name], key, problems)
        if converted is not _BAD:
            values[fld.name] = converted
    return cls(**values)


_BAD = object()


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def _convert(hint: Any, value: Any, key: str, problems: list[str]) -> Any:
    """Check ``value`` against a field's annotation; return it in canonical form."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None:  # only plain data (a resolved scenario) holds None
            return None
        return _convert(options[0], value, key, problems)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            problems.append(f"{key}: expected an array, got {_kind(value)}")
            return _BAD
        item_hint = typing.get_args(hint)[0]
        if dataclasses.is_dataclass(item_hint):  # an array of tables
            return tuple(
                build(typing.cast(type, item_hint), item, f"{key}[{i}]", problems) for i, item in enumerate(value)
            )
        items = [_convert(item_hint, item, f"{key}[{i}]", problems) for i, item in enumerate(value)]
        return _BAD if any(item is _BAD for item in items) else tuple(items)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            problems.append(f"{key}: expected a number, got {_kind(value)}")
            return _BAD
        if not math.isfinite(value):
            problems.append(f"{key}: must be finite, got {value}")
            return _BAD
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            problems.append(f"{key}: expected an integer, got {_kind(value)}")
            return _BAD
        return value
    if hint is bool:
        if not isinstance(value, bool):
            problems.append(f"{key}: expected true or false, got {_kind(value)}")
            return _BAD
        return value
    if hint is str:
        if not isinstance(value, str):
            problems.append(f"{key}: expected a string, got {_kind(value)}")
            return _BAD
        return value
    raise TypeError(f"unsupported field type {hint!r} for {key}")


def _kind(value: Any) -> str:
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    return f"{type(value).__name__} {value!r}"


def fail_if(problems: list[str], source: str) -> None:
    """Raise one ScenarioError listing every problem on one line."""
    if problems:
        raise ScenarioError(f"{source}: " + "; ".join(problems))


def data_hash(data: dict[str, Any]) -> str:
    """SHA-256 (first 16 hex digits) of plain data in canonical JSON."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def positive(key: str, value: float | None) -> list[str]:
    """A problem unless ``value`` > 0."""
    return [] if value is not None and value > 0 else [f"{key}: must be > 0, got {value}"]


def non_negative(key: str, value: float) -> list[str]:
    """A problem unless ``value`` >= 0."""
    return [] if value >= 0 else [f"{key}: must be >= 0, got {value}"]


def one_of(key: str, value: str, options: tuple[str, ...]) -> list[str]:
    """A problem unless ``value`` is one of ``options``."""
    return [] if value in options else [f"{key}: must be one of {', '.join(options)}; got {value!r}"]
