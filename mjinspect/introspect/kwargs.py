"""Constructor kwargs a user gives an env id (``--kw name=value``): the values parsed as Python
literals, and the names and types checked against the env class's constructor before it is built.

Every bad kwarg raises ``UserError`` with one line: no ``=`` or no name, a name the constructor
does not take (with the closest it does), a value of the wrong type (with an example).
"""

from __future__ import annotations

import ast
import difflib
import inspect
import types
import typing
from collections.abc import Iterable, Sequence
from typing import Any

from gymnasium.envs.mujoco import MujocoEnv

from mjinspect.errors import UserError

__all__ = ["parse_kwargs", "validate_kwargs"]


def parse_kwargs(items: Iterable[str]) -> dict[str, Any]:
    """Parse ``name=value`` strings; values are Python literals, else plain strings.

    Raises:
        UserError: an item without ``=`` or with an empty name.
    """
    out: dict[str, Any] = {}
    for item in items:
        name, sep, raw = item.partition("=")
        name = name.strip()
        if not sep or not name.isidentifier():
            raise UserError(f"bad --kw '{item}': write name=value, e.g. --kw ctrl_cost_weight=0.1")
        try:
            value = ast.literal_eval(raw.strip())
        except (ValueError, SyntaxError, MemoryError, RecursionError):
            value = raw.strip()
        out[name] = value
    return out


# MujocoEnv arguments that a subclass fills in from its own (xml_file → model_path …).
_SET_BY_SUBCLASS = frozenset({"model_path", "observation_space"})


def _parameters(cls: type) -> dict[str, inspect.Parameter]:
    """Constructor parameters of an env class, following ``**kwargs`` into MujocoEnv."""
    params: dict[str, inspect.Parameter] = {}
    for klass in (cls, MujocoEnv):
        try:
            sig = inspect.signature(klass.__init__)
        except (TypeError, ValueError):
            continue
        for name, p in sig.parameters.items():
            if name == "self" or p.kind in (p.VAR_KEYWORD, p.VAR_POSITIONAL):
                continue
            if klass is MujocoEnv and name in _SET_BY_SUBCLASS:
                continue
            params.setdefault(name, p)
        if not any(p.kind == p.VAR_KEYWORD for p in sig.parameters.values()):
            break
    return params


def _hint_type(cls: type, p: inspect.Parameter) -> Any:
    try:
        hints = typing.get_type_hints(cls.__init__)
    except Exception:  # noqa: BLE001 - unresolvable annotations: fall back to the raw one
        hints = {}
    return hints.get(p.name, p.annotation)


def _type_name(hint: Any) -> str:
    if isinstance(hint, type):
        return hint.__name__
    return str(hint).replace("typing.", "")


def _matches(value: Any, hint: Any) -> bool:
    """Whether ``value`` fits the annotation ``hint`` (numbers widen int → float)."""
    if hint is inspect.Parameter.empty or hint is Any:
        return True
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        return any(_matches(value, a) for a in args)
    if hint is type(None):
        return value is None
    if hint is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if hint is bool:
        return isinstance(value, bool)
    if origin in (tuple, Sequence, list) or hint in (tuple, list):
        if not isinstance(value, (tuple, list)):
            return False
        if origin is tuple and args and args[-1] is not Ellipsis:
            return len(args) == len(value) and all(map(_matches, value, args))
        inner = args[0] if args else Any
        return all(_matches(v, inner) for v in value)
    if origin is dict or hint is dict:
        return isinstance(value, dict)
    if isinstance(hint, type):
        return isinstance(value, hint)
    return True  # an annotation we cannot check (a string, a TypeVar): accept


def validate_kwargs(env_id: str, cls: type, kwargs: dict[str, Any]) -> None:
    """Raise ``UserError`` for an unknown kwarg name or a value of the wrong type."""
    params = _parameters(cls)
    for name, value in kwargs.items():
        if name not in params:
            close = difflib.get_close_matches(name, list(params), n=1)
            hint = f" Did you mean '{close[0]}'?" if close else ""
            raise UserError(
                f"'{env_id}' has no kwarg '{name}'.{hint} Its kwargs: {', '.join(params)}."
            )
        p = params[name]
        hint_t = _hint_type(cls, p)
        if hint_t is inspect.Parameter.empty and p.default is not inspect.Parameter.empty:
            hint_t = type(p.default) if p.default is not None else inspect.Parameter.empty
        if not _matches(value, hint_t):
            raise UserError(
                f"kwarg '{name}' of '{env_id}' expects {_type_name(hint_t)}, got "
                f"{type(value).__name__} {value!r}; e.g. --kw {name}={p.default!r}"
            )
