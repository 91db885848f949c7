"""Sweeps planned before any training: runs, their keys, and the groups that share a process.

**A sweep** is the product of a grid of config values and the seeds, for one algorithm, env (id
and kwargs), preset, fixed overrides and budget. `plan_sweep` checks everything it can before
any training: the algorithm, the preset, every override and grid name and value (against the
config field's type), the env, the results directory, and each agent's preflight (for the tabular
agents: the rollout statistics and a table layout that fits the memory cap).

A run's **key** is the first 16 hex digits of the SHA-256 of the canonical JSON of (env id, env
kwargs, algorithm, full config, seed, budget); its record is ``<results>/<env id>/<algo>/<key>
.json``. Runs that share env, algorithm, budget and every config field outside the agent's
``LOCKSTEP_FIELDS`` form a group, which the tabular agents train in lockstep in one process.
A reproduction (``reproduces``: the same run again under the installed agent, recorded beside
the record it reproduces) adds that record's key and the installed agent's version to the hash.
"""

from __future__ import annotations

import dataclasses
import itertools
import os
import re
import tempfile
import types
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from mjinspect.agents import registry
from mjinspect.agents.registry import AlgoSpec, Budget, Preflight
from mjinspect.bench.envs import make_env as make_env  # re-exported: its old home
from mjinspect.bench.envs import prepare_env
from mjinspect.bench.errors import (
    BadSettingValue,
    BenchError,
    EmptyGrid,
    NoAlgorithm,
    NoSeeds,
    SettingTwice,
    TooSmall,
    TwoBudgets,
    UnknownSetting,
    Unwritable,
)
from mjinspect.bench.record import Reproduction, setting_label
from mjinspect.digest import canonical_json, digest

DEFAULT_ENV = "HalfCheetah-v5"  # the paper's task


def safe_name(text: str) -> str:
    """``text`` as one path component: runs of other characters than ``A-Za-z0-9._-`` become _."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text) or "_"


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: everything its record is a function of."""

    env_id: str
    env_kwargs: dict[str, Any]
    algo: str
    preset: str
    overrides: dict[str, Any]  # the values the sweep set or swept, for labels
    config: Any
    seed: int
    budget: Budget
    reproduces: Reproduction | None = None  # the record this run trains again, if any

    @property
    def key(self) -> str:
        """Stable hash of (env id, kwargs, algorithm, full config, seed, budget), and for a
        reproduction the reproduced record's key and the installed agent's version."""
        payload: dict[str, Any] = {
            "env_id": self.env_id,
            "env_kwargs": self.env_kwargs,
            "algo": self.algo,
            "config": self.config,
            "seed": self.seed,
            "budget": self.budget,
        }
        if self.reproduces is not None:  # beside the record, not in its place
            payload["reproduces"] = self.reproduces.key
            payload["agent_version"] = registry.get(self.algo).version
        return digest(payload)[:16]

    @property
    def setting(self) -> str:
        """``paper alpha=0.1``: the preset and what the sweep changed."""
        return setting_label(self.preset, self.overrides)

    @property
    def label(self) -> str:
        """``paper alpha=0.1 seed 0``."""
        return f"{self.setting} seed {self.seed}"

    def path(self, results_dir: str | os.PathLike[str]) -> Path:
        """Where its record is (or will be) under ``results_dir``."""
        return Path(results_dir) / safe_name(self.env_id) / self.algo / f"{self.key}.json"


@dataclass(frozen=True)
class Group:
    """Runs still to do that may share a process, and their preflight."""

    runs: tuple[RunSpec, ...]
    preflight: Preflight


@dataclass(frozen=True)
class SweepPlan:
    """A checked sweep: every run, those already recorded, and the groups left to train."""

    algo: str
    runs: tuple[RunSpec, ...]
    done: tuple[RunSpec, ...]
    groups: tuple[Group, ...]
    results_dir: Path

    @property
    def todo(self) -> tuple[RunSpec, ...]:
        """The runs without a record, group by group."""
        return tuple(r for g in self.groups for r in g.runs)


# --------------------------------------------------------------------------- checks


def check_writable(directory: Path) -> None:
    """Make ``directory`` and write a file in it, or raise `Unwritable`."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=".write-check.", suffix=".tmp")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise Unwritable(directory, str(exc.strerror or exc)) from None


def algo_spec(algo: str | None) -> AlgoSpec:
    """The registered algorithm ``algo``.

    Raises:
        BenchError: none named (`NoAlgorithm`), an unknown name, or one not available here.
    """
    if not algo:
        raise NoAlgorithm(registry.names())
    try:
        return registry.get(algo)
    except KeyError as exc:
        raise BenchError(str(exc.args[0])) from None
    except ImportError as exc:
        raise BenchError(f"algorithm '{algo}' is not available here: {exc}") from None


def settable_hints(algo: str | None) -> dict[str, Any]:
    """The config fields of ``algo`` a sweep may set, in field order, with their type hints."""
    spec = algo_spec(algo)
    hints = typing.get_type_hints(spec.config_cls)
    return {name: hints[name] for name in spec.settable_fields()}


def type_name(hint: Any) -> str:
    """A config field's type in words: ``float``, ``one of minmax|std``, ``a list of int …``."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is Literal:
        return "one of " + "|".join(str(a) for a in args)
    if origin in (typing.Union, types.UnionType):
        return " or ".join("none" if a is type(None) else type_name(a) for a in args)
    if origin is tuple:
        return f"a list of {type_name(args[0])} like 400,300 or [400,300]"
    return getattr(hint, "__name__", str(hint))


def coerce_setting(value: Any, hint: Any) -> Any:
    """``value`` (already typed: from Python or TOML) as a value of the field type ``hint``.

    Ints become floats for a float field and integral floats ints for an int field, lists become
    tuples; nothing is parsed from text, so ``"0.1"`` is no float. Raises ValueError.
    """
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is Literal:
        for choice in args:
            if type(choice) is type(value) and choice == value:
                return choice
        raise ValueError
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        for arg in args:
            if arg is type(None):
                continue
            try:
                return coerce_setting(value, arg)
            except ValueError:
                continue
        raise ValueError
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            raise ValueError
        return tuple(coerce_setting(v, args[0]) for v in value)
    if isinstance(value, bool) != (hint is bool):
        raise ValueError
    if hint is bool:
        return value
    if hint is int and isinstance(value, (int, float)):
        if float(value) != int(value):
            raise ValueError
        return int(value)
    if hint is float and isinstance(value, (int, float)):
        return float(value)
    if hint is str and isinstance(value, str):
        return value
    raise ValueError


def _typed(algo: str, hints: Mapping[str, Any], name: str, value: Any) -> Any:
    if name not in hints:
        raise UnknownSetting(algo, name, list(hints))
    try:
        return coerce_setting(value, hints[name])
    except (ValueError, TypeError, OverflowError):
        raise BadSettingValue(name, value, type_name(hints[name])) from None


def _grid_points(
    algo: str, hints: Mapping[str, Any], fixed: Mapping[str, Any], grid: Mapping[str, Sequence[Any]]
) -> list[dict[str, Any]]:
    axes: dict[str, list[Any]] = {}
    for name, values in grid.items():
        if name in fixed:
            raise SettingTwice(name)
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
            raise BadSettingValue(name, values, "a list of values to sweep")
        typed = [_typed(algo, hints, name, v) for v in values]
        if not typed:
            raise EmptyGrid(name)
        # equal values sweep once (0.1 and 0.10 are one run)
        axes[name] = list(dict.fromkeys(typed))
    return [dict(zip(axes, combo, strict=True)) for combo in itertools.product(*axes.values())]


def _group_key(spec: AlgoSpec, run: RunSpec) -> str:
    shared = spec.group_key(run.config) if spec.group_key is not None else run.key
    return canonical_json([run.env_id, run.env_kwargs, run.algo, run.budget, repr(shared)])


# --------------------------------------------------------------------------- plans


def plan_sweep(
    *,
    algo: str | None,
    env_id: str | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    preset: str = "default",
    seeds: Sequence[int] = (0,),
    episodes: int | None = None,
    steps: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    grid: Mapping[str, Sequence[Any]] | None = None,
    results_dir: str | os.PathLike[str] = "results",
    check: bool = True,
    reproduces: Reproduction | None = None,
) -> SweepPlan:
    """Check a sweep and list its runs, before any training.

    Args:
        algo: a registered algorithm (`mjinspect.agents.registry.names`).
        env_id: a Gymnasium MuJoCo id (default ``HalfCheetah-v5``, the paper's task).
        env_kwargs: env constructor kwargs.
        preset: a preset of the algorithm.
        seeds: one run per seed and grid point.
        episodes: an episode budget; with ``steps``, at most one (default: the preset's).
        steps: an env step budget.
        overrides: config field → value, for every run (``{"alpha": 0.1}``); values are typed
            (``coerce_setting``): 1 is a fine float, ``"0.1"`` is not.
        grid: config field → values to sweep; the runs are the product of all grids.
        results_dir: where records live.
        check: False only lists the runs and which are recorded: no env is made, the results
            directory is not checked for writing and the groups carry no preflight facts.
        reproduces: the record the (single) run trains again under the installed agent, to be
            recorded beside it under its own key.

    Returns:
        The `SweepPlan`.

    Raises:
        BenchError: anything that would make a run fail, in one line; the subclasses in
            `mjinspect.bench.errors` say which setting.
    """
    spec = algo_spec(algo)
    name = spec.name
    if preset not in spec.presets:
        raise BenchError(
            f"unknown preset '{preset}' for {name}: choose one of {', '.join(spec.presets)}"
        )
    if episodes is not None and steps is not None:
        raise TwoBudgets()
    for setting, value in (("episodes", episodes), ("steps", steps)):
        if value is not None and value < 1:
            raise TooSmall(setting, value)
    budget = (
        Budget(episodes=episodes, steps=steps)
        if episodes is not None or steps is not None
        else spec.budgets[preset]
    )
    if not seeds:
        raise NoSeeds()
    if any(s < 0 for s in seeds):
        raise BenchError("seeds must be non-negative integers")
    hints = settable_hints(name)
    fixed = {k: _typed(name, hints, k, v) for k, v in (overrides or {}).items()}
    points = _grid_points(name, hints, fixed, grid or {})
    env_id = env_id or DEFAULT_ENV
    env_kwargs = dict(env_kwargs or {})
    results = Path(results_dir)

    runs: list[RunSpec] = []
    for point in points:
        values = {**fixed, **point}
        try:
            cfg = dataclasses.replace(spec.presets[preset], **values)
        except (TypeError, ValueError) as exc:
            raise BenchError(f"bad setting for {name}: {exc}") from None
        for seed in seeds:
            run = RunSpec(env_id, env_kwargs, name, preset, values, cfg, int(seed), budget)
            runs.append(dataclasses.replace(run, reproduces=reproduces))
    if check:
        check_writable(results)
    done = tuple(r for r in runs if r.path(results).exists())
    todo = [r for r in runs if not r.path(results).exists()]

    groups: dict[str, list[RunSpec]] = {}
    for run in todo:
        groups.setdefault(_group_key(spec, run), []).append(run)
    if not check:
        return SweepPlan(
            name,
            tuple(runs),
            done,
            tuple(Group(tuple(m), Preflight()) for m in groups.values()),
            results,
        )
    planned: list[Group] = []
    keep = spec.keeps_goal_dict
    env = prepare_env(env_id, env_kwargs, keep_goal_dict=keep).env if groups else None
    try:
        for members in groups.values():
            flight = Preflight()
            if spec.preflight is not None:
                try:
                    flight = spec.preflight(env, members[0].config)
                except ValueError as exc:
                    raise BenchError(f"{name} on {env_id}: {exc}") from None
            planned.append(Group(tuple(members), flight))
    finally:
        if env is not None:
            env.close()
    return SweepPlan(name, tuple(runs), done, tuple(planned), results)
