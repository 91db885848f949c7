"""Training a planned sweep in local processes: chunks, worker processes, locks, checkpoints,
records (the ``local`` backend; `mjinspect.bench.ray` trains the same chunks as Ray tasks, and
`mjinspect.bench.backends` picks one of the two).

Runs of one group are trained in lockstep in one process when the agent supports it (the tabular
agents), in chunks whose tables together fit ``max_table_bytes``. ``jobs > 1`` spreads chunks over
that many worker processes (``forkserver``), splitting groups so every worker has work.

A chunk's runs are locked for the process that trains them (``flock``s under
``<results>/.partial/``), so two sweeps over one results directory never train a run twice; a
resumable agent (DDPG) checkpoints there too, and a rerun resumes from the checkpoint. Records are
written atomically, so a killed sweep leaves finished records whole and none half-written; a
rerun skips every run whose record exists.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import json
import multiprocessing
import os
import queue
import resource
import shlex
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Protocol

from mjinspect.agents import registry
from mjinspect.agents.common import SuccessRule, TrainResult, checkpoint_summary_path
from mjinspect.agents.registry import AlgoSpec, Preflight
from mjinspect.bench.envs import Flattening, PreparedEnv, prepare_env
from mjinspect.bench.errors import BenchError, TooSmall
from mjinspect.bench.plan import RunSpec, SweepPlan
from mjinspect.bench.record import (
    PARTIAL_DIR,
    RECORD_SCHEMA,
    Blas,
    Episodes,
    Evaluation,
    FlatKey,
    Machine,
    ObservationWrapping,
    RunRecord,
    SuccessInfo,
    Timing,
    Versions,
    read_record,
    write_record,
)
from mjinspect.bench.rerun import Command, command_text
from mjinspect.introspect.report import to_jsonable
from mjinspect.introspect.versions import PHYSICS_LIBRARIES, machine, versions


class Progress(Protocol):
    """What `run_sweep` reports while it trains (the CLI draws a progress bar from it)."""

    def run_started(self, run: RunSpec, *, total: int, unit: str) -> None: ...

    def episode(self, run: RunSpec, *, episode: int, ret: float, env_steps: int) -> None: ...

    def run_finished(self, run: RunSpec, record: RunRecord) -> None: ...

    def run_skipped(self, run: RunSpec, *, reason: str) -> None: ...


# --------------------------------------------------------------------------- records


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
    success: SuccessRule | None = None,
    flattening: Flattening | None = None,
) -> RunRecord:
    """The record of one finished run (see `mjinspect.bench.record`): ``success`` is the rule its
    episodes were judged by and ``flattening`` how its Dict observation was made flat (None:
    not measured, not flattened)."""
    eps = result.episodes
    terms = sorted({k for e in eps for k in e.reward_terms})
    here = machine()
    return RunRecord(
        schema=RECORD_SCHEMA,
        key=run.key,
        env_id=run.env_id,
        env_kwargs=to_jsonable(run.env_kwargs),
        algo=run.algo,
        preset=run.preset,
        overrides=to_jsonable(run.overrides),
        seed=run.seed,
        budget=run.budget,
        config=to_jsonable(run.config),
        command=command,
        versions=Versions(**versions()),
        agent_version=registry.get(run.algo).version,
        machine=Machine(
            cpu=here["cpu"], cores=here["cores"], blas=tuple(Blas(**b) for b in here["blas"])
        ),
        reproduces=run.reproduces,
        success=_success_info(success),
        observation=_wrapping(flattening),
        env_steps=int(result.env_steps),
        episodes=Episodes(
            returns=tuple(float(e.ret) for e in eps),
            lengths=tuple(int(e.length) for e in eps),
            terminated=tuple(bool(e.terminated) for e in eps),
            env_steps=tuple(int(e.env_steps) for e in eps),
            reward_terms={k: tuple(float(e.reward_terms.get(k, 0.0)) for e in eps) for k in terms},
            successes=None
            if success is None
            else tuple(None if e.success is None else float(e.success) for e in eps),
        ),
        evaluations=tuple(
            Evaluation(
                env_steps=int(p.env_steps),
                returns=tuple(float(x) for x in p.returns),
                lengths=tuple(int(x) for x in p.lengths),
                successes=None if p.successes is None else tuple(float(x) for x in p.successes),
            )
            for p in result.evals
        ),
        notes=to_jsonable(result.notes),
        timing=Timing(
            wall_time_s=wall_time,
            env_steps_per_s=result.env_steps / wall_time if wall_time > 0 else None,
            peak_rss_bytes=peak_rss_bytes(),
            lockstep_runs=lockstep_runs,
            evaluation_wall_time_s=tuple(p.wall_time_s for p in result.evals),
            resumed_at_steps=tuple(result.resumed_at_steps),
            finished_at=datetime.now(UTC).isoformat(timespec="seconds"),
        ),
    )


def _success_info(rule: SuccessRule | None) -> SuccessInfo | None:
    return None if rule is None else SuccessInfo(rule.key, rule.protocol, rule.steps)


def _wrapping(flattening: Flattening | None) -> ObservationWrapping | None:
    if flattening is None:
        return None
    keys = tuple(FlatKey(k.key, k.shape, k.start, k.stop) for k in flattening.keys)
    return ObservationWrapping(flattening.wrapper, keys)


@dataclass(frozen=True)
class Drift:
    """A library whose installed version differs from the one some recorded runs were made with."""

    recorded: tuple[str, ...]  # the versions in the recorded runs, sorted
    installed: str


def version_drift(plan: SweepPlan) -> dict[str, Drift]:
    """Libraries (of `mjinspect.introspect.versions.PHYSICS_LIBRARIES`) whose installed version
    differs from that of a recorded run of ``plan``, so a sweep resumed after an upgrade can say
    that its
    records would mix versions."""
    now = versions()
    seen: dict[str, set[str]] = {}
    for run in plan.done:
        try:
            recorded = read_record(run.path(plan.results_dir)).versions
        except BenchError:
            continue
        for lib in PHYSICS_LIBRARIES:
            if getattr(recorded, lib) != now[lib]:
                seen.setdefault(lib, set()).add(str(getattr(recorded, lib)))
    return {lib: Drift(tuple(sorted(v)), now[lib]) for lib, v in seen.items()}


# --------------------------------------------------------------------------- chunks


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


# --------------------------------------------------------------------------- checkpoints and locks


def checkpoint_path(results_dir: str | os.PathLike[str], run: RunSpec) -> Path:
    """Where a resumable run keeps its checkpoint until its record is written."""
    return Path(results_dir) / PARTIAL_DIR / f"{run.key}.ckpt"


def lock_path(results_dir: str | os.PathLike[str], run: RunSpec) -> Path:
    """The file a process holds a lock on while it trains ``run``."""
    return Path(results_dir) / PARTIAL_DIR / f"{run.key}.lock"


@dataclass(frozen=True)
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


# --------------------------------------------------------------------------- training


# Events a chunk sends while it trains: ("start", key, total, unit), ("episode", key, index,
# return, env steps), ("finish", key, record path), ("skipped", key, reason).
Emit = Callable[[tuple[Any, ...]], None]


def train_chunk(
    chunk: Chunk,
    results_dir: str | os.PathLike[str],
    command: Command,
    events: Any | None,
    *,
    checkpoint_every: int = 0,
) -> list[str]:
    """Train one chunk and write its records; returns their paths.

    Events (see ``Emit``) go to ``events.put`` if given. The chunk's runs are locked for this
    process while it trains them (see `_claim`): a run another process is training, or has
    recorded since this sweep was planned, is skipped (``"skipped"``), so two sweeps over one
    results directory never train a run twice. With ``checkpoint_every`` > 0, an agent that can
    checkpoint (DDPG) saves its state every that many env steps under ``<results>/.partial/`` and
    a rerun resumes from it; the checkpoint is deleted once the record is written.
    BLAS runs on one thread: the agents' matrices are small, extra BLAS threads only fight the
    simulator (and other workers) for the cores, and a record is bit-identical only for one
    thread count.
    """
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _train_chunk(chunk, results_dir, command, events, checkpoint_every=checkpoint_every)


def _train_chunk(
    chunk: Chunk,
    results_dir: str | os.PathLike[str],
    command: Command,
    events: Any | None,
    *,
    checkpoint_every: int,
) -> list[str]:
    """Claim the chunk's runs, skip those another process trains or has recorded since the sweep
    was planned, train the rest."""
    emit: Emit = events.put if events is not None else (lambda _event: None)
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


def budget_progress(run: RunSpec) -> tuple[int, str]:
    """What a progress bar of ``run`` counts to: (its budget, ``episodes`` or ``steps``)."""
    if run.budget.episodes is not None:
        return run.budget.episodes, "episodes"
    return int(run.budget.steps or 0), "steps"


def _prepare_envs(runs: Sequence[RunSpec], *, keep_goal_dict: bool) -> list[PreparedEnv]:
    """One prepared env per run (`mjinspect.bench.envs.prepare_env`); if one fails, those
    already built are closed."""
    prepared: list[PreparedEnv] = []
    try:
        for r in runs:
            prepared.append(prepare_env(r.env_id, r.env_kwargs, keep_goal_dict=keep_goal_dict))
    except BaseException:
        for p in prepared:
            p.env.close()
        raise
    return prepared


def _train_claimed(
    chunk: Chunk,
    runs: list[RunSpec],
    results_dir: str | os.PathLike[str],
    command: Command,
    emit: Emit,
    checkpoint_every: int,
) -> list[str]:
    spec = registry.get(chunk.algo)
    prepared = _prepare_envs(runs, keep_goal_dict=spec.keeps_goal_dict)
    envs = [p.env for p in prepared]
    # one success rule for the chunk's runs: they share an env id
    judged = {"success": prepared[0].success} if prepared[0].success is not None else {}
    try:
        for r in runs:
            emit(("start", r.key, *budget_progress(r)))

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
                **judged,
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
                    **judged,
                )
                timed.append((r, res, time.perf_counter() - start + res.wall_offset_s))
        for r, res, wall in timed:
            record = build_record(
                r,
                res,
                wall_time=wall,
                lockstep_runs=len(runs),
                command=command_text(command, r),
                success=prepared[0].success,
                flattening=prepared[0].flattening,
            )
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
            self.progress.run_finished(run, read_record(Path(event[2])))
        elif kind == "skipped":
            self.progress.run_skipped(run, reason=event[2])


def check_workers(*, jobs: int, lockstep: int | None) -> None:
    """Refuse a worker count or lockstep size below 1 (`TooSmall`)."""
    if jobs < 1:
        raise TooSmall("jobs", jobs)
    if lockstep is not None and lockstep < 1:
        raise TooSmall("lockstep", lockstep)


def default_command() -> str:
    """This process's command line, shell-quoted: what a record names as its command."""
    return shlex.join([Path(sys.argv[0]).name, *sys.argv[1:]])


def recorded(plan: SweepPlan) -> list[RunRecord]:
    """The records of every run of ``plan`` that has one, in plan order."""
    paths = (r.path(plan.results_dir) for r in plan.runs)
    return [read_record(p) for p in paths if p.exists()]


def run_sweep(
    plan: SweepPlan,
    *,
    jobs: int = 1,
    lockstep: int | None = None,
    progress: Progress | None = None,
    command: Command | None = None,
    checkpoint_every: int = 25_000,
) -> list[RunRecord]:
    """Train every run of ``plan`` without a record, then return all the sweep's records.

    Args:
        plan: from `plan_sweep`.
        jobs: worker processes (1: train in this process).
        lockstep: at most this many runs per process (default: a whole group, within the
            memory cap).
        progress: receives start/episode/finish events.
        command: what the records name as their command: one text, or `SingleRun` for
            each run's own (`mjinspect.bench.rerun`; default: ``sys.argv`` joined
            shell-style).
        checkpoint_every: a resumable agent (DDPG) saves its state every this many env steps
            under ``<results>/.partial/`` and a rerun resumes from it (0: never).

    Returns:
        The records of every run in ``plan.runs``, in order (new and pre-existing); a run that
        another process is still training has none yet and is left out.
    """
    check_workers(jobs=jobs, lockstep=lockstep)
    if command is None:
        command = default_command()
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
    return recorded(plan)


def _drain(events: Any, relay: _Relay) -> None:
    while True:
        try:
            relay.put(events.get_nowait())
        except queue.Empty:
            return
