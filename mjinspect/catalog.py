"""The catalogue of registered MuJoCo env ids behind ``mjinspect list``, and its cache.

Every registered id is built once (``gymnasium.make``) to read its sizes, or the one line saying
why it does not build. An id whose built env holds no MuJoCo physics (CartPole) is left out, and
so is one that fails to build and whose code is not MuJoCo's (`targets.is_mujoco_spec`: a Box2D
or JAX env without its dependency). A registered id that takes a task name (``families.toml``:
Meta-World's MT1 and its ``env_name``) is one row per task.

Building every id that Gymnasium-Robotics and shimmy's dm_control register takes minutes (most of
it dm_control's vision tasks; figures in ``benchmarks/README.md``), so rows are cached, one file
per distribution that registers ids (``catalog/`` of the cache directory: `mjinspect.cache`).
A file's key holds what its rows depend on: the versions of that distribution and of every
installed distribution it requires (extras included, so dm-control for shimmy, mujoco-py for
gymnasium), of mujoco, gymnasium and numpy, of Python, ``MUJOCO_GL``, and the source of the
mjinspect modules that decide a row. Rows of ids whose code belongs to no installed distribution
(a user's module on ``PYTHONPATH``), or whose registration cannot be told apart between runs (a
lambda's kwargs), are built every time.
"""

from __future__ import annotations

import contextlib
import fnmatch
import functools
import hashlib
import io
import json
import logging
import os
import platform
import re
import warnings
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from importlib import resources
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import EnvSpec

from mjinspect.cache import cache_dir
from mjinspect.errors import UserError
from mjinspect.introspect.families import entry_point_name, family_of, packages, variants
from mjinspect.introspect.installed import canonical_name, installed_version, requirement_closure
from mjinspect.introspect.limits import limit_steps
from mjinspect.introspect.physics import count_substeps, find_physics
from mjinspect.introspect.report import CatalogRow
from mjinspect.introspect.targets import (
    NotMujocoEnv,
    import_installed_packages,
    is_mujoco_spec,
    load_env,
)

CACHE_FORMAT = 1
# The data files a row depends on beside the code (which family an id is of, where it builds).
ROW_DATA = ("data/families.toml", "data/compat.toml")


@dataclass(frozen=True)
class Entry:
    """One row to build: a registered id, with the kwargs of one task of it (or none)."""

    id: str
    spec: EnvSpec
    kwargs: dict[str, Any] = field(default_factory=dict)


def entries() -> list[Entry]:
    """Every registered id in registry order; an id with task variants once per task."""
    tasks = {v.id: v for v in variants()}
    out = []
    for env_id, spec in gym.registry.items():
        variant = tasks.get(env_id)
        names = variant.values() if variant is not None else []
        if variant is not None and names:
            out.extend(Entry(env_id, spec, {variant.kwarg: name}) for name in names)
        else:
            out.append(Entry(env_id, spec))
    return out


# --------------------------------------------------------------------------- building a row


def _flags(entry: Entry) -> str:
    """What ``describe`` needs besides the id: the ``--import`` of a known package, ``--kw``."""
    name = entry_point_name(entry.spec) or ""
    top = re.split(r"[.:]", name, maxsplit=1)[0]
    parts = [f"--import {p.module}" for p in packages() if p.module == top]
    parts += [f"--kw {k}={v}" for k, v in entry.kwargs.items()]
    return " ".join(parts)


def _dt(env: gym.Env) -> float | None:
    """Seconds of simulated time per ``env.step``: the env's ``dt``, else counted in one step."""
    dt = getattr(env.unwrapped, "dt", None)
    if isinstance(dt, (int, float, np.floating)):
        return float(dt)
    physics = find_physics(env)
    if physics is None:
        return None
    try:
        env.reset(seed=0)
        env.action_space.seed(0)
        return count_substeps(env, physics, env.action_space.sample()).dt
    except Exception:  # noqa: BLE001 - an env that cannot step shows no dt, not a traceback
        return None


def _dim(space: gym.Space) -> int | None:
    try:
        return int(gym.spaces.flatdim(space))
    except (ValueError, NotImplementedError, TypeError):
        return None


def _obs_keys(space: gym.Space) -> dict[str, int] | None:
    if not isinstance(space, gym.spaces.Dict):
        return None
    out: dict[str, int] = {}

    def walk(sub: gym.Space, prefix: str | None) -> None:
        if isinstance(sub, gym.spaces.Dict):
            for key, inner in sub.spaces.items():
                walk(inner, str(key) if prefix is None else f"{prefix}/{key}")
        else:
            out[prefix or ""] = int(gym.spaces.flatdim(sub))

    walk(space, None)
    return out


def _failed_row(entry: Entry, reason: str) -> CatalogRow:
    family = family_of(entry.spec)
    return CatalogRow(
        id=entry.id,
        buildable=False,
        reason=reason,
        obs_dim=None,
        action_dim=None,
        nbody=None,
        njnt=None,
        nu=None,
        dt=None,
        max_episode_steps=entry.spec.max_episode_steps,
        entry_point=entry_point_name(entry.spec),
        kwargs=dict(entry.kwargs),
        family=family.title if family is not None else None,
        flags=_flags(entry),
    )


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    """No prints, warnings or log records from the envs being built (absl logs to stderr)."""
    with (
        warnings.catch_warnings(),
        contextlib.redirect_stdout(io.StringIO()),
        contextlib.redirect_stderr(io.StringIO()),
    ):
        warnings.simplefilter("ignore")
        logging.disable(logging.WARNING)
        try:
            yield
        finally:
            logging.disable(logging.NOTSET)


def build_row(entry: Entry) -> CatalogRow | None:
    """Build ``entry`` once and read its row; None when it is not a MuJoCo env."""
    with _quiet():
        try:
            env = load_env(entry.id, dict(entry.kwargs))
        except NotMujocoEnv:
            return None
        except UserError as exc:
            return _failed_row(entry, str(exc)) if is_mujoco_spec(entry.spec) else None
        try:
            physics = find_physics(env)
            assert physics is not None  # load_env refuses an env without physics
            family = family_of(entry.spec)
            return CatalogRow(
                id=entry.id,
                buildable=True,
                reason=None,
                obs_dim=_dim(env.observation_space),
                action_dim=_dim(env.action_space),
                nbody=int(physics.model.nbody),
                njnt=int(physics.model.njnt),
                nu=int(physics.model.nu),
                dt=_dt(env),
                max_episode_steps=limit_steps(env),  # every layer's: TimeLimit, the env's own …
                entry_point=entry_point_name(entry.spec),
                kwargs=dict(entry.kwargs),
                family=family.title if family is not None else None,
                flags=_flags(entry),
                obs_keys=_obs_keys(env.observation_space),
            )
        finally:
            env.close()


# --------------------------------------------------------------------------- the cache


def _owner(spec: EnvSpec) -> str | None:
    """The installed distribution named like the top-level module of ``spec``'s entry point
    (``gymnasium_robotics`` → gymnasium-robotics), if there is one. (Asking every distribution
    which modules it holds, `importlib.metadata.packages_distributions`, takes seconds.)"""
    name = entry_point_name(spec)
    if name is None:
        return None
    top = canonical_name(re.split(r"[.:]", name, maxsplit=1)[0])
    return top if installed_version(top) is not None else None


@functools.cache
def _sources_digest() -> str:
    """What a row depends on of mjinspect's own: the source of this module and of every
    mjinspect module it imports (`mjinspect.digest.source_closure`: whether an env is MuJoCo's,
    its sizes, the reasons), and the data files `ROW_DATA`."""
    from mjinspect.digest import source_digest

    root = resources.files("mjinspect")
    h = hashlib.sha256(source_digest(["mjinspect.catalog"]).encode())
    for rel in ROW_DATA:
        path = root.joinpath(*rel.split("/"))
        h.update(rel.encode() + b"\0" + (path.read_bytes() if path.is_file() else b"") + b"\0")
    return h.hexdigest()


def cache_key(owner: str) -> dict[str, Any]:
    """What the rows of ids registered by distribution ``owner`` depend on."""
    versions = {**requirement_closure(owner), **requirement_closure("mujoco")}
    for dist in ("gymnasium", "numpy"):
        versions[dist] = installed_version(dist) or "not installed"
    return {
        "format": CACHE_FORMAT,
        "owner": owner,
        "python": platform.python_version(),
        "mujoco_gl": os.environ.get("MUJOCO_GL", ""),
        "mjinspect": _sources_digest(),
        "versions": dict(sorted(versions.items())),
    }


def _stable(value: Any) -> Any:
    """``value`` with functions and classes named by ``module:qualname``, for a repr that is the
    same in every run (dm_control's locomotion partials hold their task functions)."""
    if isinstance(value, (list, tuple)):
        return [_stable(v) for v in value]
    if isinstance(value, dict):
        return sorted((str(k), _stable(v)) for k, v in value.items())
    if callable(value) and hasattr(value, "__qualname__"):
        return f"{getattr(value, '__module__', '')}:{value.__qualname__}"
    return value


def _fingerprint(entry: Entry) -> str | None:
    """What identifies an entry's registration across runs, or None when nothing does (a repr
    that holds a memory address)."""
    ep = entry.spec.entry_point
    partial = [ep.args, ep.keywords] if isinstance(ep, functools.partial) else None
    text = repr(
        _stable(
            [
                entry.id,
                entry_point_name(entry.spec),
                partial,
                entry.spec.kwargs,
                entry.kwargs,
                entry.spec.max_episode_steps,
            ]
        )
    )
    if re.search(r" at 0x[0-9a-f]+", text):
        return None
    return hashlib.sha256(text.encode()).hexdigest()[:24]


class _CacheFile:
    """The cached rows of one owner distribution under one key."""

    def __init__(self, owner: str) -> None:
        key = cache_key(owner)
        digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
        self.key = key
        self.path = cache_dir("catalog") / f"{owner}-{digest}.json"
        self.rows: dict[str, dict[str, Any] | None] = {}
        self.dirty = False
        with contextlib.suppress(OSError, ValueError, TypeError):
            data = json.loads(self.path.read_text("utf-8"))
            if data.get("key") == key:
                self.rows = dict(data["rows"])

    def get(self, fingerprint: str) -> tuple[bool, CatalogRow | None]:
        """Whether the fingerprint is cached, and its row (None: not a MuJoCo env)."""
        if fingerprint not in self.rows:
            return False, None
        raw = self.rows[fingerprint]
        return True, (CatalogRow(**raw) if raw is not None else None)

    def put(self, fingerprint: str, row: CatalogRow | None) -> None:
        self.rows[fingerprint] = asdict(row) if row is not None else None
        self.dirty = True

    def save(self) -> None:
        """Write the rows (atomically), and remove this owner's files of other keys."""
        if not self.dirty:
            return
        from mjinspect.atomic import atomic_write_text

        try:
            atomic_write_text(
                self.path, json.dumps({"key": self.key, "rows": self.rows}, sort_keys=True)
            )
        except UserError:
            return  # an unwritable cache only costs the next run its time
        owner = self.key["owner"]
        for old in self.path.parent.glob(f"{owner}-*.json"):
            if old != self.path and re.fullmatch(rf"{re.escape(owner)}-[0-9a-f]{{16}}", old.stem):
                with contextlib.suppress(OSError):
                    old.unlink()


# --------------------------------------------------------------------------- the catalogue


# A cold catalogue saves what it built this often, so an interrupted one keeps most of its work.
SAVE_EVERY = 20


def env_catalog(
    pattern: str | None = None,
    *,
    auto_import: bool = True,
    use_cache: bool = True,
    on_build: Callable[[int, int, str], None] | None = None,
) -> list[CatalogRow]:
    """Every registered MuJoCo env id (one row per task of an id with tasks), in registry order.

    Args:
        pattern: only ids matching this shell pattern (``fnmatch``: ``Fetch*``); None for all.
        auto_import: import every known package that is installed first (``families.toml``:
            gymnasium_robotics, shimmy, metaworld), so that its ids are listed.
        use_cache: read and write cached rows; False builds every id again (and writes nothing).
        on_build: called as ``on_build(done, total, env_id)`` before each id that is built (not
            read from the cache), for a progress display.

    Returns:
        A row per MuJoCo id: its sizes, or why it does not build.
    """
    if auto_import:
        import_installed_packages()
    files: dict[str, _CacheFile] = {}
    slots: list[CatalogRow | Entry | None] = []  # a row, an entry still to build, or no row
    where: dict[int, tuple[_CacheFile, str]] = {}
    for entry in entries():
        if pattern is not None and not fnmatch.fnmatchcase(entry.id, pattern):
            continue
        owner = _owner(entry.spec) if use_cache else None
        mark = _fingerprint(entry) if owner is not None else None
        if owner is not None and mark is not None:
            if owner not in files:
                files[owner] = _CacheFile(owner)
            hit, row = files[owner].get(mark)
            if hit:
                slots.append(row)
                continue
            where[len(slots)] = (files[owner], mark)
        slots.append(entry)
    todo = [i for i, slot in enumerate(slots) if isinstance(slot, Entry)]
    for done, i in enumerate(todo):
        entry = slots[i]
        assert isinstance(entry, Entry)
        if on_build is not None:
            on_build(done, len(todo), entry.id)
        slots[i] = build_row(entry)
        if i in where:
            cache, mark = where[i]
            cache.put(mark, slots[i])
            if (done + 1) % SAVE_EVERY == 0:
                cache.save()
    for cache in files.values():
        cache.save()
    return [slot for slot in slots if isinstance(slot, CatalogRow)]


def fingerprint(env_id: str, kwargs: dict[str, Any] | None = None) -> str | None:
    """What identifies a registered id's registration (entry point, bound arguments, kwargs, time
    limit) across runs, or None when the id is not registered or nothing does."""
    try:
        spec = gym.spec(env_id)
    except Exception:  # noqa: BLE001 - not registered
        return None
    return _fingerprint(Entry(env_id, spec, dict(kwargs or {})))


def describe_command(row: CatalogRow) -> str:
    """The command that describes a row: ``mjinspect describe Meta-World/MT1 --import …``."""
    return " ".join(filter(None, ("mjinspect describe", row.id, row.flags)))


__all__ = [
    "Entry",
    "build_row",
    "cache_key",
    "describe_command",
    "entries",
    "env_catalog",
    "fingerprint",
]
