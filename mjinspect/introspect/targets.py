"""Resolving a target: a registered Gymnasium MuJoCo env id (with kwargs) or an MJCF/URDF file.

The registry queries (which ids are MuJoCo's, which build, what a package registers when imported,
asked in a child process) and the loading of either kind of target into a `Loaded`. All "did you
mean", "this id needs mujoco-py", "needs ``--import``" and "needs another MuJoCo" messages live
here; the kwargs a user gives are parsed and checked by `mjinspect.introspect.kwargs`, model files
compiled by `mjinspect.introspect.modelfile`. Every failure raises ``UserError`` with one line.
"""

from __future__ import annotations

import ast
import contextlib
import difflib
import functools
import hashlib
import importlib
import importlib.util
import inspect
import io
import json
import os
import platform
import re
import subprocess
import sys
import textwrap
import traceback
import warnings
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium.envs.registration import EnvSpec, load_env_creator

from mjinspect.cache import cache_dir
from mjinspect.errors import UserError
from mjinspect.introspect.families import (
    Package,
    entry_point_name,
    family_of,
    mujoco_version,
    package_claiming,
    packages,
)
from mjinspect.introspect.installed import requirement_closure
from mjinspect.introspect.kwargs import validate_kwargs
from mjinspect.introspect.limits import limit_steps
from mjinspect.introspect.modelfile import (
    COMPILE_TIMEOUT,
    MODEL_SUFFIXES,
    load_model_file,
    mujoco_warnings,
)
from mjinspect.introspect.physics import Physics, find_physics
from mjinspect.introspect.report import Target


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
        """The smallest episode limit a layer of the env imposes (`mjinspect.introspect.limits`:
        its ``TimeLimit``, its own counter, an environment it wraps); None for a model file."""
        if self.env is None:
            return None
        return limit_steps(self.env)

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

# The MuJoCo bindings whose use marks code as MuJoCo's.
_BINDINGS = frozenset({"mujoco", "mujoco_py", "dm_control"})


def _gymnasium_mujoco_py_marker(spec: EnvSpec) -> bool:
    """Gymnasium's own v2/v3 ids: an entry point that only raises the mujoco-py error."""
    ep = spec.entry_point
    return callable(ep) and "mujoco_py" in getattr(ep, "__name__", "")


def _creator(spec: EnvSpec) -> Any | None:
    """What the entry point calls (a class or a function; a partial's function), if it loads."""
    ep = spec.entry_point if spec.entry_point is not None else spec.vector_entry_point
    if isinstance(ep, str):
        try:
            ep = load_env_creator(ep)
        except Exception:  # noqa: BLE001 - a broken third-party entry point is just "not ours"
            return None
    return ep.func if isinstance(ep, functools.partial) else ep


@functools.cache
def _names_used(obj: Any) -> frozenset[str]:
    """The bindings a class body or a function names in its code (not in docstrings or comments:
    Gymnasium-Robotics' ``BaseRobotEnv`` mentions mujoco_py in one, and uses neither)."""
    try:
        source = textwrap.dedent(inspect.getsource(obj))
        tree = ast.parse(source)
    except (OSError, TypeError, SyntaxError, IndentationError):
        return frozenset()
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            names.add(node.id)
        elif isinstance(node, ast.Import):
            names.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module.split(".")[0])
    return frozenset(names & _BINDINGS)


def bindings(spec: EnvSpec) -> frozenset[str]:
    """The MuJoCo bindings the code behind ``spec`` uses: its entry point (a function), or the
    class it names and every class that class derives from (``MujocoEnv`` uses ``mujoco``)."""
    creator = _creator(spec)
    if creator is None:
        return frozenset()
    found: frozenset[str] = frozenset()
    for obj in creator.__mro__ if isinstance(creator, type) else (creator,):
        if obj is not object:
            with contextlib.suppress(TypeError):  # an unhashable callable: its code is unread
                found |= _names_used(obj)
    return found


def _mujoco_py_installed() -> bool:
    return importlib.util.find_spec("mujoco_py") is not None


def needs_mujoco_py(spec: EnvSpec) -> bool:
    """Whether ``spec``'s env needs mujoco-py, which is not installed: Gymnasium's v2/v3 ids, and
    ids whose code uses ``mujoco_py`` (Gymnasium-Robotics registers v2/v3 ids and Fetch/Hand
    ids of that kind)."""
    if _gymnasium_mujoco_py_marker(spec):
        return True
    return "mujoco_py" in bindings(spec) and not _mujoco_py_installed()


def env_class(spec: EnvSpec) -> type | None:
    """The class a spec's entry point names, or None when it is not an importable class."""
    creator = _creator(spec) if spec.entry_point is not None else None
    return creator if isinstance(creator, type) else None


def is_mujoco_spec(spec: EnvSpec) -> bool:
    """Whether ``spec`` is a MuJoCo id, judged without building it: its code imports a MuJoCo
    binding, it needs mujoco-py, or it belongs to a known MuJoCo family (``families.toml``).

    Whether a built env holds MuJoCo physics is `mjinspect.introspect.physics.find_physics`'s to
    say; this is for ids that are not built (suggestions, ids that fail to build).
    """
    return needs_mujoco_py(spec) or bool(bindings(spec)) or family_of(spec) is not None


def mujoco_env_ids() -> list[str]:
    """Every registered id whose env is a MuJoCo env (`is_mujoco_spec`), in registry order."""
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
    """Gymnasium's own MuJoCo ids that build here, in registry order (v2/v3 need mujoco-py;
    Pusher-v4 needs mujoco < 3). Other packages' ids are `mjinspect.catalog`'s to build."""
    return [
        env_id
        for env_id, spec in gym.registry.items()
        if isinstance(spec.entry_point, str)
        and spec.entry_point.startswith("gymnasium.envs.mujoco")
        and _builds(env_id)
    ]


def required_kwargs(spec: EnvSpec) -> list[str]:
    """The entry point's parameters that have no default and that the spec does not give
    (``Meta-World/MT1`` needs ``env_name``); empty when its signature cannot be read."""
    creator = _creator(spec) if spec.entry_point is not None else None
    if creator is None:
        return []
    target = creator.__init__ if isinstance(creator, type) else creator
    try:
        params = list(inspect.signature(target).parameters.values())
    except (TypeError, ValueError):
        return []
    if isinstance(creator, type) and params and params[0].name == "self":
        params = params[1:]
    given = set(spec.kwargs)
    if isinstance(spec.entry_point, functools.partial):
        given |= set(spec.entry_point.keywords)
        params = params[len(spec.entry_point.args) :]
    return [
        p.name
        for p in params
        if p.default is inspect.Parameter.empty
        and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
        and p.name not in given
    ]


def _builds(env_id: str) -> bool:
    """Whether ``env_id`` builds here: an id worth suggesting (Pusher-v4 needs mujoco < 3)."""
    if needs_mujoco_py(gym.spec(env_id)):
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


def _close_ids(env_id: str, pool: list[str], *, n: int = 3) -> list[str]:
    """Up to ``n`` ids of ``pool`` that build here and are spelled like ``env_id``."""
    close = difflib.get_close_matches(env_id, pool, n=4 * n, cutoff=0.5)
    return [i for i in close if _builds(i)][:n]


def quiet_import(module: str) -> Exception | None:
    """Import ``module`` with its prints and warnings swallowed; the exception if it failed."""
    try:
        with (
            warnings.catch_warnings(),
            contextlib.redirect_stdout(io.StringIO()),
            contextlib.redirect_stderr(io.StringIO()),
        ):
            warnings.simplefilter("ignore")
            importlib.import_module(module)
    except Exception as exc:  # noqa: BLE001 - any failure in a third-party import is one line
        return exc
    return None


def import_installed_packages() -> list[str]:
    """Import every known package (``families.toml``) that is installed, so that its ids are
    registered; the modules imported. A package whose import fails is skipped (its ids are then
    unknown, and `resolve_spec` says why)."""
    done = []
    for package in packages():
        if package.importable and quiet_import(package.module) is None:
            done.append(package.module)
    return done


def _package_of(spec: EnvSpec) -> str | None:
    name = entry_point_name(spec)
    return name.split(".")[0].split(":")[0] if name else None


def _with_import(env_id: str) -> str:
    """``env_id``, with the ``--import`` it needs when a known package registers it."""
    module = _package_of(gym.spec(env_id))
    known = any(p.module == module for p in packages())
    return f"{env_id} (with --import {module})" if known else env_id


# Run in a child process by `registered_ids`: imports one module and prints, as JSON, the ids its
# import registered and the error it raised, if any.
_PROBE = """
import contextlib, importlib, io, json, sys, warnings
warnings.simplefilter("ignore")
import gymnasium as gym
before = set(gym.registry)
try:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        importlib.import_module(sys.argv[1])
    error = None
except Exception as exc:
    error = " ".join(f"{type(exc).__name__}: {exc}".split())[:200]
print(json.dumps({"ids": [i for i in gym.registry if i not in before], "error": error}))
"""
PROBE_TIMEOUT = 120.0  # s; importing shimmy's dm_control takes seconds on a busy machine


@dataclass(frozen=True)
class Registered:
    """What importing a package's module registers: its ids, or the error its import raised."""

    ids: tuple[str, ...]
    error: str | None


def registered_ids(package: Package) -> Registered:
    """The ids importing ``package`` registers, asked in a child process so that this process's
    registry and modules stay as they were (a lookup that fails should change nothing; `--import`
    is how a user registers them). Cached under ``~/.cache/mjinspect/registrations`` per version
    of the package and of what it requires; an import that fails is asked again next time."""
    key = {
        "module": package.module,
        "python": platform.python_version(),
        "versions": {**requirement_closure(package.pypi), **requirement_closure("gymnasium")},
    }
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    path = cache_dir("registrations") / f"{package.pypi}-{digest}.json"
    with contextlib.suppress(OSError, ValueError, KeyError, TypeError):
        data = json.loads(path.read_text("utf-8"))
        if data["key"] == key:
            return Registered(tuple(data["ids"]), None)
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE, package.module],
            capture_output=True,
            text=True,
            timeout=PROBE_TIMEOUT,
            check=False,
        )
        answer = json.loads(done.stdout.strip().splitlines()[-1])
    except (OSError, subprocess.TimeoutExpired, ValueError, IndexError) as exc:
        return Registered((), f"asking {package.module} failed: {error_line(exc)}")
    if answer["error"] is not None:
        return Registered(tuple(answer["ids"]), answer["error"])
    from mjinspect.atomic import atomic_write_text

    with contextlib.suppress(UserError):  # an unwritable cache only costs the next lookup
        atomic_write_text(path, json.dumps({"key": key, "ids": answer["ids"]}))
    return Registered(tuple(answer["ids"]), None)


def _unknown_id(env_id: str) -> str:
    """The one line for an id that is not registered: the package that registers it (installed
    or not) and the `--import` it takes, else ids spelled like it.

    Installed packages that are not imported are asked (`registered_ids`); the id prefixes of
    ``families.toml`` only name a package that is not installed.
    """
    tail = "Run `mjinspect list` for the MuJoCo ids, or pass a path to an MJCF/URDF file."
    claimed = package_claiming(env_id)
    # Packages not imported yet, and the one the id's name points to (first) even if imported:
    # its ids may have been taken out of the registry since.
    waiting = [
        p for p in packages() if p.importable and (p.module not in sys.modules or p == claimed)
    ]
    waiting.sort(key=lambda p: p != claimed)
    for package in waiting:
        answer = registered_ids(package)
        if env_id in answer.ids:
            return (
                f"unknown env id '{env_id}' until {package.module} is imported: it is registered "
                f"by {package.label} (installed); add `--import {package.module}`."
            )
        if package != claimed or package.module in sys.modules and answer.error is None:
            continue  # an imported package's ids are offered below, if they build
        if answer.error is not None:
            return (
                f"unknown env id '{env_id}': it is a {package.pypi} id by its name, and "
                f"{package.label} is installed but does not import "
                f"({answer.error})."
            )
        close = difflib.get_close_matches(env_id, answer.ids, n=3, cutoff=0.5)
        spelled = f" It registers {', '.join(close)}, spelled like it." if close else ""
        return (
            f"unknown env id '{env_id}': {package.label} (installed) does not "
            f"register it.{spelled} See `mjinspect list --import {package.module}`."
        )
    if claimed is not None and not claimed.importable:
        return (
            f"unknown env id '{env_id}': it is a {claimed.pypi} id by its name, and {claimed.pypi} "
            f"is not installed; install it with {claimed.how_to_install()}, then add "
            f"`--import {claimed.module}`."
        )
    pool = mujoco_env_ids()
    where = ""
    if claimed is not None and claimed.module in sys.modules:  # imported: offer its own ids
        pool = [i for i in pool if _package_of(gym.spec(i)) == claimed.module]
        where = f" {claimed.label} (imported) registers no such id."
    close = [_with_import(i) for i in _close_ids(env_id, pool)]
    hint = f" Did you mean {', '.join(close)}?" if close else ""
    return f"unknown env id '{env_id}'.{where}{hint} {tail}"


def _mujoco_py_message(env_id: str) -> str:
    return f"'{env_id}' needs mujoco-py, which no longer builds; use {_suggest_versions(env_id)}."


def resolve_spec(env_id: str) -> EnvSpec:
    """The registry entry for ``env_id``, with a one-line error for every way that can fail."""
    try:
        spec = gym.spec(env_id)
    except Exception:  # noqa: BLE001 - gymnasium raises several types here
        raise UserError(_unknown_id(env_id)) from None
    if needs_mujoco_py(spec):
        raise UserError(_mujoco_py_message(env_id))
    return spec  # whether it holds MuJoCo physics shows once it is built (`load_env`)


# --------------------------------------------------------------------------- loading


def import_modules(modules: Iterable[str]) -> None:
    """Import the modules that register a user's own envs (``--import``), with what they print
    at import swallowed (Gymnasium-Robotics prints a notice to stderr)."""
    for name in modules:
        failure = quiet_import(name)
        if failure is not None:
            raise UserError(
                f"could not import '{name}' ({type(failure).__name__}: {failure}); "
                "check that it is on PYTHONPATH"
            )


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


class NotMujocoEnv(UserError):
    """An id that builds, but whose env holds no MuJoCo model and data."""


def error_line(exc: BaseException) -> str:
    """``Type: message`` in one line (``AssertionError`` alone when it has no message)."""
    text = _one_line(exc)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def raised_at(exc: BaseException) -> str:
    """Where ``exc`` was raised: ``in set_joint_qpos (gymnasium_robotics/utils/mujoco_utils.py:62)``
    (the innermost frame, its path from the package root)."""
    frames = traceback.extract_tb(exc.__traceback__)
    if not frames:
        return "raised before any frame"
    last = frames[-1]
    parts = Path(last.filename).parts
    anchor = next((i for i, p in enumerate(parts) if p == "site-packages"), len(parts) - 3)
    return f"in {last.name} ({'/'.join(parts[anchor + 1 :])}:{last.lineno})"


def _build_failure(env_id: str, spec: EnvSpec, kwargs: dict[str, Any], exc: Exception) -> str:
    """The one line for an env whose construction raised ``exc``: mujoco-py, a MuJoCo version
    its family is known not to build on (``compat.toml``), a missing dependency, or the error."""
    text = error_line(exc)
    if "mujoco_py" in text or "mujoco-py" in text:
        return _mujoco_py_message(env_id)
    family = family_of(spec)
    installed = mujoco_version()
    label = " ".join([env_id, *(f"{k}={v}" for k, v in kwargs.items())])
    problem = family.version_problem(label, installed) if family is not None else None
    if problem is not None:
        return f"'{env_id}' does not build here: {problem} ({text[:80]} {raised_at(exc)})"
    if isinstance(exc, ImportError):
        return f"'{env_id}' cannot be built here (mujoco {installed} installed): {_one_line(exc)}"
    return f"'{env_id}' failed to build with {kwargs or 'its defaults'}: {text}"


def import_claiming_package(target: str) -> str | None:
    """Import the installed package that registers ``target`` (by its id prefix, as
    ``families.toml`` lists them) when the id is not registered yet, as ``import
    gymnasium_robotics`` would; `load_env` says what to do when that is not enough.

    Returns:
        The module imported (``"gymnasium_robotics"``), or None when nothing was.
    """
    if target in gym.registry or looks_like_path(target):
        return None
    package = package_claiming(target)
    if package is None or not package.importable:
        return None
    quiet_import(package.module)
    return package.module


def load_env(env_id: str, kwargs: dict[str, Any]) -> gym.Env:
    """``gymnasium.make(env_id, **kwargs)`` with every failure as one ``UserError`` line.

    Raises:
        NotMujocoEnv: the env builds but holds no MuJoCo physics.
        UserError: anything else (unknown id, mujoco-py, the wrong MuJoCo version, bad kwargs).
    """
    spec = resolve_spec(env_id)
    if spec.entry_point is None:
        raise UserError(
            f"'{env_id}' is registered as a vector env only (`gymnasium.make_vec`); "
            "mjinspect describes single envs"
        )
    missing = [k for k in required_kwargs(spec) if k not in kwargs]
    if missing:
        flags = " ".join(f"--kw {k}=…" for k in missing)
        raise UserError(f"'{env_id}' needs {', '.join(missing)} (no default): add {flags}")
    cls = env_class(spec)
    if cls is not None:
        validate_kwargs(env_id, cls, kwargs)
    try:
        with (
            warnings.catch_warnings(),
            contextlib.redirect_stdout(io.StringIO()),
            contextlib.redirect_stderr(io.StringIO()),
            mujoco_warnings() as caught,
        ):
            warnings.simplefilter("ignore")
            env = gym.make(env_id, **kwargs)
        with contextlib.suppress(AttributeError):
            env.unwrapped.mjinspect_compiler_warnings = tuple(dict.fromkeys(caught))
    except Exception as exc:  # noqa: BLE001 - the env's own constructor failed on these kwargs
        raise UserError(_build_failure(env_id, spec, kwargs, exc)) from None
    if find_physics(env) is None:
        what = type(env.unwrapped).__name__
        env.close()
        raise NotMujocoEnv(
            f"'{env_id}' is not a MuJoCo env (its env {what} holds no MjModel and MjData); "
            "mjinspect describes MuJoCo envs and MJCF/URDF files."
        )
    return env


# A namespaced Gymnasium id: ``dm_control/cheetah-run-v0`` (a path has no ``-vN`` at its end).
_NAMESPACED_ID = re.compile(r"[\w:.-]+/[\w:.-]+-v\d+")


def looks_like_path(target: str) -> bool:
    """Whether ``target`` names a model file rather than an env id: a model suffix, a path
    separator or a leading dot, or an existing file; a namespaced id that is no file
    (``dm_control/cheetah-run-v0``, ``Meta-World/MT1``: a known package's prefix) is an id."""
    if target.lower().endswith(MODEL_SUFFIXES) or Path(target).is_file():
        return True
    if _NAMESPACED_ID.fullmatch(target) or package_claiming(target) is not None:
        return False
    return os.sep in target or target.startswith(".")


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
