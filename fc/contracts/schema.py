"""Strict YAML-to-frozen-dataclass loader shared by every config and mission file. Pure.

One loader for the whole project: `from_dict(cls, data)` walks `dataclasses.fields(cls)`, converts each
value to its annotated type, checks the range metadata declared with `num()`, and raises `ConfigError`
naming the file and the dotted key for an unknown key, a missing key, a wrong type or a non-finite or
out-of-range number.

Supported annotations: float, int, bool, str, Literal[...], tuple[float, ...] (any length),
tuple[float, float, float] (fixed length), tuple[Dataclass, ...], nested dataclasses and `X | None`.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")


class ConfigError(ValueError):
    """A config or mission file is wrong; the message names the file and the key."""


def num(default: Any = dataclasses.MISSING, *, lo: float | None = None, hi: float | None = None,
        lo_open: bool = False, unit: str = "", doc: str = "") -> Any:
    """A dataclass field with a numeric range check (closed [lo, hi] unless `lo_open`: (lo, hi])."""
    meta = {"lo": lo, "hi": hi, "lo_open": lo_open, "unit": unit, "doc": doc}
    if default is dataclasses.MISSING:
        return dataclasses.field(metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _where(source: str | None, key: str) -> str:
    key = key or "<root>"
    return f"{source}: {key}" if source else key


def _check_range(value: float, meta: Mapping[str, Any], where: str) -> None:
    lo, hi = meta.get("lo"), meta.get("hi")
    if lo is not None:
        if meta.get("lo_open") and not value > lo:
            raise ConfigError(f"{where}: must be > {lo}, got {value}")
        if not meta.get("lo_open") and value < lo:
            raise ConfigError(f"{where}: must be >= {lo}, got {value}")
    if hi is not None and value > hi:
        raise ConfigError(f"{where}: must be <= {hi}, got {value}")


def _convert(tp: Any, value: Any, key: str, source: str | None, meta: Mapping[str, Any]) -> Any:
    where = _where(source, key)
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            return None
        if len(args) != 1:
            raise ConfigError(f"{where}: unsupported union type")
        return _convert(args[0], value, key, source, meta)
    if origin is typing.Literal:
        allowed = typing.get_args(tp)
        if value not in allowed:
            raise ConfigError(f"{where}: must be one of {', '.join(map(str, allowed))}, got {value!r}")
        return value
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: must be a list, got {type(value).__name__}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f"{key}[{i}]", source, meta) for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{where}: must have {len(args)} elements, got {len(value)}")
        return tuple(_convert(a, v, f"{key}[{i}]", source, meta) for i, (a, v) in enumerate(zip(args, value)))
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value, source=source, prefix=key)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: must be true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: must be an integer, got {value!r}")
        _check_range(value, meta, where)
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: must be a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{where}: must be a finite number, got {value}")
        _check_range(value, meta, where)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: must be a string, got {value!r}")
        return value
    raise ConfigError(f"{where}: unsupported type {tp!r}")


def from_dict(cls: type[T], data: Any, *, source: str | None = None, prefix: str = "") -> T:
    """Build the frozen dataclass `cls` from a mapping; strict (see module docstring)."""
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"{_where(source, prefix)}: must be a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    for k in data:
        if k not in fields:
            name = f"{prefix}.{k}" if prefix else str(k)
            raise ConfigError(f"{_where(source, name)}: unknown key (allowed: {', '.join(fields)})")
    kwargs: dict[str, Any] = {}
    for name, f in fields.items():
        key = f"{prefix}.{name}" if prefix else name
        if name in data:
            kwargs[name] = _convert(hints[name], data[name], key, source, f.metadata)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(f"{_where(source, key)}: missing required key")
    try:
        obj = cls(**kwargs)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(f"{_where(source, prefix)}: {exc}") from exc
    validate = getattr(obj, "validate", None)
    if callable(validate):
        try:
            validate()
        except ConfigError as exc:
            raise ConfigError(f"{_where(source, prefix)}: {exc}") from exc
    return obj


def read_yaml(path: str | Path) -> Any:
    """Read one YAML file; syntax errors become ConfigError naming the file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from exc
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from exc


def load_yaml(cls: type[T], path: str | Path) -> T:
    """Read `path` and build `cls` from it strictly."""
    return from_dict(cls, read_yaml(path), source=str(path))


def deep_merge(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """Recursive dict merge (override wins); used to apply overrides on top of defaults before from_dict."""
    out = dict(base)
    for k, v in override.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = v
    return out
