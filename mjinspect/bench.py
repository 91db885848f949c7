"""Benchmark sweeps of the reference agents: planning, running, resuming, recording, reporting.

**A sweep** is the product of ``--grid`` values and ``--seeds`` for one algorithm, env (id and
kwargs), preset, ``--set`` overrides and budget. `plan_sweep` checks everything it can before any
training: the algorithm, the preset, every ``--set``/``--grid`` name and value (parsed by the
config field's type), the env, the results directory, and each agent's preflight (for the tabular
agents: the rollout statistics and a table layout that fits the memory cap).

**Run records.** One JSON file per run at ``<results>/<env id>/<algo>/<key>.json``, where ``key``
is the first 16 hex digits of the SHA-256 of the canonical JSON of (env id, env kwargs, algorithm,
full config, seed, budget). It holds the full config, the command, library versions, per-episode
returns, lengths, termination flags, env steps and per-episode sums of every ``reward_*`` info
term, the evaluation returns against env steps, the agent's notes, and under ``"timing"`` the
wall time, env steps/s, peak resident memory (``ru_maxrss`` of the process that trained it) and
how many runs shared that process. Everything outside ``"timing"`` is a function of the run's
inputs: one seed gives the same record, alone or batched with other runs. Files are written
atomically (temporary file, fsync, rename), so a killed sweep leaves finished records whole and
none half-written; a rerun skips every run whose record exists.

**Execution.** Runs that share env, algorithm, budget and every config field outside the agent's
``LOCKSTEP_FIELDS`` form a group, trained in lockstep in one process when the agent supports it
(the tabular agents), in chunks whose tables together fit ``max_table_bytes``. ``jobs > 1``
spreads chunks over that many worker processes (``forkserver``), splitting groups so every worker
has work.

**Summaries.** Over the seeds of one configuration: the final training return (mean return of the
last 10% of training episodes, at least one), the final evaluation return (mean of the last
evaluation's episodes), wall time and env steps/s; each as mean ± sample standard deviation
(``ddof=1``; none for a single seed). `write_report` renders them as Markdown through the
``bench/`` templates, with learning-curve PNGs: per seed, training returns smoothed by a moving
average over ``max(1, episodes // 50)`` episodes and evaluation returns, each interpolated onto a
common env-step grid over the steps every seed reached; the line is the mean over seeds and the
band ± one standard deviation.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import hashlib
import importlib.metadata
import itertools
import json
import math
import multiprocessing
import os
import platform
import queue
import re
import resource
import shlex
import sys
import tempfile
import time
import types
import typing
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np

from mjinspect.agents import registry
from mjinspect.agents.common import TrainResult, checkpoint_summary_path
from mjinspect.agents.registry import AlgoSpec, Budget, Preflight
from mjinspect.errors import UserError
from mjinspect.render.fmt import count
from mjinspect.report import to_jsonable

RECORD_SCHEMA = "mjinspect-bench-run/1"
DEFAULT_ENV = "HalfCheetah-v5"  # the paper's task
FINAL_FRACTION = 0.1  # final training return: mean of the last 10% of episodes


class BenchError(UserError):
    """A bench request that cannot run; one line naming the problem and what to do."""


# --------------------------------------------------------------------------- envs and parsing


def make_env(env_id: str, kwargs: Mapping[str, Any]) -> Any:
    """Build the env through `mjinspect.targets.load_env`; failures become `BenchError`."""
    from mjinspect.targets import load_env

    try:
        return load_env(env_id, dict(kwargs))
    except UserError as exc:
        raise BenchError(str(exc)) from None


def parse_env_kwargs(items: Iterable[str]) -> dict[str, Any]:
    """``--kw name=value`` items (values are Python literals, else strings)."""
    from mjinspect.targets import parse_kwargs

    try:
        return parse_kwargs(items)
    except UserError as exc:
        raise BenchError(str(exc)) from None


def parse_seeds(text: str) -> tuple[int, ...]:
    """``"0,1,2"`` or ``"0-4"`` (inclusive) or a mix → seeds, without duplicates."""
    seeds: list[int] = []
    for part in (p.strip() for p in text.split(",")):
        m = re.fullmatch(r"(\d+)\s*-\s*(\d+)", part)
        if m and int(m.group(1)) <= int(m.group(2)):
            seeds.extend(range(int(m.group(1)), int(m.group(2)) + 1))
        elif re.fullmatch(r"\d+", part):
            seeds.append(int(part))
        else:
            raise BenchError(f"bad --seeds '{text}': write non-negative integers like 0,1,2 or 0-4")
    return tuple(dict.fromkeys(seeds))


_SIZE = {"k": 1 << 10, "m": 1 << 20, "g": 1 << 30}


def _type_name(hint: Any) -> str:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is Literal:
        return "one of " + "|".join(str(a) for a in args)
    if origin in (typing.Union, types.UnionType):
        return " or ".join("none" if a is type(None) else _type_name(a) for a in args)
    if origin is tuple:
        return f"a list of {_type_name(args[0])} like 400,300 or [400,300]"
    return getattr(hint, "__name__", str(hint))


def _coerce(raw: str, hint: Any) -> Any:
    """``raw`` as a value of type ``hint``; raises ValueError."""
    text = raw.strip()
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is Literal:
        for choice in args:
            if str(choice) == text:
                return choice
        raise ValueError
    if origin in (typing.Union, types.UnionType):
        if text.lower() in ("none", "null") and type(None) in args:
            return None
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _coerce(text, arg)
            except ValueError:
                continue
        raise ValueError
    if origin is tuple:
        inner = text.strip("[]() ")
        parts = [p for p in re.split(r"[,x\s]+", inner) if p]
        return tuple(_coerce(p, args[0]) for p in parts)
    if hint is bool:
        low = text.lower()
        if low in ("true", "1", "yes", "on"):
            return True
        if low in ("false", "0", "no", "off"):
            return False
        raise ValueError
    if hint is int:
        m = re.fullmatch(r"([0-9_.eE+]+)\s*([kKmMgG](?:i?[bB])?)?", text)
        if not m:
            raise ValueError
        number = float(m.group(1)) if re.search(r"[.eE]", m.group(1)) else int(m.group(1))
        if m.group(2):  # binary multiples: 512M, 512MiB and 512MB are all 512 · 2**20
            number = number * _SIZE[m.group(2).lower().rstrip("b").rstrip("i")]
        if float(number) != int(number):
            raise ValueError
        return int(number)
    if hint is float:
        return float(text)
    if hint is str:
        return text
    raise ValueError


def _field_hints(spec: AlgoSpec) -> dict[str, Any]:
    hints = typing.get_type_hints(spec.config_cls)
    return {name: hints[name] for name in spec.settable_fields()}


def _split_values(text: str) -> list[str]:
    """Split ``v1,v2,…`` on commas outside brackets."""
    out, depth, cur = [], 0, []
    for ch in text:
        if ch in "[(":
            depth += 1
        elif ch in "])":
            depth -= 1
        if ch == "," and depth == 0:
            out.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    out.append("".join(cur))
    return [v.strip() for v in out]


def _assignment(item: str, option: str, hints: Mapping[str, Any], algo: str) -> tuple[str, str]:
    name, sep, raw = item.partition("=")
    name = name.strip()
    if not sep or not name:
        raise BenchError(f"bad {option} '{item}': write name=value")
    if name not in hints:
        raise BenchError(
            f"unknown {option} name '{name}' for {algo}: valid names are {', '.join(hints)}"
        )
    return name, raw


def _value(name: str, raw: str, hint: Any, option: str) -> Any:
    try:
        return _coerce(raw, hint)
    except (ValueError, KeyError, IndexError):
        raise BenchError(f"bad {option} {name}={raw}: expected {_type_name(hint)}") from None


def parse_overrides(
    spec: AlgoSpec, sets: Sequence[str], grid: Sequence[str]
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """``--set`` and ``--grid`` items → fixed overrides and the grid points (a product).

    Raises:
        BenchError: an unknown name (the message lists the valid ones), a value of the wrong
            type, a name given twice, or an empty grid.
    """
    hints = _field_hints(spec)
    fixed: dict[str, Any] = {}
    for item in sets:
        name, raw = _assignment(item, "--set", hints, spec.name)
        if name in fixed:
            raise BenchError(f"--set {name} is given twice; keep one")
        fixed[name] = _value(name, raw, hints[name], "--set")
    axes: dict[str, list[Any]] = {}
    for item in grid:
        name, raw = _assignment(item, "--grid", hints, spec.name)
        if name in fixed or name in axes:
            raise BenchError(f"{name} is given twice in --set/--grid; keep one")
        values = [_value(name, v, hints[name], "--grid") for v in _split_values(raw) if v]
        if not values:
            raise BenchError(f"--grid {name} has no values: write {name}=v1,v2,…")
        axes[name] = list(dict.fromkeys(values))
    points = [dict(zip(axes, combo, strict=True)) for combo in itertools.product(*axes.values())]
    return fixed, points


# --------------------------------------------------------------------------- runs and plans


def _canonical(value: Any) -> str:
    return json.dumps(to_jsonable(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


def _safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text) or "_"


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: everything its record is a function of."""

    env_id: str
    env_kwargs: dict[str, Any]
    algo: str
    preset: str
    overrides: dict[str, Any]  # values set by --set/--grid, for labels
    config: Any
    seed: int
    budget: Budget

    @property
    def key(self) -> str:
        """Stable hash of (env id, kwargs, algorithm, full config, seed, budget)."""
        payload = {
            "env_id": self.env_id,
            "env_kwargs": self.env_kwargs,
            "algo": self.algo,
            "config": self.config,
            "seed": self.seed,
            "budget": self.budget,
        }
        return hashlib.sha256(_canonical(payload).encode()).hexdigest()[:16]

    @property
    def label(self) -> str:
        """``paper alpha=0.1 seed 0``."""
        parts = [self.preset] + [f"{k}={v}" for k, v in self.overrides.items()]
        return " ".join(parts) + f" seed {self.seed}"

    def path(self, results_dir: Path) -> Path:
        return Path(results_dir) / _safe_name(self.env_id) / self.algo / f"{self.key}.json"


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
        return tuple(r for g in self.groups for r in g.runs)


def _check_writable(results_dir: Path) -> None:
    try:
        results_dir.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=results_dir, prefix=".write-check.", suffix=".tmp")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise BenchError(
            f"cannot write results to '{results_dir}': {exc.strerror or exc}; "
            "choose a writable --results directory"
        ) from None


def _group_key(spec: AlgoSpec, run: RunSpec) -> str:
    shared = spec.group_key(run.config) if spec.group_key is not None else run.key
    return _canonical([run.env_id, run.env_kwargs, run.algo, run.budget, repr(shared)])


def plan_sweep(
    *,
    algo: str | None,
    env_id: str | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    preset: str = "default",
    seeds: Sequence[int] = (0,),
    episodes: int | None = None,
    steps: int | None = None,
    sets: Sequence[str] = (),
    grid: Sequence[str] = (),
    results_dir: str | os.PathLike[str] = "results",
    check: bool = True,
) -> SweepPlan:
    """Check a sweep and list its runs, before any training.

    Args:
        algo: a registered algorithm (`mjinspect.agents.registry.names`).
        env_id: a Gymnasium MuJoCo id (default ``HalfCheetah-v5``, the paper's task).
        env_kwargs: env constructor kwargs.
        preset: a preset of the algorithm.
        seeds: one run per seed and grid point.
        episodes, steps: the budget (at most one; default: the preset's).
        sets: ``name=value`` config overrides.
        grid: ``name=v1,v2,…`` values to sweep (the product of all grids).
        results_dir: where records live.
        check: False only lists the runs and which are recorded: no env is made, the results
            directory is not checked for writing and the groups carry no preflight facts.

    Returns:
        The `SweepPlan`.

    Raises:
        BenchError: anything that would make a run fail, in one line.
    """
    if not algo:
        raise BenchError(f"choose an algorithm with --algo {'|'.join(registry.names())}")
    try:
        spec = registry.get(algo)
    except KeyError as exc:
        raise BenchError(str(exc.args[0])) from None
    except ImportError as exc:
        raise BenchError(f"algorithm '{algo}' is not available here: {exc}") from None
    if preset not in spec.presets:
        raise BenchError(
            f"unknown preset '{preset}' for {algo}: choose one of {', '.join(spec.presets)}"
        )
    if episodes is not None and steps is not None:
        raise BenchError("give one budget: --episodes N or --steps N, not both")
    for name, value in (("--episodes", episodes), ("--steps", steps)):
        if value is not None and value < 1:
            raise BenchError(f"{name} must be at least 1, got {value}")
    budget = (
        Budget(episodes=episodes, steps=steps)
        if episodes is not None or steps is not None
        else spec.budgets[preset]
    )
    if not seeds:
        raise BenchError("give at least one seed (--seeds 0,1,2)")
    if any(s < 0 for s in seeds):
        raise BenchError("seeds must be non-negative integers")
    fixed, points = parse_overrides(spec, sets, grid)
    env_id = env_id or DEFAULT_ENV
    env_kwargs = dict(env_kwargs or {})
    results = Path(results_dir)

    runs: list[RunSpec] = []
    for point in points:
        overrides = {**fixed, **point}
        try:
            cfg = dataclasses.replace(spec.presets[preset], **overrides)
        except (TypeError, ValueError) as exc:
            raise BenchError(f"bad setting for {algo}: {exc}") from None
        for seed in seeds:
            runs.append(
                RunSpec(env_id, env_kwargs, algo, preset, overrides, cfg, int(seed), budget)
            )
    if check:
        _check_writable(results)
    done = tuple(r for r in runs if r.path(results).exists())
    todo = [r for r in runs if not r.path(results).exists()]

    groups: dict[str, list[RunSpec]] = {}
    for run in todo:
        groups.setdefault(_group_key(spec, run), []).append(run)
    if not check:
        return SweepPlan(
            algo,
            tuple(runs),
            done,
            tuple(Group(tuple(m), Preflight()) for m in groups.values()),
            results,
        )
    planned: list[Group] = []
    env = make_env(env_id, env_kwargs) if groups else None
    try:
        for members in groups.values():
            flight = Preflight()
            if spec.preflight is not None:
                try:
                    flight = spec.preflight(env, members[0].config)
                except ValueError as exc:
                    raise BenchError(f"{algo} on {env_id}: {exc}") from None
            planned.append(Group(tuple(members), flight))
    finally:
        if env is not None:
            env.close()
    return SweepPlan(algo, tuple(runs), done, tuple(planned), results)


# --------------------------------------------------------------------------- progress


class Progress(Protocol):
    """What `run_sweep` reports while it trains (the CLI draws a progress bar from it)."""

    def run_started(self, run: RunSpec, *, total: int, unit: str) -> None: ...

    def episode(self, run: RunSpec, *, episode: int, ret: float, env_steps: int) -> None: ...

    def run_finished(self, run: RunSpec, record: dict[str, Any]) -> None: ...

    def run_skipped(self, run: RunSpec, *, reason: str) -> None: ...


# --------------------------------------------------------------------------- records


def versions() -> dict[str, str]:
    """Versions of the libraries a record depends on."""
    out = {"python": platform.python_version()}
    for dist in ("mujoco", "gymnasium", "numpy", "mjinspect"):
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


# The libraries whose versions change what a run computes (python and mjinspect are kept in the
# record too, but a run is reproducible across them as long as these stay the same).
_PHYSICS_LIBRARIES = ("mujoco", "gymnasium", "numpy")


def version_drift(plan: SweepPlan) -> dict[str, tuple[tuple[str, ...], str]]:
    """Libraries whose installed version differs from that of a recorded run of ``plan``.

    Maps each such library to (the versions found in the recorded runs, the installed version),
    so a sweep resumed after an upgrade can say that its records would mix versions.
    """
    now = versions()
    seen: dict[str, set[str]] = {}
    for run in plan.done:
        try:
            recorded = json.loads(run.path(plan.results_dir).read_text()).get("versions", {})
        except (OSError, ValueError):
            continue
        for lib in _PHYSICS_LIBRARIES:
            if lib in recorded and recorded[lib] != now[lib]:
                seen.setdefault(lib, set()).add(str(recorded[lib]))
    return {lib: (tuple(sorted(v)), now[lib]) for lib, v in seen.items()}


def _is_numpys(filepath: str | None) -> bool:
    """Whether a loaded library is numpy's own: inside its package, or its wheel's numpy.libs."""
    if not filepath:
        return False
    here = Path(np.__file__).resolve().parent
    lib = Path(filepath).resolve()
    return lib.is_relative_to(here) or lib.parent == here.with_name(here.name + ".libs")


def machine() -> dict[str, Any]:
    """The CPU and the BLAS kernel a record was trained with.

    Float32 training is bit-identical for one seed only on one BLAS build, thread count and CPU
    kernel: OpenBLAS picks its matrix kernels per CPU model (e.g. SkylakeX with AVX-512, or
    Haswell), and their roundings differ, so the same seed on another machine may learn
    differently. The record says which it was.
    """
    from threadpoolctl import threadpool_info

    cpu = platform.processor() or platform.machine()
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    loaded = [i for i in threadpool_info() if i.get("user_api") == "blas"]
    # numpy's own BLAS is the one training uses; others (scipy's, loaded by an import elsewhere in
    # the process) are not. Where numpy's cannot be told apart (a system BLAS), all are listed.
    own = [i for i in loaded if _is_numpys(i.get("filepath"))]
    blas = [
        {k: i.get(k) for k in ("internal_api", "version", "architecture", "num_threads")}
        for i in (own or loaded)
    ]
    return {"cpu": cpu, "cores": os.cpu_count(), "blas": blas}


def peak_rss_bytes() -> int:
    """Peak resident memory of this process (``ru_maxrss``; KiB on Linux, bytes on macOS)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)


def build_record(
    run: RunSpec,
    result: TrainResult,
    *,
    wall_time: float,
    lockstep_runs: int,
    command: str,
) -> dict[str, Any]:
    """The JSON-able run record (see the module docstring)."""
    eps = result.episodes
    terms = sorted({k for e in eps for k in e.reward_terms})
    return {
        "schema": RECORD_SCHEMA,
        "key": run.key,
        "env_id": run.env_id,
        "env_kwargs": to_jsonable(run.env_kwargs),
        "algo": run.algo,
        "preset": run.preset,
        "overrides": to_jsonable(run.overrides),
        "seed": run.seed,
        "budget": to_jsonable(run.budget),
        "config": to_jsonable(run.config),
        "command": command,
        "versions": versions(),
        "machine": machine(),
        "env_steps": int(result.env_steps),
        "episodes": {
            "returns": [float(e.ret) for e in eps],
            "lengths": [int(e.length) for e in eps],
            "terminated": [bool(e.terminated) for e in eps],
            "env_steps": [int(e.env_steps) for e in eps],
            "reward_terms": {k: [float(e.reward_terms.get(k, 0.0)) for e in eps] for k in terms},
        },
        "evaluations": [
            {
                "env_steps": int(p.env_steps),
                "returns": [float(x) for x in p.returns],
                "lengths": [int(x) for x in p.lengths],
            }
            for p in result.evals
        ],
        "notes": to_jsonable(result.notes),
        "timing": {
            "wall_time_s": wall_time,
            "env_steps_per_s": result.env_steps / wall_time if wall_time > 0 else None,
            "peak_rss_bytes": peak_rss_bytes(),
            "lockstep_runs": lockstep_runs,
            # wall time at which each evaluation point was reached (same order as evaluations)
            "evaluation_wall_time_s": [p.wall_time_s for p in result.evals],
            # env steps at which the run resumed from a checkpoint after an interruption
            "resumed_at_steps": list(result.resumed_at_steps),
            "finished_at": datetime.now(UTC).isoformat(timespec="seconds"),
        },
    }


def write_record(path: Path, record: Mapping[str, Any]) -> Path:
    """Write one record atomically (temporary file in the same directory, fsync, rename)."""
    from mjinspect.atomic import atomic_write_text

    text = json.dumps(record, indent=1, allow_nan=False) + "\n"
    try:
        return atomic_write_text(path, text)
    except UserError as exc:
        raise BenchError(str(exc)) from None


def load_record_files(
    results_dir: str | os.PathLike[str], *, schema: str = RECORD_SCHEMA
) -> list[tuple[Path, dict[str, Any]]]:
    """``(path, record)`` of every JSON file under ``results_dir`` whose ``schema`` is ``schema``.

    Temporary files (names starting with '.') and JSON of other schemas are skipped.

    Raises:
        BenchError: the directory does not exist or a JSON file cannot be parsed.
    """
    root = Path(results_dir)
    if not root.is_dir():
        raise BenchError(f"no results directory '{root}': run `mjinspect bench` first")
    found = []
    for path in sorted(root.rglob("*.json")):
        if path.name.startswith("."):
            continue
        try:
            data = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise BenchError(
                f"cannot read run record '{path}': {exc}; delete it to rerun"
            ) from None
        if isinstance(data, dict) and data.get("schema") == schema:
            found.append((path, data))
    return found


def load_records(results_dir: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """Every run record under ``results_dir`` (temporary files and other JSON are skipped).

    Raises:
        BenchError: the directory does not exist or a record cannot be parsed.
    """
    return [record for _, record in load_record_files(results_dir)]


# --------------------------------------------------------------------------- execution


@dataclass(frozen=True)
class Chunk:
    """Runs trained together in one process."""

    algo: str
    runs: tuple[RunSpec, ...]
    preflight: Preflight


def make_chunks(plan: SweepPlan, spec: AlgoSpec, *, jobs: int, lockstep: int | None) -> list[Chunk]:
    """Split the plan's groups into chunks, one process each (see the module docstring)."""
    out: list[list[RunSpec]] = []
    flights: list[Preflight] = []
    for group in plan.groups:
        size = len(group.runs) if spec.train_lockstep is not None else 1
        if lockstep is not None:
            size = min(size, lockstep)
        cap = getattr(group.runs[0].config, "max_table_bytes", None)
        if cap and group.preflight.bytes_per_run:
            size = min(size, max(1, cap // group.preflight.bytes_per_run))
        for i in range(0, len(group.runs), max(size, 1)):
            out.append(list(group.runs[i : i + size]))
            flights.append(group.preflight)
    while len(out) < jobs and any(len(c) > 1 for c in out):  # give every worker some work
        i = max(range(len(out)), key=lambda j: len(out[j]))
        half = len(out[i]) // 2
        out[i : i + 1] = [out[i][:half], out[i][half:]]
        flights[i : i + 1] = [flights[i], flights[i]]
    return [Chunk(plan.algo, tuple(c), f) for c, f in zip(out, flights, strict=True)]


def train_chunk(
    chunk: Chunk,
    results_dir: str | os.PathLike[str],
    command: str,
    events: Any | None,
    *,
    checkpoint_every: int = 0,
) -> list[str]:
    """Train one chunk and write its records; returns their paths.

    Events ``("start" | "episode" | "finish" | "skipped", run key, …)`` go to ``events.put`` if
    given. The chunk's runs are locked for this process while it trains them (see `_claim`): a
    run another process is training, or has recorded since this sweep was planned, is skipped
    (``"skipped"``), so two sweeps over one results directory never train a run twice.
    With ``checkpoint_every`` > 0, an agent that can checkpoint (DDPG) saves its state every that
    many env steps under ``<results>/.partial/`` and a rerun resumes from it; the checkpoint is
    deleted once the record is written.
    BLAS runs on one thread: the agents' matrices are small, extra BLAS threads only fight the
    simulator (and other workers) for the cores, and a record is bit-identical only for one
    thread count.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _train_chunk(chunk, results_dir, command, events, checkpoint_every=checkpoint_every)


PARTIAL_DIR = ".partial"  # under the results directory; skipped by load_records


def checkpoint_path(results_dir: str | os.PathLike[str], run: RunSpec) -> Path:
    """Where a resumable run keeps its checkpoint until its record is written."""
    return Path(results_dir) / PARTIAL_DIR / f"{run.key}.ckpt"


@dataclasses.dataclass(frozen=True)
class Interrupted:
    """A run's checkpoint under ``<results>/.partial/``: the run was stopped before its record."""

    key: str
    path: Path
    size_bytes: int
    saved: float  # POSIX time of the last save
    env_steps: int | None  # how far it had got; None where the agent left no summary
    episodes: int | None
    elapsed_s: float | None  # seconds of training behind the checkpoint


def interrupted_runs(results_dir: str | os.PathLike[str]) -> list[Interrupted]:
    """The checkpoints a rerun of their sweep would resume from, by run key."""
    out = []
    for path in sorted((Path(results_dir) / PARTIAL_DIR).glob("*.ckpt")):
        try:
            st = path.stat()
        except FileNotFoundError:  # its run finished just now
            continue
        summary: dict[str, Any] = {}
        with contextlib.suppress(OSError, ValueError):
            loaded = json.loads(checkpoint_summary_path(path).read_text())
            summary = loaded if isinstance(loaded, dict) else {}
        out.append(
            Interrupted(
                key=path.stem,
                path=path,
                size_bytes=st.st_size,
                saved=st.st_mtime,
                env_steps=summary.get("env_steps"),
                episodes=summary.get("episodes"),
                elapsed_s=summary.get("elapsed_s"),
            )
        )
    return out


def lock_path(results_dir: str | os.PathLike[str], run: RunSpec) -> Path:
    """The file a process holds a lock on while it trains ``run``."""
    return Path(results_dir) / PARTIAL_DIR / f"{run.key}.lock"


def training_now(results_dir: str | os.PathLike[str]) -> dict[str, str]:
    """Runs some process is training on this results directory now: run key -> who
    (``pid 123 on host``), from the locks that live processes hold (see `_claim`)."""
    import fcntl

    out = {}
    for path in sorted((Path(results_dir) / PARTIAL_DIR).glob("*.lock")):
        try:
            f = path.open("r", encoding="utf-8")
        except OSError:  # its run finished just now
            continue
        with f:
            try:
                fcntl.flock(f, fcntl.LOCK_SH | fcntl.LOCK_NB)
            except BlockingIOError:
                out[path.stem] = f.read().strip() or "another process"
            except OSError:
                continue
            # taken: the process that made it is gone (the file outlives a failed run); closing
            # the file releases the probe's lock again
    return out


@contextlib.contextmanager
def _claim(results_dir: str | os.PathLike[str], runs: Sequence[RunSpec]) -> Any:
    """Lock every run of a chunk for this process, or none: yields None when all are held here,
    else who holds one (``pid 123 on host``).

    The locks are ``flock``s, so the kernel drops them when their process dies, however it dies:
    a killed sweep never leaves a run claimed. A lock file is deleted only after its run's record
    is written, so whoever takes a lock afterwards finds the record and skips the run.
    """
    import fcntl
    import socket

    held = []
    holder = None
    try:
        for r in runs:
            path = lock_path(results_dir, r)
            path.parent.mkdir(parents=True, exist_ok=True)
            f = path.open("a+", encoding="utf-8")
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                f.seek(0)
                holder = f.read().strip() or "another process"
                f.close()
                break
            except OSError:  # a filesystem without locks: train unguarded, as before locks
                f.close()
                continue
            f.seek(0)
            f.truncate()
            f.write(f"pid {os.getpid()} on {socket.gethostname()}\n")
            f.flush()
            held.append(f)
        yield holder
    finally:
        for f in held:
            f.close()


def _train_chunk(
    chunk: Chunk,
    results_dir: str | os.PathLike[str],
    command: str,
    events: Any | None,
    *,
    checkpoint_every: int,
) -> list[str]:
    """Claim the chunk's runs, skip those another process trains or has recorded since the sweep
    was planned, train the rest."""
    emit = events.put if events is not None else (lambda _event: None)
    with _claim(results_dir, chunk.runs) as holder:
        if holder is not None:
            for r in chunk.runs:
                emit(("skipped", r.key, f"another process is training it ({holder})"))
            return []
        runs = []
        for r in chunk.runs:
            if r.path(Path(results_dir)).exists():
                # claiming made the lock file again after its trainer deleted it: tidy it up
                with contextlib.suppress(FileNotFoundError):
                    lock_path(results_dir, r).unlink()
                emit(("skipped", r.key, "recorded by another process since this sweep started"))
            else:
                runs.append(r)
        if not runs:
            return []
        return _train_claimed(chunk, runs, results_dir, command, emit, checkpoint_every)


def _train_claimed(
    chunk: Chunk,
    runs: list[RunSpec],
    results_dir: str | os.PathLike[str],
    command: str,
    emit: Any,
    checkpoint_every: int,
) -> list[str]:
    spec = registry.get(chunk.algo)
    envs = [make_env(r.env_id, r.env_kwargs) for r in runs]
    try:
        for r in runs:
            total = r.budget.episodes if r.budget.episodes is not None else r.budget.steps
            unit = "episodes" if r.budget.episodes is not None else "steps"
            emit(("start", r.key, total, unit))

        def hook_for(r: RunSpec) -> Any:
            return lambda ep, log: emit(("episode", r.key, ep, float(log.ret), log.env_steps))

        paths: list[str] = []
        if spec.train_lockstep is not None:
            start = time.perf_counter()
            results = spec.train_lockstep(
                envs,
                [r.config for r in runs],
                [r.seed for r in runs],
                steps=runs[0].budget.steps,
                episodes=runs[0].budget.episodes,
                on_episode=lambda i, ep, log: hook_for(runs[i])(ep, log),
                stats=chunk.preflight.shared,
            )
            wall = time.perf_counter() - start
            timed = [(r, res, wall) for r, res in zip(runs, results, strict=True)]
        else:
            timed = []
            for r, env in zip(runs, envs, strict=True):
                extra = {}
                if checkpoint_every > 0 and spec.checkpoint is not None:
                    extra["checkpoint"] = spec.checkpoint(
                        checkpoint_path(results_dir, r), checkpoint_every
                    )
                start = time.perf_counter()
                res = spec.train(
                    env,
                    r.config,
                    seed=r.seed,
                    steps=r.budget.steps,
                    episodes=r.budget.episodes,
                    on_episode=hook_for(r),
                    **extra,
                )
                timed.append((r, res, time.perf_counter() - start + res.wall_offset_s))
        for r, res, wall in timed:
            record = build_record(r, res, wall_time=wall, lockstep_runs=len(runs), command=command)
            path = write_record(r.path(Path(results_dir)), record)
            paths.append(str(path))
            ckpt = checkpoint_path(results_dir, r)
            for done in (ckpt, checkpoint_summary_path(ckpt), lock_path(results_dir, r)):
                with contextlib.suppress(FileNotFoundError):
                    done.unlink()
            emit(("finish", r.key, str(path)))
        return paths
    finally:
        for env in envs:
            env.close()


class _Relay:
    """Turns chunk events into `Progress` calls."""

    def __init__(self, plan: SweepPlan, progress: Progress | None) -> None:
        self.by_key = {r.key: r for r in plan.runs}
        self.progress = progress

    def put(self, event: tuple[Any, ...]) -> None:
        if self.progress is None:
            return
        kind, key = event[0], event[1]
        run = self.by_key[key]
        if kind == "start":
            self.progress.run_started(run, total=event[2], unit=event[3])
        elif kind == "episode":
            self.progress.episode(run, episode=event[2], ret=event[3], env_steps=event[4])
        elif kind == "finish":
            self.progress.run_finished(run, json.loads(Path(event[2]).read_text()))
        elif kind == "skipped":
            self.progress.run_skipped(run, reason=event[2])


def check_execution(*, jobs: int, lockstep: int | None) -> None:
    """Refuse a worker count or lockstep size below 1."""
    if jobs < 1:
        raise BenchError(f"--jobs must be at least 1, got {jobs}")
    if lockstep is not None and lockstep < 1:
        raise BenchError(f"--lockstep must be at least 1, got {lockstep}")


def run_sweep(
    plan: SweepPlan,
    *,
    jobs: int = 1,
    lockstep: int | None = None,
    progress: Progress | None = None,
    command: str | None = None,
    checkpoint_every: int = 25_000,
) -> list[dict[str, Any]]:
    """Train every run of ``plan`` without a record, then return all the sweep's records.

    Args:
        plan: from `plan_sweep`.
        jobs: worker processes (1: train in this process).
        lockstep: at most this many runs per process (default: a whole group, within the
            memory cap).
        progress: receives start/episode/finish events.
        command: recorded as the command (default: ``sys.argv`` joined shell-style).
        checkpoint_every: a resumable agent (DDPG) saves its state every this many env steps
            under ``<results>/.partial/`` and a rerun resumes from it (0: never).

    Returns:
        The records of every run in ``plan.runs``, in order (new and pre-existing); a run that
        another process is still training has none yet and is left out.
    """
    check_execution(jobs=jobs, lockstep=lockstep)
    if command is None:
        command = shlex.join([Path(sys.argv[0]).name, *sys.argv[1:]])
    spec = registry.get(plan.algo)
    chunks = make_chunks(plan, spec, jobs=jobs, lockstep=lockstep)
    relay = _Relay(plan, progress)
    results_dir = str(plan.results_dir)
    every = checkpoint_every
    if jobs == 1 or len(chunks) <= 1:
        for chunk in chunks:
            train_chunk(chunk, results_dir, command, relay, checkpoint_every=every)
    else:
        ctx = multiprocessing.get_context("forkserver")
        with ctx.Manager() as manager:
            events = manager.Queue()
            with concurrent.futures.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
                futures = [
                    pool.submit(
                        train_chunk, c, results_dir, command, events, checkpoint_every=every
                    )
                    for c in chunks
                ]
                pending = set(futures)
                while pending:
                    _drain(events, relay)
                    finished, pending = concurrent.futures.wait(pending, timeout=0.1)
                    for fut in finished:
                        fut.result()  # re-raise a worker's exception here
                _drain(events, relay)
    paths = (r.path(plan.results_dir) for r in plan.runs)
    return [json.loads(p.read_text()) for p in paths if p.exists()]


def _drain(events: Any, relay: _Relay) -> None:
    while True:
        try:
            relay.put(events.get_nowait())
        except queue.Empty:
            return


# --------------------------------------------------------------------------- summaries


@dataclass(frozen=True)
class Stat:
    """Mean and sample standard deviation over seeds (``std`` is None for one seed)."""

    mean: float
    std: float | None

    @classmethod
    def of(cls, values: Sequence[float]) -> Stat | None:
        xs = [v for v in values if v is not None and math.isfinite(v)]
        if not xs:
            return None
        arr = np.asarray(xs, dtype=np.float64)
        return cls(float(arr.mean()), float(arr.std(ddof=1)) if arr.size > 1 else None)


@dataclass(frozen=True)
class GroupSummary:
    """One configuration of one env and algorithm, over its seeds."""

    env_id: str
    env_kwargs: dict[str, Any]
    algo: str
    preset: str
    overrides: dict[str, Any]
    budget: dict[str, Any]
    seeds: tuple[int, ...]
    episodes: Stat | None  # training episodes per run
    env_steps: Stat | None
    final_train: Stat | None
    final_eval: Stat | None
    wall_time: Stat | None
    steps_per_s: Stat | None
    records: tuple[dict[str, Any], ...]

    @property
    def setting(self) -> str:
        """``paper alpha=0.1``: the preset and what the sweep changed."""
        return " ".join([self.preset] + [f"{k}={v}" for k, v in self.overrides.items()])


def final_train_return(record: Mapping[str, Any]) -> float | None:
    """Mean return of the last 10% of training episodes (at least one)."""
    returns = record["episodes"]["returns"]
    if not returns:
        return None
    n = max(1, math.ceil(FINAL_FRACTION * len(returns)))
    return float(np.mean(returns[-n:]))


def final_eval_return(record: Mapping[str, Any]) -> float | None:
    """Mean return of the last evaluation's episodes."""
    evals = record["evaluations"]
    if not evals or not evals[-1]["returns"]:
        return None
    return float(np.mean(evals[-1]["returns"]))


def setting_key(run: RunSpec | Mapping[str, Any]) -> str:
    """What a run is, but for its seed: (env, kwargs, algorithm, config, budget), canonical. The
    same for a planned ``RunSpec`` and for the record it writes, so the seeds of one setting are
    grouped, and a sweep's runs still to do are matched to the recorded runs of their setting."""
    fields = ("env_id", "env_kwargs", "algo", "config", "budget")
    if isinstance(run, RunSpec):
        return _canonical([getattr(run, k) for k in fields])
    return _canonical([run[k] for k in fields])


def summarize(records: Iterable[Mapping[str, Any]]) -> list[GroupSummary]:
    """Group records by (env, kwargs, algorithm, config, budget) and summarize over seeds."""
    groups: dict[str, list[Mapping[str, Any]]] = {}
    for rec in records:
        groups.setdefault(setting_key(rec), []).append(rec)
    out = []
    for recs in groups.values():
        recs = sorted(recs, key=lambda r: r["seed"])
        first = recs[0]
        out.append(
            GroupSummary(
                env_id=first["env_id"],
                env_kwargs=first["env_kwargs"],
                algo=first["algo"],
                preset=first["preset"],
                overrides=first["overrides"],
                budget=first["budget"],
                seeds=tuple(r["seed"] for r in recs),
                episodes=Stat.of([len(r["episodes"]["returns"]) for r in recs]),
                env_steps=Stat.of([r["env_steps"] for r in recs]),
                final_train=Stat.of([final_train_return(r) for r in recs]),
                final_eval=Stat.of([final_eval_return(r) for r in recs]),
                wall_time=Stat.of([r["timing"]["wall_time_s"] for r in recs]),
                steps_per_s=Stat.of([r["timing"]["env_steps_per_s"] for r in recs]),
                records=tuple(recs),
            )
        )
    out.sort(key=lambda g: (g.env_id, _canonical(g.env_kwargs), g.algo, g.setting))
    return out


# --------------------------------------------------------------------------- report


def markdown_escape(text: Any) -> str:
    """Escape Markdown's inline syntax (and table pipes) in user-supplied text."""
    return re.sub(r"([\\`*_{}\[\]<>()#+!|~])", r"\\\1", str(text))


def format_stat(stat: Stat | None, digits: int = 1) -> str:
    """``-133.2 ± 12.0``; ``n/a`` when missing; the mean alone for one seed."""
    if stat is None:
        return "n/a"
    if stat.std is None:
        return f"{stat.mean:.{digits}f}"
    return f"{stat.mean:.{digits}f} ± {stat.std:.{digits}f}"


def _smooth(values: np.ndarray, window: int) -> np.ndarray:
    if window <= 1 or values.size < window:
        return values
    kernel = np.ones(window) / window
    head = np.cumsum(values[: window - 1]) / np.arange(1, window)
    return np.concatenate((head, np.convolve(values, kernel, mode="valid")))


def _band(curves: list[tuple[np.ndarray, np.ndarray]], points: int = 200) -> tuple[np.ndarray, ...]:
    """Mean and std of per-seed curves ``(x, y)`` on a common grid over the shared x range."""
    lo = max(float(x[0]) for x, _ in curves)
    hi = min(float(x[-1]) for x, _ in curves)
    grid = np.linspace(lo, hi, points) if hi > lo else np.array([hi])
    ys = np.stack([np.interp(grid, x, y) for x, y in curves])
    return grid, ys.mean(axis=0), ys.std(axis=0, ddof=1) if len(curves) > 1 else np.zeros_like(grid)


def _plot(groups: Sequence[GroupSummary], title: str, path: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4), dpi=110)
    ax_train, ax_eval = fig.subplots(1, 2, sharey=True)
    for g in groups:
        label = f"{g.setting} ({count(len(g.seeds), 'seed')})"
        train, evals = [], []
        for rec in g.records:
            ep = rec["episodes"]
            if ep["returns"]:
                y = np.asarray(ep["returns"], dtype=np.float64)
                x = np.asarray(ep["env_steps"], dtype=np.float64)
                train.append((x, _smooth(y, max(1, y.size // 50))))
            pts = rec["evaluations"]
            if pts:
                x = np.asarray([p["env_steps"] for p in pts], dtype=np.float64)
                y = np.asarray([np.mean(p["returns"]) for p in pts], dtype=np.float64)
                evals.append((x, y))
        for ax, curves in ((ax_train, train), (ax_eval, evals)):
            if len(curves) == len(g.records) and curves:
                x, mean, std = _band(curves)
                (line,) = ax.plot(x, mean, label=label)
                ax.fill_between(x, mean - std, mean + std, color=line.get_color(), alpha=0.2)
    ax_train.set_title("training return (smoothed)")
    ax_eval.set_title("greedy / deterministic evaluation return")
    for ax in (ax_train, ax_eval):
        ax.set_xlabel("env steps")
        ax.grid(alpha=0.3)
    ax_train.set_ylabel("episode return")
    ax_train.legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)


@dataclass(frozen=True)
class ReportFiles:
    markdown: Path
    images: tuple[Path, ...]


def _templates() -> Any:
    from importlib.resources import files

    from jinja2 import Environment, FileSystemLoader, StrictUndefined, select_autoescape

    env = Environment(
        loader=FileSystemLoader(str(files("mjinspect.templates"))),
        undefined=StrictUndefined,
        autoescape=select_autoescape(["html", "htm"], default_for_string=False, default=False),
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["md"] = markdown_escape
    env.filters["stat"] = format_stat
    return env


def write_report(
    results_dir: str | os.PathLike[str], out_dir: str | os.PathLike[str] | None = None
) -> ReportFiles:
    """Markdown tables and learning-curve PNGs from every record under ``results_dir``.

    Args:
        results_dir: where the records are.
        out_dir: where ``bench.md`` and ``curves/*.png`` go (default ``<results_dir>/report``).

    Returns:
        The paths written.

    Raises:
        BenchError: no records, or an unreadable one.
    """
    from mjinspect.atomic import atomic_write_text

    records = load_records(results_dir)
    if not records:
        raise BenchError(f"no run records under '{results_dir}': run `mjinspect bench` first")
    out = Path(out_dir) if out_dir is not None else Path(results_dir) / "report"
    try:
        _check_writable(out)
        _check_writable(out / "curves")
    except BenchError as exc:
        raise BenchError(str(exc).replace("--results", "--out")) from None
    groups = summarize(records)
    sections: dict[str, dict[str, Any]] = {}
    images: list[Path] = []
    for g in groups:
        env_key = _canonical([g.env_id, g.env_kwargs])
        sec = sections.setdefault(
            env_key,
            {"env_id": g.env_id, "env_kwargs": g.env_kwargs, "rows": [], "plots": [], "_algos": {}},
        )
        sec["rows"].append(g)
        sec["_algos"].setdefault(g.algo, []).append(g)
    for sec in sections.values():
        kw = "-" + hashlib.sha256(_canonical(sec["env_kwargs"]).encode()).hexdigest()[:8]
        for algo, algo_groups in sec["_algos"].items():
            name = f"{_safe_name(sec['env_id'])}{kw if sec['env_kwargs'] else ''}-{algo}.png"
            path = out / "curves" / name
            _plot(algo_groups, f"{sec['env_id']} {algo}", path)
            images.append(path)
            sec["plots"].append({"algo": algo, "path": f"curves/{name}"})
        del sec["_algos"]
    text = (
        _templates()
        .get_template("bench/report.md.j2")
        .render(
            sections=list(sections.values()),
            n_records=len(records),
            final_fraction=FINAL_FRACTION,
        )
    )
    md = atomic_write_text(out / "bench.md", text)
    return ReportFiles(markdown=md, images=tuple(images))


__all__ = [
    "BenchError",
    "Chunk",
    "GroupSummary",
    "Progress",
    "RunSpec",
    "Stat",
    "SweepPlan",
    "build_record",
    "check_execution",
    "make_chunks",
    "train_chunk",
    "final_eval_return",
    "final_train_return",
    "load_records",
    "make_env",
    "parse_env_kwargs",
    "parse_overrides",
    "parse_seeds",
    "plan_sweep",
    "run_sweep",
    "summarize",
    "write_record",
    "write_report",
]
