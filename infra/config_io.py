"""Frozen dataclass configurations to and from JSON-compatible dicts (one way, for every config)."""

from __future__ import annotations

import dataclasses
import json
import typing
from typing import Any, TypeVar

T = TypeVar("T")


def to_dict(config: Any) -> Any:
    """A JSON-compatible copy of a (nested) dataclass; tuples become lists."""
    if dataclasses.is_dataclass(config):
        return {f.name: to_dict(getattr(config, f.name)) for f in dataclasses.fields(config)}
    if isinstance(config, (tuple, list)):
        return [to_dict(v) for v in config]
    if isinstance(config, dict):
        return {k: to_dict(v) for k, v in config.items()}
    return config


def _convert(tp: Any, value: Any) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value)
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v) for v in value)
        return tuple(_convert(a, v) for a, v in zip(args, value, strict=True))
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        if value is None:
            return None
        for arg in typing.get_args(tp):
            if arg is not type(None):
                return _convert(arg, value)
    return value


def from_dict(cls: type[T], data: dict) -> T:
    """Rebuild a dataclass ``cls`` from :func:`to_dict`'s output; unknown keys are an error."""
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(data) - names
    if unknown:
        raise ValueError(
            f"unknown configuration keys for {cls.__name__}: {', '.join(sorted(unknown))}"
        )
    return cls(**{k: _convert(hints[k], v) for k, v in data.items()})


def to_json(config: Any) -> str:
    """Canonical JSON (sorted keys), so equal configurations give equal text."""
    return json.dumps(to_dict(config), sort_keys=True)
