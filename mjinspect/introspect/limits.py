"""The episode step limits an env imposes, read from every layer that imposes one and confirmed.

An episode can be cut short by any layer of a live env: Gymnasium's ``TimeLimit`` wrapper
(``_max_episode_steps``, from ``spec.max_episode_steps``), the env's own step counter
(``max_path_length``, the convention Meta-World and garage-style envs truncate at; a
``max_episode_steps`` or ``_max_episode_steps`` an env keeps itself), or an environment wrapped
inside it (shimmy's dm_control env holds a dm_control ``Environment`` whose ``_step_limit`` is
its time limit over its control timestep; a composer ``Environment`` keeps ``_time_limit`` in
seconds and ``control_timestep()``). The layers are the objects reachable from the env through
``env`` and ``_env`` attributes; no env id or class is named.

Each limit read is confirmed by intervention (`episode_limits`): set alone to a few steps, it
must end the next episode there, truncated and not terminated, while every other layer keeps its
own; then it is put back. `with_rollout` holds each limit against the episode lengths the
describe rollout measured, and `effective_steps` is the one an episode runs into: a limit read
but neither confirmed nor borne out (an attribute the env keeps and never counts against) is
named, and does not decide.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from mjinspect.introspect.report import EpisodeLimit

__all__ = ["effective_steps", "episode_limits", "limit_steps", "read_limits", "with_rollout"]

STEP_ATTRIBUTES = ("_max_episode_steps", "max_episode_steps", "max_path_length", "_step_limit")
"""Attributes that count an episode's steps, where a layer keeps one (the conventions above)."""

TIME_ATTRIBUTE = "_time_limit"
"""An episode's limit in seconds, read with its layer's ``control_timestep()``."""

_PROBE_STEPS = 3
"""The limit each candidate is set to when it is confirmed."""

_DEPTH = 8


@dataclass
class _Candidate:
    """One limit read from one layer: how many steps, and how to set it to ``n`` steps."""

    layer: Any
    attribute: str
    steps: int
    source: str
    set_steps: Callable[[int], Any]  # the value that limits the episode to n steps


def _layers(env: Any) -> Iterator[Any]:
    """The env, its wrappers and the environments they hold (``env``/``_env``), once each."""
    seen: set[int] = set()
    todo = [(env, 0)]
    while todo:
        obj, depth = todo.pop(0)
        if obj is None or id(obj) in seen or depth > _DEPTH:
            continue
        seen.add(id(obj))
        yield obj
        for name in ("env", "_env"):
            with contextlib.suppress(Exception):
                inner = _own(obj, name)
                if inner is not None and not isinstance(inner, (int, float, str)):
                    todo.append((inner, depth + 1))


def _own(obj: Any, name: str) -> Any:
    """``obj.name`` where the object or its class defines it (no wrapper forwarding)."""
    if name in getattr(obj, "__dict__", {}) or any(name in vars(c) for c in type(obj).__mro__):
        value = getattr(obj, name)
        return None if callable(value) and not isinstance(value, gym.Env) else value
    return None


def _name(layer: Any, attribute: str) -> str:
    cls = type(layer)
    return f"{cls.__module__}.{cls.__qualname__}.{attribute}"


def _step_candidate(layer: Any, attribute: str) -> _Candidate | None:
    value = _own(layer, attribute)
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        return None
    value = float(value)
    if not math.isfinite(value) or value <= 0:
        return None
    kind = type(_own(layer, attribute))
    # an episode ends at the first step count >= the limit
    return _Candidate(layer, attribute, math.ceil(value), _name(layer, attribute), kind)


def _time_candidate(layer: Any) -> _Candidate | None:
    value = _own(layer, TIME_ATTRIBUTE)
    timestep = getattr(layer, "control_timestep", None)
    if not isinstance(value, (int, float)) or not callable(timestep):
        return None
    try:
        dt = float(timestep())
    except Exception:  # noqa: BLE001 - the layer's own method
        return None
    if not math.isfinite(float(value)) or value <= 0 or dt <= 0:
        return None
    steps = math.ceil(float(value) / dt - 1e-9)
    source = f"{_name(layer, TIME_ATTRIBUTE)} / control_timestep() ({value:g} s / {dt:g} s)"
    # ends when the physics time reaches the limit: half a step before the n-th
    return _Candidate(layer, TIME_ATTRIBUTE, steps, source, lambda n: (n - 0.5) * dt)


def read_limits(env: Any) -> list[_Candidate]:
    """Every episode limit a layer of ``env`` keeps (see the module docstring), outermost first."""
    out = []
    for layer in _layers(env):
        for attribute in STEP_ATTRIBUTES:
            found = _step_candidate(layer, attribute)
            if found is not None:
                out.append(found)
        found = _time_candidate(layer)
        if found is not None:
            out.append(found)
    return out


def limit_steps(env: Any) -> int | None:
    """The smallest episode limit any layer of ``env`` keeps, read without stepping; None: none."""
    steps = [c.steps for c in read_limits(env)]
    return min(steps) if steps else None


def _action(space: gym.Space, seed: int) -> Any:
    if isinstance(space, gym.spaces.Box):
        mid = np.zeros(space.shape)
        return np.clip(mid, space.low, space.high).astype(space.dtype)
    space.seed(seed)
    return space.sample()


def _ends_at(env: gym.Env, c: _Candidate, seed: int) -> bool:
    """Whether ``c`` set alone to `_PROBE_STEPS` truncates the next episode at that step."""
    old = getattr(c.layer, c.attribute)
    action = _action(env.action_space, seed)
    try:
        setattr(c.layer, c.attribute, c.set_steps(_PROBE_STEPS))
        env.reset(seed=seed)
        for t in range(1, _PROBE_STEPS + 2):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                return bool(truncated) and not terminated and t == _PROBE_STEPS
        return False
    finally:
        setattr(c.layer, c.attribute, old)


def episode_limits(env: gym.Env, *, seed: int = 0) -> tuple[EpisodeLimit, ...]:
    """The episode limits of ``env``'s layers, each confirmed by intervention.

    Each limit is set alone to a few steps, the env reset with ``seed`` and stepped with the
    midpoint action: it is ``confirmed`` when the episode ends at that step, truncated and not
    terminated. It is then put back and the env reset with ``seed``. Never raises for the
    env's sake: a limit whose probe raised is reported unconfirmed.

    Returns:
        One `EpisodeLimit` per limit read, outermost layer first.
    """
    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the env's own warnings on its first steps
        for c in read_limits(env):
            try:
                confirmed = _ends_at(env, c, seed)
            except Exception:  # noqa: BLE001 - the env's own code under probing
                confirmed = False
            out.append(EpisodeLimit(source=c.source, steps=c.steps, confirmed=confirmed))
        if out:
            with contextlib.suppress(Exception):
                env.reset(seed=seed)
    return tuple(out)


def with_rollout(
    limits: Sequence[EpisodeLimit], episode_lengths: Sequence[int]
) -> tuple[EpisodeLimit, ...]:
    """``limits`` with the rollout episodes that ended after exactly their steps, and those
    that lasted longer (a limit they contradict)."""
    return tuple(
        dataclasses.replace(
            x,
            ended_there=sum(n == x.steps for n in episode_lengths),
            longer=sum(n > x.steps for n in episode_lengths),
        )
        for x in limits
    )


def effective_steps(limits: Sequence[EpisodeLimit]) -> int | None:
    """The limit an episode runs into: the smallest confirmed one; without any, the smallest
    that no rollout episode outlasted; None when there is neither."""
    confirmed = [x.steps for x in limits if x.confirmed]
    if confirmed:
        return min(confirmed)
    standing = [x.steps for x in limits if not x.longer]
    return min(standing) if standing else None
