"""An env's constructor: the keyword arguments of its ``__init__`` and the values in use, and its
time limit.

The values come from the live env — the attribute an ``__init__`` stored them in (``_<name>`` or
``<name>``), else the spec's kwargs, else the default — so a report says what the env was built
with, not what its documentation says.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import Env

from mjinspect.introspect.limits import limit_steps


@dataclass(frozen=True)
class Kwarg:
    """A constructor parameter, the value in use and the attribute that stores it."""

    name: str
    value: Any  # in use
    attribute: str | None  # the instance attribute that stores it, if any


# Classes whose ``__init__`` parameters are the framework's, not the task's.
_FRAMEWORK_MODULES = ("gymnasium.core", "gymnasium.envs.mujoco.mujoco_env", "gymnasium.utils")


def task_classes(inner: Any) -> list[type]:
    """The classes of the unwrapped env that define an ``__init__`` of the task's own: every
    class of its MRO but ``object``, typing's and Gymnasium's framework classes (``Env``,
    ``MujocoEnv``, ``EzPickle``)."""
    out = []
    for cls in type(inner).__mro__:
        module = getattr(cls, "__module__", "") or ""
        if cls is object or module == "typing" or module.startswith(_FRAMEWORK_MODULES):
            continue
        if "__init__" in vars(cls):
            out.append(cls)
    return out


def constructor_arguments(env: Env) -> dict[str, Kwarg]:
    """Every named ``__init__`` parameter of the env's classes (see `constructor_kwargs`)."""
    inner = env.unwrapped
    spec_kwargs = dict(env.spec.kwargs) if env.spec is not None else {}
    found: dict[str, Kwarg] = {}
    for cls in task_classes(inner):
        for param in inspect.signature(cls.__init__).parameters.values():
            if param.name == "self" or param.name in found:
                continue
            if param.kind in (param.VAR_POSITIONAL, param.VAR_KEYWORD):
                continue
            attribute = next((a for a in (f"_{param.name}", param.name) if a in vars(inner)), None)
            if attribute is not None:
                value = vars(inner)[attribute]
            elif param.name in spec_kwargs:
                value = spec_kwargs[param.name]
            else:
                value = None if param.default is param.empty else param.default
            found[param.name] = Kwarg(param.name, value, attribute)
    return found


def plain(value: Any) -> Any:
    """A constructor value as plain Python, so the report stays JSON-serialisable."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return (list if isinstance(value, list) else tuple)(plain(v) for v in value)
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return f"<{type(value).__name__}>"  # an object (shimmy's dm_control env): named, not dumped


def constructor_kwargs(env: Env) -> dict[str, Any]:
    """The env constructor's keyword arguments and the values in use.

    Args:
        env: any Gymnasium env.

    Returns:
        ``{name: value}`` for every named parameter of the ``__init__`` of the unwrapped env's
        class and its bases (Gymnasium's framework classes such as ``MujocoEnv`` excluded): the
        stored ``_<name>`` attribute if there is one, else ``env.spec.kwargs[name]``, else the
        default; values as plain Python (an object is named by its type).
    """
    return {name: plain(kw.value) for name, kw in constructor_arguments(env).items()}


def max_episode_steps(env: Env) -> int | None:
    """The episode limit: the smallest any layer of ``env`` imposes (its ``TimeLimit``, its own
    step counter, an environment it wraps: `mjinspect.introspect.limits.limit_steps`)."""
    return limit_steps(env)
