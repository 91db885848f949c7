"""The public entry points behind ``mjinspect.describe`` and ``mjinspect.layout``, and their cache.

Both cache what they derive on disk (``reports/`` and ``layouts/`` of mjinspect's cache directory,
`mjinspect.cache`: ``$MJINSPECT_CACHE_DIR``, else ``~/.cache/mjinspect``; ``cache=<dir>`` picks
another directory, ``cache=False`` none), keyed on the compiled model
(`mjinspect.introspect.model.model_digest`), the env's class, registration and constructor kwargs
in use, the observation space, the versions of mjinspect, MuJoCo, Gymnasium, NumPy and the env's
package, and the source of mjinspect's introspection package (`mjinspect.cache.code_digest`). A
cached layout is checked again against the live env on two random states before it is used; one
that does not rebuild the observation is derived again.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import json
import warnings
from collections.abc import Callable, Collection
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from mjinspect.cache import code_digest
from mjinspect.columns import Layout
from mjinspect.introspect.report import EnvReport, ObservationReport

__all__ = ["describe", "layout"]

CacheArg = bool | str | Path


def _cache_dir(cache: CacheArg, name: str) -> Path | None:
    if cache is False:
        return None
    if cache is True:
        from mjinspect.cache import cache_dir

        return cache_dir(name)
    return Path(cache) / name


@functools.cache
def _versions() -> dict[str, str]:
    """`mjinspect.introspect.versions.versions`, read once a process (it asks the installed
    metadata)."""
    from mjinspect.introspect.versions import versions

    return versions()


def _read(path: Path) -> Any | None:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _write(path: Path, value: Any) -> None:
    from mjinspect.atomic import atomic_write_text
    from mjinspect.errors import UserError

    # an unwritable cache only costs the next call its time
    with contextlib.suppress(UserError):
        atomic_write_text(path, json.dumps(value, allow_nan=False, separators=(",", ":")))


def _env_identity(env: gym.Env) -> dict[str, Any]:
    """What, beside the compiled model, decides an env's observation: its class, registration,
    constructor kwargs in use and observation space."""
    from mjinspect.introspect.constructor import constructor_kwargs, plain
    from mjinspect.introspect.families import package_versions

    inner = env.unwrapped
    spec = inner.spec
    return {
        "class": f"{type(inner).__module__}.{type(inner).__qualname__}",
        "spec": None if spec is None else spec.id,
        "spec_kwargs": {} if spec is None else plain(dict(spec.kwargs)),
        "constructor": constructor_kwargs(inner),
        "space": repr(inner.observation_space),
        "packages": package_versions(spec),
    }


# --------------------------------------------------------------------------- describe


def describe(
    target: str,
    *,
    kwargs: dict[str, Any] | None = None,
    steps: int = 1_000,
    seed: int = 0,
    sections: Collection[str] | None = None,
    cache: CacheArg = True,
    compile_timeout: float | None = None,
) -> EnvReport:
    """Describe a task: an env id (with constructor ``kwargs``) or an MJCF/URDF file.

    The report holds the model (bodies, joints, actuators in ctrl order, tendons, sensors,
    options) and, for an env, the verified observation layout, the action layout, the reward
    terms and the statistics of a seeded random-policy rollout — what ``mjinspect describe``
    prints.

    Args:
        target: a registered env id (``"Ant-v5"``, ``"dm_control/cheetah-run-v0"``: the
            installed package that registers an id is imported when needed) or a model file.
        kwargs: the env's constructor kwargs (``{"use_contact_forces": True}``).
        steps: random-policy steps for the statistics and the reward check.
        seed: the seed of that rollout and of the reset states.
        sections: which parts to compute besides the model (``"observation"``, ``"action"``,
            ``"reward"``, ``"stats"``); None: all.
        cache: True to reuse (and keep) reports in mjinspect's cache directory, a directory to
            use instead, False to describe afresh and keep nothing.
        compile_timeout: seconds a model file may take to compile (in a forked child; default
            `mjinspect.introspect.targets.COMPILE_TIMEOUT`).

    Returns:
        The `EnvReport`; ``mjinspect.render.markdown.describe_markdown(report)`` renders it,
        ``mjinspect.report.to_jsonable(report)`` is the JSON of ``describe --format json``.

    Examples:
        >>> report = mjinspect.describe("Ant-v4")
        >>> report.observation.size, report.model.counts.nu
        (27, 8)

    Raises:
        UserError: an unknown id, a bad kwarg, a file MuJoCo cannot compile (one line; a
            ``ValueError``).
        ValueError: a section name that is not one.
    """
    from mjinspect.digest import digest
    from mjinspect.introspect.describe import SECTIONS, describe_loaded, parse_sections
    from mjinspect.introspect.model import model_digest
    from mjinspect.introspect.report import from_jsonable, to_jsonable
    from mjinspect.introspect.targets import COMPILE_TIMEOUT, import_claiming_package, load

    chosen = tuple(sorted(parse_sections(SECTIONS if sections is None else sections)))
    import_claiming_package(target)
    timeout = COMPILE_TIMEOUT if compile_timeout is None else compile_timeout
    loaded = load(target, dict(kwargs or {}), compile_timeout=timeout)
    try:
        folder = _cache_dir(cache, "reports")
        path = None
        if folder is not None:
            key = digest(
                {
                    "target": target,
                    "kwargs": dict(kwargs or {}),
                    "model": model_digest(loaded.model),
                    "env": None if loaded.env is None else _env_identity(loaded.env),
                    "versions": _versions(),
                    "code": code_digest(),
                    "steps": steps,
                    "seed": seed,
                    "sections": list(chosen),
                }
            )
            path = folder / f"{key}.json"
            data = _read(path)
            if data is not None:
                with contextlib.suppress(TypeError, ValueError, KeyError):
                    return from_jsonable(EnvReport, data)
        report = describe_loaded(loaded, steps=steps, seed=seed, sections=chosen)
    finally:
        loaded.close()
    if path is not None:
        _write(path, to_jsonable(report))
    return report


# --------------------------------------------------------------------------- layout


def _chain(env: gym.Env) -> list[gym.Wrapper]:
    """The wrappers around ``env``'s unwrapped env, outermost first."""
    out: list[gym.Wrapper] = []
    e: Any = env
    while isinstance(e, gym.Wrapper):
        out.append(e)
        e = e.env
    return out


def _flat_size(space: gym.Space) -> int:
    return int(gym.spaces.flatdim(space))


def _twin_maker(env: gym.Env) -> Callable[[], gym.Env]:
    """A function that builds a copy of ``env``'s unwrapped env, never touching ``env``: a fresh
    build from its registration, else a deep copy taken now; either with ``env``'s time limit
    (``gymnasium.make`` strips it from ``env.unwrapped.spec``, so it is read from ``env``).

    Raises (when called):
        ValueError: the env has no registration and does not deep-copy.
    """
    from mjinspect.introspect.constructor import max_episode_steps

    inner = env.unwrapped
    spec = inner.spec
    limit = max_episode_steps(env)
    if spec is not None:

        def build() -> gym.Env:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                made = gym.make(spec)
            if limit and max_episode_steps(made) is None:
                made = gym.wrappers.TimeLimit(made, limit)
            return made

        return build
    try:
        twin = copy.deepcopy(inner)
    except Exception as exc:  # noqa: BLE001 - the env holds something that does not copy
        problem = f"{type(exc).__name__}: {exc}"

        def fail() -> gym.Env:
            raise ValueError(
                "the env has no registration to build a copy from and does not deep-copy "
                f"({problem}); make it with gymnasium.make from a registered id"
            )

        return fail

    def build_copy() -> gym.Env:
        made = copy.deepcopy(twin)
        return gym.wrappers.TimeLimit(made, limit) if limit else made

    return build_copy


def _idle_maker(
    build: Callable[[], gym.Env], steps: int, seed: int
) -> Callable[[], tuple[np.ndarray, int]]:
    """A function that runs the idle-column rollout on a copy from ``build``: the mask of the
    columns constant over it (dead ones included) and how many resets it made."""
    from mjinspect.introspect.observation.liveness import rollout_resets
    from mjinspect.introspect.rollout import rollout_stats

    def run() -> tuple[np.ndarray, int]:
        copy_ = build()
        try:
            stats = rollout_stats(copy_, steps=steps, seed=seed)
        finally:
            copy_.close()
        return np.asarray(stats.min) == np.asarray(stats.max), rollout_resets(stats)

    return run


def _readable(env: gym.Env) -> bool:
    """Whether ``env``'s observation can be read as it is: not before the first reset for envs
    that set their goal there (PointMaze raises, Fetch returns an empty ``desired_goal``). When
    it cannot, a reset copy is probed instead; an observation mjinspect cannot lay out in any
    state (camera images …) raises there."""
    from mjinspect.introspect.observation.probe import observed

    try:
        observed(env)
    except Exception:  # noqa: BLE001 - the env's own code, or a sample unlike its space
        return False
    return True


def _base_layout(env: gym.Env, *, steps: int, seed: int, cache: CacheArg, target: str) -> Layout:
    """The layout of ``env.unwrapped``'s own observation, from the cache when it still holds."""
    from mjinspect.introspect.physics import find_physics

    inner = env.unwrapped
    physics = find_physics(inner)
    if physics is None:
        raise ValueError(
            f"{type(inner).__name__} holds no MjModel and MjData: mjinspect lays out the "
            "observations of MuJoCo envs"
        )
    build = _twin_maker(env)
    probe_env: gym.Env = inner
    twin: gym.Env | None = None
    if not _readable(inner):  # probe a copy, reset with the seed: ``env`` is not touched
        twin = build()
        twin.reset(seed=seed)
        probe_env = twin.unwrapped
    try:
        return _probed_layout(
            inner, probe_env, build, steps=steps, seed=seed, cache=cache, target=target
        )
    finally:
        if twin is not None:
            twin.close()


def _probed_layout(
    inner: gym.Env,
    probe_env: gym.Env,
    build: Callable[[], gym.Env],
    *,
    steps: int,
    seed: int,
    cache: CacheArg,
    target: str,
) -> Layout:
    from mjinspect.digest import digest
    from mjinspect.introspect.model import model_digest
    from mjinspect.introspect.observation import observation_report
    from mjinspect.introspect.observation.verify import check_layout
    from mjinspect.introspect.physics import find_physics

    physics = find_physics(inner)
    assert physics is not None
    folder = _cache_dir(cache, "layouts")
    path = None
    report: ObservationReport | None = None
    idle: tuple[np.ndarray, int] | None = None
    if folder is not None:
        key = digest(
            {
                "model": model_digest(physics.model),
                "env": _env_identity(inner),
                "versions": _versions(),
                "code": code_digest(),
                "steps": steps,
                "seed": seed,
            }
        )
        # a pickle, not JSON: read back in a millisecond, where decoding JSON into the report
        # dataclasses takes tens (Humanoid's 348 rows); it is checked on the env all the same
        path = folder / f"{key}.pickle"
        cached = _read_entry(path)
        # still the env's observation? rebuilt on two random states, or derived again
        if (
            cached is not None
            and check_layout(probe_env, cached[0].rows, states=2, seed=seed).within.all()
        ):
            report, idle = cached
    if report is None:
        report = observation_report(probe_env, seed=seed)
        if path is not None:
            _write_entry(path, report, None)
    if idle is not None:
        mask, resets = idle
        return Layout.from_report(
            report, target=target, idle=mask, idle_steps=steps, idle_resets=resets
        )
    run = _idle_maker(build, steps, seed)
    fresh = report
    lay: Layout | None = None

    def idle_and_keep() -> np.ndarray:
        mask, resets = run()
        if lay is not None:
            lay.idle_resets = resets
        if path is not None:
            _write_entry(path, fresh, (mask, resets))
        return mask

    lay = Layout.from_report(report, target=target, idle=idle_and_keep, idle_steps=steps)
    return lay


def _read_entry(path: Path) -> tuple[ObservationReport, tuple[np.ndarray, int] | None] | None:
    """A layout cache entry (the report, and the idle mask with its rollout's resets if known);
    None when it is missing, unreadable or not one."""
    import pickle

    try:
        value = pickle.loads(path.read_bytes())
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError, TypeError):
        return None
    if not (isinstance(value, tuple) and len(value) == 2):
        return None
    report, idle = value
    if not isinstance(report, ObservationReport):
        return None
    if idle is not None and not (
        isinstance(idle, tuple)
        and len(idle) == 2
        and isinstance(idle[0], np.ndarray)
        and idle[0].shape == (report.size,)
        and isinstance(idle[1], int)
    ):
        return None
    return report, idle


def _write_entry(
    path: Path, report: ObservationReport, idle: tuple[np.ndarray, int] | None
) -> None:
    import pickle

    from mjinspect.atomic import atomic_write_bytes
    from mjinspect.errors import UserError

    kept = None if idle is None else (np.asarray(idle[0], dtype=bool), int(idle[1]))
    data = pickle.dumps((report, kept))
    with contextlib.suppress(UserError):  # an unwritable cache only costs the next call its time
        atomic_write_bytes(path, data)


def layout(
    env_or_id: gym.Env | Any | str,
    *,
    kwargs: dict[str, Any] | None = None,
    steps: int = 1_000,
    seed: int = 0,
    cache: CacheArg = True,
) -> Layout:
    """The named, verified observation columns of an env (or of an env id, built for the call).

    ``layout(env).names[i]`` names index ``i`` of the flattened observation (``qpos.rootz``,
    ``cfrc_ext.torso.torque_x``, ``desired_goal.goal.0`` …; see `mjinspect.columns`). The layout of
    a wrapped env is true of what the wrapper returns: mjinspect's own wrappers
    (`mjinspect.wrappers`) select or regroup columns, and any other wrapper that keeps the
    observation's flat size (``TimeLimit``, ``NormalizeObservation``, ``FlattenObservation`` of a
    ``Dict``) leaves the names as they are. A ``SyncVectorEnv`` has its envs' layout (columns are
    the last axis of its batches).

    The env itself is not stepped or reset: probing restores its ``MjData`` exactly.
    ``layout.dead`` (``select(dead=…)``) is proved from the model and the probes, without a
    rollout, and ``layout.dead_rules`` names the rule behind each dead column: ``constant``
    (padding, a value the env writes that nothing moves), ``world_body`` (``cfrc_ext``, ``cvel``,
    ``cinert`` of the world body), ``untouchable_body`` (``cfrc_ext`` of a body no contact,
    connect/weld equality or ``xfrc_applied`` can reach) or ``unactuated_dof``
    (``qfrc_actuator`` of a dof no actuator reaches); see
    `mjinspect.introspect.observation.liveness`.
    ``layout.idle`` (``select(idle=…)``) is the other columns that stayed still over a seeded
    random rollout of ``steps`` steps, with its resets and the env's time limit: it runs on a
    copy, the first time it is asked for.

    Args:
        env_or_id: a Gymnasium env (wrapped or not) or a registered id.
        kwargs: constructor kwargs, for an id only.
        steps: random-policy steps of the idle-column rollout (as ``mjinspect obs --steps``).
        seed: the seed of the probe's random states and of that rollout.
        cache: True to reuse layouts in mjinspect's cache directory, a directory to use
            instead, False for none.

    Examples:
        >>> import mjinspect
        >>> mjinspect.layout("HalfCheetah-v5").names[:3]
        ('qpos.rootz', 'qpos.rooty', 'qpos.bthigh')

    Raises:
        ValueError: kwargs given with an env; an env with no MuJoCo physics; a wrapper that
            changes the observation's size in a way mjinspect cannot follow.
        UserError: an unknown id or a bad kwarg (one line).
        LayoutError: an observation mjinspect cannot lay out (camera images …).
    """
    if isinstance(env_or_id, str):
        from mjinspect.introspect.targets import import_claiming_package, load_env

        import_claiming_package(env_or_id)
        built = load_env(env_or_id, dict(kwargs or {}))
        try:
            built.reset(seed=seed)  # this env is ours: its reset state is the seeded one
            return layout(built, steps=steps, seed=seed, cache=cache)
        finally:
            built.close()
    if kwargs:
        raise ValueError("kwargs apply to an env id; this env is already built with its own")
    env = env_or_id
    if isinstance(env, gym.vector.VectorEnv):
        envs = getattr(env, "envs", None)
        if not envs:
            raise ValueError(
                f"{type(env).__name__} keeps its envs in other processes: give layout() the id "
                "and kwargs, or one env made the same way"
            )
        return layout(envs[0], steps=steps, seed=seed, cache=cache)
    if not isinstance(env, gym.Env):
        raise ValueError(f"layout() takes a Gymnasium env or an env id, not {type(env).__name__}")
    target = (
        env.unwrapped.spec.id if env.unwrapped.spec is not None else type(env.unwrapped).__name__
    )
    lay = _base_layout(env, steps=steps, seed=seed, cache=cache, target=target)
    for wrapper in reversed(_chain(env)):
        follow = getattr(wrapper, "mjinspect_layout", None)
        if callable(follow):
            lay = follow(lay)
            continue
        size = _flat_size(wrapper.observation_space)
        if size != lay.size:
            raise ValueError(
                f"{type(wrapper).__name__} changes the observation from {lay.size} to {size} "
                "values, which mjinspect cannot name; apply mjinspect.wrappers outside it or "
                "call layout() on the env inside it"
            )
    return lay
