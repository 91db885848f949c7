"""The env a run trains on: built, its observation made flat where the agent needs it, and the
success rule of its family.

**Observations.** The agents take a 1-D ``Box``. A ``Dict`` of arrays (dm_control through shimmy)
goes through ``gymnasium.wrappers.FlattenObservation``, which concatenates the keys' arrays in the
order of ``space.spaces`` (`gymnasium.spaces.flatten`); the record names the wrapper and that
order with each key's slice (`Flattening`). A Dict holding a camera image (a key named
``pixels``, or an array of at least two dimensions of ``uint8``) is refused in one line naming the
key. A goal Dict (``observation``/``achieved_goal``/``desired_goal`` and a ``compute_reward`` on
the unwrapped env) is kept as it is for an algorithm that trains goal-conditioned
(`AlgoSpec.keeps_goal_dict`: DDPG with HER) and flattened for the others (the tabular agents).

**Success.** The families' catalogue (``mjinspect/data/families.toml`` ``[family.success]``)
names the info key and protocol a family is judged by; `success_rule` turns it into the
`mjinspect.agents.common.SuccessRule` handed to ``train(..., success=rule)``. The rule is a call
argument, not a config field, so no run key changes.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from mjinspect.agents.common import SuccessRule
from mjinspect.bench.errors import BenchError
from mjinspect.errors import UserError

FLATTEN_WRAPPER = "gymnasium.wrappers.FlattenObservation"


@dataclass(frozen=True)
class FlatKey:
    """One key of a flattened Dict: where its values sit in the flat observation."""

    key: str
    shape: tuple[int, ...]
    start: int
    stop: int


@dataclass(frozen=True)
class Flattening:
    """How a Dict observation was made flat: the wrapper and the keys in their flat order."""

    wrapper: str
    keys: tuple[FlatKey, ...]


@dataclass(frozen=True)
class PreparedEnv:
    """A run's env as the agent gets it, with what the record says about it."""

    env: Any
    flattening: Flattening | None
    success: SuccessRule | None


class ImageObservation(BenchError):
    """A Dict observation holding a camera image, which no bundled agent takes."""

    def __init__(self, env_id: str, key: str, shape: tuple[int, ...], dtype: str) -> None:
        self.env_id, self.key = env_id, key
        super().__init__(
            f"{env_id}: observation key '{key}' is a camera image ({dtype} {shape}); the bundled "
            "agents take state vectors only: choose a state-based variant of the task"
        )


def is_goal_dict(env: Any) -> bool:
    """Whether ``env`` is a goal env HER trains (`mjinspect.agents.ddpg.is_goal_env`: a Dict of
    1-D Boxes ``observation``/``achieved_goal``/``desired_goal`` and a ``compute_reward``).
    Franka Kitchen's goals are Dicts of their own: it is flattened instead."""
    from mjinspect.agents.ddpg import is_goal_env

    return is_goal_env(env)


def image_key(space: Any, prefix: str = "") -> tuple[str, tuple[int, ...], str] | None:
    """The first key of a Dict space (nested keys as ``a.b``) that holds a camera image:
    named ``pixels``, or a ``uint8`` Box of at least two dimensions; None if there is none."""
    from gymnasium import spaces

    for key, sub in space.spaces.items():
        name = f"{prefix}{key}"
        if isinstance(sub, spaces.Dict):
            found = image_key(sub, f"{name}.")
            if found is not None:
                return found
            continue
        shape = tuple(getattr(sub, "shape", None) or ())
        dtype = np.dtype(getattr(sub, "dtype", None) or np.float64)
        if key == "pixels" or (dtype == np.uint8 and len(shape) >= 2):
            return name, shape, str(dtype)
    return None


def flat_keys(space: Any, prefix: str = "", start: int = 0) -> list[FlatKey]:
    """Each leaf of a Dict space, in the order `gymnasium.spaces.flatten` concatenates them."""
    from gymnasium import spaces

    out: list[FlatKey] = []
    for key, sub in space.spaces.items():
        if isinstance(sub, spaces.Dict):
            inner = flat_keys(sub, f"{prefix}{key}.", start)
            out.extend(inner)
            start = inner[-1].stop if inner else start
            continue
        size = int(spaces.flatdim(sub))
        out.append(FlatKey(f"{prefix}{key}", tuple(int(n) for n in sub.shape), start, start + size))
        start += size
    return out


def flatten_observation(env: Any, env_id: str, *, keep_goal_dict: bool) -> PreparedEnv:
    """``env`` with its observation as the agent takes it (see the module docstring).

    Raises:
        ImageObservation: a Dict key holds a camera image.
    """
    from gymnasium import spaces
    from gymnasium.wrappers import FlattenObservation

    space = env.observation_space
    if not isinstance(space, spaces.Dict) or (keep_goal_dict and is_goal_dict(env)):
        return PreparedEnv(env, None, None)
    found = image_key(space)
    if found is not None:
        env.close()
        raise ImageObservation(env_id, *found)
    keys = tuple(flat_keys(space))
    return PreparedEnv(FlattenObservation(env), Flattening(FLATTEN_WRAPPER, keys), None)


def success_rule(env: Any, env_id: str) -> SuccessRule | None:
    """The success rule of ``env``'s family (``families.toml``), or None where the family is
    judged by its return alone (Gymnasium MuJoCo, dm_control) or is not known."""
    from mjinspect.bench.success import family_success
    from mjinspect.introspect.families import family_of

    spec = getattr(env, "spec", None)
    family = None if spec is None else family_of(spec)
    rule = None if family is None else family_success(family)
    if rule is None:
        return None
    steps = rule.steps_for(env_id) if rule.protocol == "more_steps_than" else None
    return SuccessRule(rule.key, rule.protocol, steps)  # type: ignore[arg-type]


def make_env(env_id: str, kwargs: Mapping[str, Any]) -> Any:
    """Build the env through `mjinspect.introspect.targets.load_env`, importing the installed
    package that registers the id first (a worker process starts with none imported); failures
    become
    `BenchError`."""
    from mjinspect.introspect.targets import import_claiming_package, load_env

    try:
        import_claiming_package(env_id)
        return load_env(env_id, dict(kwargs))
    except UserError as exc:
        raise BenchError(str(exc)) from None


def prepare_env(
    env_id: str, kwargs: Mapping[str, Any], *, keep_goal_dict: bool = False
) -> PreparedEnv:
    """Build a run's env (`make_env`), flatten its observation where the
    agent needs it, and find its family's success rule.

    Raises:
        BenchError: the env cannot be built, or its observation holds a camera image.
    """
    env = make_env(env_id, kwargs)
    rule = success_rule(env, env_id)
    prepared = flatten_observation(env, env_id, keep_goal_dict=keep_goal_dict)
    return PreparedEnv(prepared.env, prepared.flattening, rule)
