"""Finding the MuJoCo physics inside any Gymnasium env, and the function that observes it.

Envs keep their ``MjModel``/``MjData`` in different places: Gymnasium's ``MujocoEnv`` and
Gymnasium-Robotics' ``MujocoRobotEnv`` as ``model``/``data``, the Maze envs inside a ``MujocoEnv``
they hold (``point_env``, ``ant_env``), shimmy's dm_control envs behind a dm_control ``Physics``
(whose ``model.ptr``/``data.ptr`` are the structs). `find_physics` searches the unwrapped env and
the objects it holds, breadth first, for a model and data of the same model, and names the path
where it found them; no class is named here.

`find_observer` then picks the function that returns the env's observation for the current
``MjData`` without advancing it: the env's own ``_get_obs()``, an outer ``_get_obs(inner_obs)``
fed by the inner env's ``_get_obs()``, a dm_control task's ``get_observation(physics)``, or a
dm_control composer environment's observation updater (``update()``, ``get_observation()``). Its
result is flattened per key (`ObsKeys`): a ``Box`` observation is one key named ``None``; a
``Dict`` observation (nested too) has one key per leaf, ``"observation"``, ``"a/b"`` …, in the
observation space's order.

`count_substeps` measures how one ``env.step`` advances the physics, by counting the MuJoCo step
calls it makes (``mj_step`` with its ``nstep``, ``mj_step1``/``mj_step2`` pairs).
"""

from __future__ import annotations

import contextlib
import inspect
from collections import deque
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

__all__ = [
    "ObsKey",
    "ObsKeys",
    "Physics",
    "count_substeps",
    "find_observer",
    "find_physics",
    "intercept_step",
]

_MAX_DEPTH = 4
# Attribute values never searched: they cannot hold an env's physics and can be huge.
_LEAF_TYPES = (str, bytes, int, float, bool, complex, np.ndarray, np.generic, type(None))


@dataclass(frozen=True)
class Physics:
    """Where an env keeps its MuJoCo model and data.

    ``path`` is how to reach the object that holds them from ``env.unwrapped``, e.g. ``""`` (the
    env itself), ``"point_env"`` or ``"_env._physics"``; ``owner`` is that object and
    ``model_path``/``data_path`` the attribute paths of the structs from it.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    owner: Any
    path: str
    model_path: str
    data_path: str

    @property
    def where(self) -> str:
        """A readable location, e.g. ``env.unwrapped.point_env.model``."""
        base = "env.unwrapped" + (f".{self.path}" if self.path else "")
        return f"{base}.{self.model_path}"


def _children(obj: Any) -> Iterator[tuple[str, Any]]:
    """The attributes of ``obj`` worth searching, with their names (instance dict and slots)."""
    names: dict[str, Any] = {}
    with contextlib.suppress(TypeError):
        names.update(vars(obj))
    for klass in type(obj).__mro__:
        for slot in getattr(klass, "__slots__", ()):
            if isinstance(slot, str) and slot not in names:
                with contextlib.suppress(AttributeError):
                    names[slot] = getattr(obj, slot)
    for name in ("model", "data"):  # properties, as dm_control's Physics has
        if name not in names and isinstance(getattr(type(obj), name, None), property):
            with contextlib.suppress(Exception):
                names[name] = getattr(obj, name)
    for name, value in names.items():
        if isinstance(value, _LEAF_TYPES) or callable(value) and inspect.isroutine(value):
            continue
        if isinstance(value, (list, tuple, dict, set, frozenset)):
            continue
        yield name, value


def _struct(value: Any, kind: type) -> tuple[Any, str] | None:
    """``value`` itself if it is a ``kind``, else its ``ptr`` (dm_control's wrappers)."""
    if isinstance(value, kind):
        return value, ""
    ptr = getattr(value, "ptr", None) if not isinstance(value, _LEAF_TYPES) else None
    if isinstance(ptr, kind):
        return ptr, ".ptr"
    return None


def _pair(obj: Any) -> tuple[mujoco.MjModel, mujoco.MjData, str, str] | None:
    """A model and data held directly by ``obj`` (attributes or their ``ptr``), if any."""
    models, datas = [], []
    for name, value in _children(obj):
        if (m := _struct(value, mujoco.MjModel)) is not None:
            models.append((m[0], name + m[1]))
        if (d := _struct(value, mujoco.MjData)) is not None:
            datas.append((d[0], name + d[1]))
    for model, mpath in models:
        for data, dpath in datas:
            if _same_model(model, data):
                return model, data, mpath, dpath
    return None


def _same_model(model: mujoco.MjModel, data: mujoco.MjData) -> bool:
    return data.qpos.size == model.nq and data.qvel.size == model.nv and data.ctrl.size == model.nu


def find_physics(env: gym.Env) -> Physics | None:
    """The MuJoCo model and data ``env`` steps, found by searching the objects it holds.

    The unwrapped env is searched first, then the objects it holds, breadth first, to depth
    four; the first object holding an ``MjModel`` and an ``MjData`` of that model wins.

    Returns:
        Where they are, or None when ``env`` holds no MuJoCo physics.
    """
    root = getattr(env, "unwrapped", env)
    queue: deque[tuple[Any, str, int]] = deque([(root, "", 0)])
    seen: set[int] = set()
    while queue:
        obj, path, depth = queue.popleft()
        if id(obj) in seen:
            continue
        seen.add(id(obj))
        found = _pair(obj)
        if found is not None:
            model, data, mpath, dpath = found
            return Physics(model, data, obj, path, mpath, dpath)
        if depth >= _MAX_DEPTH:
            continue
        for name, value in _children(obj):
            if isinstance(value, (mujoco.MjModel, mujoco.MjData)):
                continue
            queue.append((value, f"{path}.{name}" if path else name, depth + 1))
    return None


def _resolve(root: Any, path: str) -> Any:
    obj = root
    for part in filter(None, path.split(".")):
        obj = getattr(obj, part)
    return obj


# --------------------------------------------------------------------------- observations


@dataclass(frozen=True)
class ObsKey:
    """One leaf of an observation: its key (None for a ``Box``), size and offset in the flat
    vector, and the observation space's bounds for it."""

    name: str | None
    size: int
    offset: int
    shape: tuple[int, ...]
    low: np.ndarray
    high: np.ndarray
    dtype: str
    path: tuple[Any, ...] = ()  # the keys from the outer dict in; ``name`` joins them with "/"


def _leaves(
    space: gym.Space, prefix: tuple[Any, ...] = ()
) -> Iterator[tuple[tuple[Any, ...], gym.Space]]:
    if isinstance(space, gym.spaces.Dict):
        for key, sub in space.spaces.items():
            yield from _leaves(sub, (*prefix, key))
    else:
        yield prefix, space


def _get(value: Any, path: tuple[Any, ...]) -> Any:
    for part in path:
        value = value[part]
    return value


def _returned_paths(value: Any, prefix: tuple[Any, ...] = ()) -> Iterator[tuple[Any, ...]]:
    if isinstance(value, Mapping):
        for key, sub in value.items():
            yield from _returned_paths(sub, (*prefix, key))
    else:
        yield prefix


class ObsKeys:
    """The leaves of an observation space, and how to flatten an observation into one vector.

    Raises (on construction):
        TypeError: a leaf that is not a ``Box`` (mjinspect lays out numbers only).
    """

    def __init__(self, space: gym.Space) -> None:
        keys, offset = [], 0
        for path, sub in _leaves(space):
            name = "/".join(map(str, path)) if path else None
            if not isinstance(sub, gym.spaces.Box):
                where = f"key '{name}'" if name is not None else "the observation"
                raise TypeError(f"{where} is a {type(sub).__name__} space, not a Box")
            size = int(np.prod(sub.shape, dtype=np.int64))
            keys.append(
                ObsKey(
                    name=name,
                    size=size,
                    offset=offset,
                    shape=tuple(int(s) for s in sub.shape),
                    low=np.asarray(sub.low, dtype=np.float64).reshape(-1),
                    high=np.asarray(sub.high, dtype=np.float64).reshape(-1),
                    dtype=str(sub.dtype),
                    path=path,
                )
            )
            offset += size
        self.keys: tuple[ObsKey, ...] = tuple(keys)
        self.size = offset
        self.is_dict = isinstance(space, gym.spaces.Dict)

    def flatten(self, obs: Any) -> np.ndarray:
        """``obs`` (an array or a nested dict) as one float64 vector, keys in space order.

        Raises:
            ValueError: a key is missing or has another size than its space.
        """
        if not self.is_dict:
            return np.asarray(obs, dtype=np.float64).reshape(-1)
        parts = []
        for key in self.keys:
            try:
                part = np.asarray(_get(obs, key.path), dtype=np.float64).reshape(-1)
            except (KeyError, TypeError, IndexError):
                raise ValueError(f"the observation has no key '{key.name}'") from None
            if part.size != key.size:
                raise ValueError(
                    f"key '{key.name}' has {part.size} numbers; its space says {key.size}"
                )
            parts.append(part)
        return np.concatenate(parts) if parts else np.zeros(0)

    def split_raw(self, obs: Any) -> list[Any]:
        """The leaves of ``obs`` in key order, unconverted (their dtypes as the env made them)."""
        return [obs] if not self.is_dict else [_get(obs, k.path) for k in self.keys]

    def split(self, vector: np.ndarray) -> dict[str | None, np.ndarray]:
        return {k.name: vector[k.offset : k.offset + k.size] for k in self.keys}

    def key_of(self, flat_index: int) -> tuple[ObsKey, int]:
        """The key a flat index falls in, and the index within that key."""
        for key in self.keys:
            if key.offset <= flat_index < key.offset + key.size:
                return key, flat_index - key.offset
        raise IndexError(flat_index)

    def returned_order_differs(self, obs: Any) -> bool:
        """Whether a returned dict lists its keys in another order than the space does."""
        if not self.is_dict:
            return False
        return list(_returned_paths(obs)) != [k.path for k in self.keys]


@dataclass(frozen=True)
class Observer:
    """The function returning the env's observation for the current ``MjData``, unflattened,
    and how it was found (e.g. ``"env.unwrapped._get_obs()"``)."""

    call: Callable[[], Any]
    how: str


def _required_positional(func: Callable[..., Any]) -> int | None:
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return None
    return sum(
        1
        for p in sig.parameters.values()
        if p.default is inspect.Parameter.empty
        and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)
    )


def find_observer(env: gym.Env, physics: Physics) -> Observer | None:
    """How to read ``env``'s observation from its current ``MjData`` without stepping.

    Tried in order: ``env.unwrapped._get_obs()``; ``env.unwrapped._get_obs(inner._get_obs())``
    where ``inner`` is the held object with the physics; the ``get_observation(physics)`` of a
    task held next to a dm_control ``Physics``.

    Returns:
        The `Observer`, or None when none of these exists.
    """
    root = getattr(env, "unwrapped", env)
    own = getattr(root, "_get_obs", None)
    if callable(own):
        needed = _required_positional(own)
        if needed == 0:
            return Observer(lambda: _obs_only(own()), "env.unwrapped._get_obs()")
        if needed == 1:
            for path, inner_obs in _inner_observers(root, physics):
                return Observer(
                    lambda inner_obs=inner_obs: _obs_only(own(_obs_only(inner_obs()))),
                    f"env.unwrapped._get_obs(env.unwrapped.{path}._get_obs())",
                )
    # dm_control: a task next to the physics, whose get_observation(physics) is the observation
    holder_path = physics.path.rpartition(".")[0]
    holder = _resolve(root, holder_path)
    for name in ("_task", "task"):
        task = getattr(holder, name, None)
        get = getattr(task, "get_observation", None)
        if callable(get):
            phys_obj = physics.owner
            prefix = f"env.unwrapped.{holder_path}." if holder_path else "env.unwrapped."
            return Observer(
                lambda get=get, phys_obj=phys_obj: _plain(get(phys_obj)),
                f"{prefix}{name}.get_observation({prefix}{physics.path.rpartition('.')[2]})",
            )
    # dm_control's composer: an observation updater next to the physics reads the observables
    for name, held in _children(holder):
        update, get = getattr(held, "update", None), getattr(held, "get_observation", None)
        if callable(update) and callable(get) and _required_positional(get) == 0:
            prefix = f"env.unwrapped.{holder_path}." if holder_path else "env.unwrapped."
            return Observer(
                lambda update=update, get=get: (update(), _plain(get()))[1],
                f"{prefix}{name}.update(); {prefix}{name}.get_observation()",
            )
    return None


def _inner_observers(root: Any, physics: Physics) -> Iterator[tuple[str, Callable[[], Any]]]:
    """Objects ``root`` holds whose ``_get_obs()`` takes no argument and which step the same
    physics (the Maze envs' ``point_env``/``ant_env``, Franka Kitchen's ``robot_env``)."""
    for name, value in _children(root):
        get = getattr(value, "_get_obs", None)
        if not callable(get) or _required_positional(get) != 0:
            continue
        held = _pair(value)
        if held is not None and held[0] is physics.model and held[1] is physics.data:
            yield name, get


def _obs_only(value: Any) -> Any:
    """An ``(obs, info)`` pair's observation (Gymnasium-Robotics' ``PointEnv._get_obs``)."""
    if isinstance(value, tuple) and len(value) == 2 and isinstance(value[1], dict):
        return value[0]
    return value


def _plain(obs: Any) -> Any:
    """A dm_env observation as plain arrays, keeping its key order (as shimmy converts it)."""
    if isinstance(obs, Mapping):
        return {str(k): _plain(v) for k, v in obs.items()}
    return np.asarray(obs)


# --------------------------------------------------------------------------- stepping

_STEP_FUNCTIONS = ("mj_step", "mj_step1", "mj_step2")


@contextlib.contextmanager
def intercept_step(hook: Callable[[str, tuple[Any, ...], dict[str, Any]], None]) -> Iterator[None]:
    """Call ``hook(name, args, kwargs)`` before every MuJoCo step function while inside.

    The step still happens unless ``hook`` raises. Every module reaches these functions through
    the ``mujoco`` module's attributes (Gymnasium, Gymnasium-Robotics, dm_control), so replacing
    them there sees every step; they are put back on leaving.
    """
    originals = {name: getattr(mujoco, name) for name in _STEP_FUNCTIONS}

    def wrap(name: str, func: Callable[..., Any]) -> Callable[..., Any]:
        def wrapped(*args: Any, **kwargs: Any) -> Any:
            hook(name, args, kwargs)
            return func(*args, **kwargs)

        return wrapped

    for name, func in originals.items():
        setattr(mujoco, name, wrap(name, func))
    try:
        yield
    finally:
        for name, func in originals.items():
            setattr(mujoco, name, func)


@dataclass(frozen=True)
class Substeps:
    """How one ``env.step`` advanced the physics: ``n`` MuJoCo steps of ``timestep`` s each."""

    n: int
    timestep: float

    @property
    def dt(self) -> float:
        return self.n * self.timestep


def count_substeps(env: gym.Env, physics: Physics, action: Any) -> Substeps:
    """Step ``env`` once with ``action`` and count the MuJoCo steps of ``physics`` it made.

    ``mj_step(m, d, nstep)`` counts ``nstep``; an ``mj_step1``/``mj_step2`` pair counts one.
    The env is stepped for real: reset it afterwards.
    """
    counts = {"mj_step": 0, "mj_step2": 0}

    def hook(name: str, args: tuple[Any, ...], kwargs: dict[str, Any]) -> None:
        if len(args) < 2 or args[1] is not physics.data:
            return
        if name == "mj_step":
            nstep = kwargs.get("nstep", args[2] if len(args) > 2 else 1)
            counts["mj_step"] += int(nstep)
        elif name == "mj_step2":
            counts["mj_step2"] += 1

    with intercept_step(hook):
        env.step(action)
    return Substeps(counts["mj_step"] + counts["mj_step2"], float(physics.model.opt.timestep))


def forward(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Recompute what MuJoCo derives from the state of ``data`` (positions, frames, contacts:
    ``mj_forward``), as before drawing or exporting it."""
    mujoco.mj_forward(model, data)
