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
from gymnasium.envs.mujoco import MujocoEnv
from gymnasium.wrappers import TimeLimit


def unwrapped_mujoco_env(env: Env) -> MujocoEnv:
    """The ``MujocoEnv`` under ``env``'s wrappers; raises ``TypeError`` for any other env."""
    inner = env.unwrapped
    if not isinstance(inner, MujocoEnv):
        raise TypeError(
            "env must be a Gymnasium env whose unwrapped env is a "
            f"gymnasium.envs.mujoco.MujocoEnv, got {type(inner).__name__}"
        )
    return inner


@dataclass(frozen=True)
class Kwarg:
    """A constructor parameter, the value in use and the attribute that stores it."""

    name: str
    value: Any  # in use
    attribute: str | None  # the instance attribute that stores it, if any


def constructor_arguments(env: Env) -> dict[str, Kwarg]:
    """Every named ``__init__`` parameter of the env's classes (see `constructor_kwargs`)."""
    inner = unwrapped_mujoco_env(env)
    spec_kwargs = dict(env.spec.kwargs) if env.spec is not None else {}
    found: dict[str, Kwarg] = {}
    for cls in type(inner).__mro__:
        if cls is MujocoEnv or not issubclass(cls, MujocoEnv) or "__init__" not in vars(cls):
            continue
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
    return value


def constructor_kwargs(env: Env) -> dict[str, Any]:
    """The env constructor's keyword arguments and the values in use.

    Args:
        env: a Gymnasium env whose unwrapped env is a ``MujocoEnv``.

    Returns:
        ``{name: value}`` for every named parameter of the ``__init__`` of the unwrapped env's
        class and its ``MujocoEnv``-subclass bases (``MujocoEnv``'s own parameters excluded): the
        stored ``_<name>`` attribute if there is one, else ``env.spec.kwargs[name]``, else the
        default.

    Raises:
        TypeError: the unwrapped env is not a ``MujocoEnv``.
    """
    return {name: kw.value for name, kw in constructor_arguments(env).items()}


def max_episode_steps(env: Env) -> int | None:
    """The time limit: ``env.spec.max_episode_steps``, else the first ``TimeLimit`` wrapper's."""
    if env.spec is not None and env.spec.max_episode_steps is not None:
        return int(env.spec.max_episode_steps)
    layer: Any = env
    while layer is not None:
        if isinstance(layer, TimeLimit):
            return int(layer._max_episode_steps)
        layer = getattr(layer, "env", None)
    return None
