"""What an env's ``step()`` and ``reset()`` change besides ``MjData``: `snapshot`, `put_back`.

A probe that steps or resets an env in place changes its attributes too: episode counters
(Gymnasium's ``TimeLimit._elapsed_steps``, Meta-World's ``curr_path_length``), the previous
observation an env stacks (``_prev_obs``), goals, random generators, wrapper flags. `snapshot`
records the instance attributes of the wrappers, of ``env.unwrapped`` and of the objects held
two levels below it (a maze's ``point_env``, shimmy's dm_control ``_env`` and its task), and
`put_back` sets every one back: the same objects (no copy is put in their place), with the
contents of number arrays, lists, deques, dicts and sets written back into them, the states of
``numpy`` generators set back, and attributes the probe added removed. ``MjModel``, ``MjData``
(saved by `mjinspect.introspect.state`), modules, functions and classes are held by reference
and not entered. NumPy's legacy global generator is saved and set back as well.
"""

from __future__ import annotations

import collections
import contextlib
import copy
import types
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

__all__ = ["EnvSnapshot", "put_back", "snapshot"]

_DEPTH = 2  # object levels below env.unwrapped whose attributes are recorded
_OPAQUE = (
    types.ModuleType,
    types.FunctionType,
    types.MethodType,
    types.BuiltinFunctionType,
    type,
    mujoco.MjModel,
    mujoco.MjData,
)


@dataclass(frozen=True)
class _Attr:
    value: Any  # the object the attribute held
    contents: Any  # a copy of its contents (None: held by reference only)


@dataclass(frozen=True)
class EnvSnapshot:
    """What `snapshot` recorded: per object (by id), the object and its attributes."""

    objects: tuple[tuple[Any, dict[str, _Attr]], ...]
    global_random: Any


def _contents(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.copy()
    if isinstance(value, np.random.Generator):
        return copy.deepcopy(value.bit_generator.state)
    if isinstance(value, np.random.RandomState):
        return value.get_state()
    if isinstance(value, list | dict | set | collections.deque):
        with contextlib.suppress(Exception):
            return copy.deepcopy(value)
    return None


def _restore_contents(value: Any, contents: Any) -> None:
    if contents is None:
        return
    with contextlib.suppress(Exception):
        if isinstance(value, np.ndarray):
            if value.flags.writeable and value.shape == contents.shape:
                value[...] = contents
        elif isinstance(value, np.random.Generator):
            value.bit_generator.state = contents
        elif isinstance(value, np.random.RandomState):
            value.set_state(contents)
        elif isinstance(value, list):
            value[:] = contents
        elif isinstance(value, collections.deque):
            value.clear()
            value.extend(contents)
        elif isinstance(value, dict | set):
            value.clear()
            value.update(contents)


def _held(obj: Any) -> dict[str, Any] | None:
    try:
        attrs = vars(obj)
    except TypeError:
        return None
    return attrs if isinstance(attrs, dict) else None


def _chain(env: Any) -> list[Any]:
    """The wrappers from ``env`` in, then ``env.unwrapped``."""
    out, layer = [], env
    while layer is not None and not any(layer is o for o in out):
        out.append(layer)
        layer = getattr(layer, "env", None)
    root = getattr(env, "unwrapped", env)
    if not any(root is o for o in out):
        out.append(root)
    return out


def snapshot(env: Any) -> EnvSnapshot:
    """Record the attributes of ``env``'s wrappers, ``env.unwrapped`` and what it holds."""
    seen: set[int] = set()
    objects: list[tuple[Any, dict[str, _Attr]]] = []
    root = getattr(env, "unwrapped", env)
    frontier = [(obj, 0 if obj is root else -1) for obj in _chain(env)]
    while frontier:
        obj, depth = frontier.pop()
        attrs = _held(obj)
        if id(obj) in seen or attrs is None or isinstance(obj, _OPAQUE):
            continue
        seen.add(id(obj))
        recorded = {name: _Attr(v, _contents(v)) for name, v in list(attrs.items())}
        objects.append((obj, recorded))
        if 0 <= depth < _DEPTH:
            for v in list(attrs.values()):
                if not isinstance(v, (*_OPAQUE, np.ndarray)) and _held(v) is not None:
                    frontier.append((v, depth + 1))
    return EnvSnapshot(tuple(objects), np.random.get_state())


def put_back(saved: EnvSnapshot) -> None:
    """Set every attribute `snapshot` recorded back (see the module docstring)."""
    for obj, recorded in saved.objects:
        attrs = _held(obj)
        if attrs is None:
            continue
        for name in [n for n in attrs if n not in recorded]:
            with contextlib.suppress(Exception):
                delattr(obj, name)
        for name, attr in recorded.items():
            if attrs.get(name, _MISSING) is not attr.value:
                with contextlib.suppress(Exception):
                    attrs[name] = attr.value
            _restore_contents(attr.value, attr.contents)
    np.random.set_state(saved.global_random)


_MISSING = object()
