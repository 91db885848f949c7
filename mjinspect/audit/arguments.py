"""Whether a documented argument reaches the env: decided by trying it.

An argument the task's own ``__init__`` signatures do not name may still be taken: by
``gymnasium.make`` itself (``max_episode_steps``, ``disable_env_checker`` …), or by the
constructor's ``**kwargs``, forwarded to a parent or to the framework's env class. `Acceptance`
says which: a name in ``gymnasium.make``'s signature is taken (its default is the spec's
attribute of that name, when the spec has one); any other name is passed, with its documented
value, to ``gymnasium.make`` on the live id, and a ``TypeError`` naming it is the constructor's
refusal, quoted as the measured truth.

`make_measure` builds the env under a set of arguments the prose names ("In this case, the
observation space will be a `Box(…, (107,), …)`") and reads the sizes of its spaces
(`Measured`), so that a size said under those arguments is judged against the env they make;
for a goal env it also measures how ``compute_terminated`` depends on the goal distance there,
for a termination threshold said under them ("If the task is set not to be continuing …").
"""

from __future__ import annotations

import contextlib
import inspect
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Acceptance:
    """What passing one argument did."""

    taken: bool | None  # True: accepted; False: refused (a TypeError naming it); None: unknown
    by: str  # "gymnasium.make", "the constructor", or why it is unknown
    error: str | None = None  # the TypeError's text when refused
    default: Any = None  # gymnasium.make's default for it (from the spec), when known
    has_default: bool = False


Probe = Callable[[str, Any], Acceptance]


@dataclass(frozen=True)
class Measured:
    """The sizes of the spaces of the env made under some arguments, or why they are unknown."""

    observation: dict[str | None, int] | None  # None → the Box's size; else per Dict key
    action: int | None
    why: str | None = None  # why the env could not be made (sizes are then None)
    refused: str | None = None  # the argument a TypeError named, when the constructor refused
    termination: Any = None  # compute_terminated's GoalShape under them (a goal env's), or None


Measure = Callable[[Mapping[str, Any]], Measured]


def _make_parameters() -> dict[str, inspect.Parameter]:
    import gymnasium

    params = inspect.signature(gymnasium.make).parameters
    return {
        n: p
        for n, p in params.items()
        if n != "id" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
    }


def make_probe(env_id: str) -> Probe:
    """The probe of ``env_id``'s arguments (envs it makes are closed at once)."""
    from gymnasium.envs.registration import registry

    spec = registry.get(env_id)
    made: dict[tuple[str, str], Acceptance] = {}

    def probe(name: str, value: Any) -> Acceptance:
        if name in _make_parameters():
            has = spec is not None and hasattr(spec, name)
            return Acceptance(True, "gymnasium.make", None, getattr(spec, name, None), has)
        key = (name, repr(value))
        if key not in made:
            made[key] = _try(env_id, name, value)
        return made[key]

    return probe


def _try(env_id: str, name: str, value: Any) -> Acceptance:
    import gymnasium

    env = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            env = gymnasium.make(env_id, **{name: value})
    except TypeError as exc:
        text = str(exc).split(" was raised from the environment creator")[0]
        if "multiple values for" in text:  # the constructor sets it itself: no unknown name
            return Acceptance(None, f"the constructor passes it itself: TypeError: {text}")
        if name in text:
            return Acceptance(False, "the constructor", f"TypeError: {text}")
        return Acceptance(None, f"passing it raised TypeError: {exc}")
    except Exception as exc:  # noqa: BLE001 - any other failure leaves the question open
        return Acceptance(None, f"passing it raised {type(exc).__name__}: {exc}")
    finally:
        if env is not None:
            with contextlib.suppress(Exception):  # closing is best effort
                env.close()
    return Acceptance(True, "the constructor (through **kwargs)")


def _sizes(space: Any) -> dict[str | None, int]:
    from gymnasium import spaces

    if isinstance(space, spaces.Dict):
        return {str(k): int(spaces.flatdim(v)) for k, v in space.spaces.items()}
    return {None: int(spaces.flatdim(space))}


def _ends(env: Any) -> Any:
    """How the goal env's termination depends on the goal distance (`termination_shape`), or
    None (not a goal env, or probing it failed)."""
    from mjinspect.introspect.reward.goal import termination_shape

    try:
        return termination_shape(env)
    except Exception:  # noqa: BLE001 - an env that cannot be probed leaves it unknown
        return None


def make_measure(env_id: str) -> Measure:
    """The sizes of ``env_id``'s spaces under extra arguments (each set built once; the env
    is closed at once): a refusal (a ``TypeError`` naming one of them) and any other failure
    leave the sizes unknown and say why."""
    made: dict[str, Measured] = {}

    def measure(kwargs: Mapping[str, Any]) -> Measured:
        key = repr(sorted(kwargs.items()))
        if key not in made:
            made[key] = _build(env_id, dict(kwargs))
        return made[key]

    return measure


def _build(env_id: str, kwargs: dict[str, Any]) -> Measured:
    import gymnasium

    env = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            env = gymnasium.make(env_id, **kwargs)
            action = sum(_sizes(env.action_space).values())
            return Measured(_sizes(env.observation_space), action, termination=_ends(env))
    except TypeError as exc:
        text = str(exc).split(" was raised from the environment creator")[0]
        named = next((n for n in kwargs if n in text), None)
        named = None if "multiple values for" in text else named
        return Measured(None, None, f"TypeError: {text}", named)
    except Exception as exc:  # noqa: BLE001 - any other failure leaves the sizes unknown
        return Measured(None, None, f"making it raised {type(exc).__name__}: {exc}")
    finally:
        if env is not None:
            with contextlib.suppress(Exception):  # closing is best effort
                env.close()
