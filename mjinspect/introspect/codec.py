"""The JSON codec of the report dataclasses: `to_jsonable` writes any of them as plain JSON data,
`from_jsonable` reads it back into the dataclass, checking its shape field by field.

NaN is written as null and infinities as ``"inf"``/``"-inf"``, so the text is valid JSON; numpy
arrays and scalars become lists and numbers; an enum member is its value. Reading follows each
field's type hint (unions, tuples, lists, dicts, enums, nested dataclasses).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from enum import Enum
from typing import Any, TypeVar

__all__ = ["from_jsonable", "to_jsonable"]

_T = TypeVar("_T")


def _clean(value: Any) -> Any:
    if isinstance(value, float):
        if math.isnan(value):
            return None
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _clean(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if hasattr(value, "tolist") and callable(value.tolist):  # numpy arrays and scalars
        return _clean(value.tolist())
    if value is None or isinstance(value, (str, int, bool)):
        return value
    return repr(value)  # anything else a constructor may hold: shown, not serialised


def to_jsonable(value: Any) -> Any:
    """Plain JSON data (dicts, lists, numbers, strings) for any report dataclass."""
    return _clean(value)


def _float(value: Any) -> float:
    if value is None:  # JSON has no nan: `_clean` wrote it as null
        return math.nan
    if value in ("inf", "-inf"):
        return float(value)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    raise TypeError(f"expected a number, got {value!r}")


def _decode(hint: Any, value: Any) -> Any:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in (a for a in args if a is not type(None)):
            try:
                return _decode(arg, value)
            except (TypeError, ValueError, KeyError) as exc:
                errors.append(str(exc))
        raise TypeError(f"{value!r} matches none of {hint}: {'; '.join(errors)}")
    if hint is Any or hint is object:
        return value
    if hint is float:
        return _float(value)
    if hint is bool or hint is int or hint is str:
        if not isinstance(value, hint) or (hint is int and isinstance(value, bool)):
            raise TypeError(f"expected {hint.__name__}, got {value!r}")
        return value
    if isinstance(hint, type) and issubclass(hint, Enum):
        return hint(value)
    if origin is tuple:
        if not isinstance(value, list):
            raise TypeError(f"expected an array, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_decode(args[0], v) for v in value)
        if len(args) != len(value):
            raise TypeError(f"expected {len(args)} items, got {len(value)}")
        return tuple(_decode(a, v) for a, v in zip(args, value, strict=True))
    if origin is list:
        if not isinstance(value, list):
            raise TypeError(f"expected an array, got {value!r}")
        return [_decode(args[0], v) if args else v for v in value]
    if origin is dict or hint is dict:
        if not isinstance(value, dict):
            raise TypeError(f"expected an object, got {value!r}")
        if len(args) == 2:
            return {k: _decode(args[1], v) for k, v in value.items()}
        return dict(value)
    if dataclasses.is_dataclass(hint):
        return from_jsonable(hint, value)
    raise TypeError(f"cannot decode {hint!r}")


@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def from_jsonable(cls: type[_T], data: Any) -> _T:
    """The report dataclass ``cls`` from the JSON data `to_jsonable` made of one (its inverse,
    except that a nan in a field that may also be None reads back as None).

    Raises:
        TypeError: ``data`` does not have the shape of ``cls``.
    """
    if not isinstance(data, dict):
        raise TypeError(f"{cls.__name__}: expected an object, got {type(data).__name__}")
    hints = _hints(cls)
    kwargs = {}
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        if f.name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise TypeError(f"{cls.__name__}: missing field {f.name!r}")
            continue
        try:
            kwargs[f.name] = _decode(hints[f.name], data[f.name])
        except (TypeError, ValueError) as exc:
            raise TypeError(f"{cls.__name__}.{f.name}: {exc}") from None
    unknown = set(data) - {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    if unknown:
        raise TypeError(f"{cls.__name__}: unknown fields {sorted(unknown)}")
    return cls(**kwargs)
