"""Resolving a target: a registered Gymnasium MuJoCo env id (with kwargs) or an MJCF/URDF file.

All "did you mean" and "this id needs mujoco-py" messages live here. Every failure raises
``UserError`` with one line.
"""

from __future__ import annotations

import ast
import contextlib
import difflib
import importlib
import inspect
import io
import os
import select
import signal
import time
import types
import typing
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.envs.mujoco import MujocoEnv
from gymnasium.envs.registration import EnvSpec, load_env_creator

from mjinspect.errors import UserError
from mjinspect.physics import Physics, find_physics
from mjinspect.report import Target

MODEL_SUFFIXES = (".xml", ".mjcf", ".urdf")


@dataclass
class Loaded:
    """A resolved target: the compiled model and data, and the env when the target is an env id."""

    target: Target
    model: mujoco.MjModel
    data: mujoco.MjData
    env: gym.Env | None = None
    physics: Physics | None = None

    @property
    def frame_skip(self) -> int | None:
        """The env's ``frame_skip`` where it has one (``MujocoEnv``), else None."""
        if self.physics is None:
            return None
        skip = getattr(self.physics.owner, "frame_skip", None)
        return int(skip) if isinstance(skip, (int, np.integer)) else None

    @property
    def max_episode_steps(self) -> int | None:
        if self.env is None or self.env.spec is None:
            return None
        return self.env.spec.max_episode_steps

    def reset(self, seed: int) -> None:
        """The seeded reset state (env) or the model's default state (file), forward-computed."""
        if self.env is not None:
            self.env.reset(seed=seed)
        else:
            mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)

    def close(self) -> None:
        if self.env is not None:
            self.env.close()


# --------------------------------------------------------------------------- registry


def _needs_mujoco_py(spec: EnvSpec) -> bool:
    ep = spec.entry_point
    return callable(ep) and "mujoco_py" in getattr(ep, "__name__", "")


def env_class(spec: EnvSpec) -> type | None:
    """The class a spec's entry point names, or None when it is not an importable class."""
    if isinstance(spec.entry_point, type):
        return spec.entry_point
    if not isinstance(spec.entry_point, str):
        return None
    try:
        creator = load_env_creator(spec.entry_point)
    except Exception:  # noqa: BLE001 - a broken third-party entry point is just "not ours"
        return None
    return creator if isinstance(creator, type) else None


def is_mujoco_spec(spec: EnvSpec) -> bool:
    """True for ids whose env is a ``MujocoEnv`` (v4/v5 and users' own) or a v2/v3 mujoco-py id."""
    if _needs_mujoco_py(spec):
        return True
    cls = env_class(spec)
    return cls is not None and issubclass(cls, MujocoEnv)


def mujoco_env_ids() -> list[str]:
    """Every registered id whose env is a MuJoCo env, in registry order."""
    return [env_id for env_id, spec in gym.registry.items() if is_mujoco_spec(spec)]


def stock_env_ids(versions: tuple[str, ...] = ("v4", "v5")) -> list[str]:
    """Gymnasium's own MuJoCo env ids of these versions, sorted (Pusher-v4 included, though it
    does not build on mujoco >= 3)."""
    return sorted(
        env_id
        for env_id, spec in gym.registry.items()
        if env_id.endswith(tuple(f"-{v}" for v in versions))
        and isinstance(spec.entry_point, str)
        and spec.entry_point.startswith("gymnasium.envs.mujoco")
    )


def buildable_env_ids() -> list[str]:
    """The MuJoCo ids that build here (v2/v3 need mujoco-py; Pusher-v4 needs mujoco < 3)."""
    out = []
    for env_id in mujoco_env_ids():
        try:
            load_env(env_id, {}).close()
        except UserError:
            continue
        out.append(env_id)
    return out


def _builds(env_id: str) -> bool:
    """Whether ``env_id`` builds here: an id worth suggesting (Pusher-v4 needs mujoco < 3)."""
    if _needs_mujoco_py(gym.spec(env_id)):
        return False
    try:
        load_env(env_id, {}).close()
    except UserError:
        return False
    return True


def _suggest_versions(env_id: str) -> str:
    name = env_id.rsplit("-v", 1)[0]
    ids = [i for i in mujoco_env_ids() if i.rsplit("-v", 1)[0] == name and _builds(i)]
    return " or ".join(ids) if ids else "a v4 or v5 id (see `mjinspect list`)"


def _close_ids(env_id: str, *, n: int = 3) -> list[str]:
    """Up to ``n`` MuJoCo ids that build here and are spelled like ``env_id``."""
    close = difflib.get_close_matches(env_id, mujoco_env_ids(), n=4 * n, cutoff=0.5)
    return [i for i in close if _builds(i)][:n]


def resolve_spec(env_id: str) -> EnvSpec:
    """The registry entry for ``env_id``, with a one-line error for every way that can fail."""
    try:
        spec = gym.spec(env_id)
    except Exception:  # noqa: BLE001 - gymnasium raises several types here
        close = _close_ids(env_id)
        hint = f" Did you mean {', '.join(close)}?" if close else ""
        raise UserError(
            f"unknown env id '{env_id}'.{hint} Run `mjinspect list` for the MuJoCo ids, "
            "or pass a path to an MJCF/URDF file."
        ) from None
    if _needs_mujoco_py(spec):
        raise UserError(
            f"'{env_id}' needs mujoco-py, which no longer builds; use {_suggest_versions(env_id)}."
        )
    return spec  # whether it holds MuJoCo physics shows once it is built (`load_env`)


# --------------------------------------------------------------------------- kwargs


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


# --------------------------------------------------------------------------- loading


def import_modules(modules: Iterable[str]) -> None:
    """Import the modules that register a user's own envs (``--import``)."""
    for name in modules:
        try:
            importlib.import_module(name)
        except Exception as exc:  # noqa: BLE001 - any failure in user code is one line
            raise UserError(
                f"could not import '{name}' ({type(exc).__name__}: {exc}); "
                "check that it is on PYTHONPATH"
            ) from None


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


@contextlib.contextmanager
def mujoco_warnings() -> typing.Iterator[list[str]]:
    """Collect MuJoCo's C-level warnings (printed to stderr otherwise) into a list."""
    caught: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: caught.append(" ".join(str(msg).split())))
    try:
        yield caught
    finally:
        mujoco.set_mju_user_warning(previous)


def load_env(env_id: str, kwargs: dict[str, Any]) -> gym.Env:
    """``gymnasium.make(env_id, **kwargs)`` with every failure as one ``UserError`` line."""
    spec = resolve_spec(env_id)
    cls = env_class(spec)
    if cls is not None:
        validate_kwargs(env_id, cls, kwargs)
    try:
        with (
            warnings.catch_warnings(),
            contextlib.redirect_stderr(io.StringIO()),
            mujoco_warnings() as caught,
        ):
            warnings.simplefilter("ignore")
            env = gym.make(env_id, **kwargs)
        with contextlib.suppress(AttributeError):
            env.unwrapped.mjinspect_compiler_warnings = tuple(dict.fromkeys(caught))
    except ImportError as exc:
        raise UserError(f"'{env_id}' cannot be built here: {_one_line(exc)}") from None
    except Exception as exc:  # noqa: BLE001 - the env's own constructor failed on these kwargs
        raise UserError(
            f"'{env_id}' failed to build with {kwargs or 'its defaults'}: "
            f"{type(exc).__name__}: {_one_line(exc)}"
        ) from None
    if find_physics(env) is None:
        what = type(env.unwrapped).__name__
        env.close()
        raise UserError(
            f"'{env_id}' is not a MuJoCo env (its env {what} holds no MjModel and MjData); "
            "mjinspect describes MuJoCo envs and MJCF/URDF files."
        )
    return env


COMPILE_TIMEOUT = 30.0  # s; a few nested <replicate> can make MuJoCo compile for minutes


def _kill(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.kill(pid, signal.SIGKILL)
    with contextlib.suppress(ChildProcessError):
        os.waitpid(pid, 0)


def trial_compile(path: str, *, timeout: float = COMPILE_TIMEOUT) -> str | None:
    """Compile ``path`` once in a forked child, bounded in time and isolated from crashes.

    MuJoCo's compiler runs in C and cannot be interrupted: a document with nested ``<replicate>``
    can compile for minutes, and a crash in C would take the interpreter with it. The child pays
    for both; the parent then compiles knowing it finishes.

    Returns:
        None when the child compiled the file (or ``fork`` is unavailable), else one error line.
    """
    if not hasattr(os, "fork"):
        return None
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: compile, report, and leave without running any cleanup
        code = 0
        try:
            os.close(read_fd)
            try:
                with mujoco_warnings():
                    mujoco.MjModel.from_xml_path(path)
            except Exception as exc:  # noqa: BLE001 - reported to the parent as text
                code = 1
                os.write(write_fd, _one_line(exc).encode("utf-8", "replace")[:60_000])
        finally:
            os._exit(code)
    os.close(write_fd)
    chunks: list[bytes] = []
    deadline = time.monotonic() + timeout
    try:
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                _kill(pid)
                return (
                    f"compiling took longer than {timeout:g} s (stopped); the model is very "
                    "large or its <replicate> counts multiply up"
                )
            ready, _, _ = select.select([read_fd], [], [], remaining)
            if ready:
                data = os.read(read_fd, 65536)
                if not data:
                    break
                chunks.append(data)
    finally:
        os.close(read_fd)
    _, status = os.waitpid(pid, 0)
    if os.WIFSIGNALED(status):
        return f"MuJoCo crashed while compiling it (signal {os.WTERMSIG(status)})"
    if os.WEXITSTATUS(status) != 0:
        return b"".join(chunks).decode("utf-8", "replace") or "MuJoCo could not compile it"
    return None


def load_model_file(
    path: str | os.PathLike[str], *, timeout: float = COMPILE_TIMEOUT
) -> tuple[mujoco.MjModel, tuple[str, ...]]:
    """Compile an MJCF or URDF file, resolving includes and assets relative to it.

    Args:
        path: the file.
        timeout: seconds the compile may take (see ``trial_compile``).

    Returns:
        The model and MuJoCo's compiler warnings.

    Raises:
        UserError: a missing file, a directory, or a file MuJoCo does not compile (its message).
    """
    p = Path(path)
    if not p.exists():
        raise UserError(f"no such file: '{p}'; give an MJCF/URDF path or a registered env id")
    if p.is_dir():
        raise UserError(f"'{p}' is a directory; give an MJCF/URDF file")
    problem = trial_compile(str(p), timeout=timeout)
    if problem is not None:
        raise UserError(f"cannot compile '{p}': {_one_line(problem)}")
    try:
        with mujoco_warnings() as caught:
            model = mujoco.MjModel.from_xml_path(str(p))
        return model, tuple(dict.fromkeys(caught))
    except Exception as exc:  # noqa: BLE001 - MuJoCo raises ValueError; keep its message
        raise UserError(f"cannot compile '{p}': {_one_line(exc)}") from None


def looks_like_path(target: str) -> bool:
    return (
        target.lower().endswith(MODEL_SUFFIXES)
        or os.sep in target
        or target.startswith(".")
        or Path(target).is_file()
    )


def load(
    target: str,
    kwargs: dict[str, Any] | None = None,
    *,
    compile_timeout: float = COMPILE_TIMEOUT,
) -> Loaded:
    """Resolve ``target`` (env id or model path) into a ``Loaded``.

    ``compile_timeout`` bounds the compile of a model file, in seconds.

    Raises:
        UserError: anything wrong with the target or kwargs.
    """
    kwargs = dict(kwargs or {})
    if looks_like_path(target) and target not in gym.registry:
        if kwargs:
            raise UserError("--kw applies to env ids only; a model file takes no kwargs")
        model, caught = load_model_file(target, timeout=compile_timeout)
        return Loaded(
            Target(kind="file", id=str(target), warnings=caught), model, mujoco.MjData(model)
        )
    env = load_env(target, kwargs)
    spec = env.spec
    entry = spec.entry_point if spec is not None and isinstance(spec.entry_point, str) else None
    physics = find_physics(env)
    assert physics is not None  # load_env refuses an env without physics
    return Loaded(
        Target(kind="env", id=target, kwargs=kwargs, entry_point=entry),
        physics.model,
        physics.data,
        env,
        physics,
    )
