"""Sweeps past one machine: each chunk of a sweep becomes a Ray task (the ``ray`` backend).

The chunks are the same as for local execution (`mjinspect.bench.execute`): a lockstep group of
tabular runs, or a single DDPG run. A task trains its chunk on whatever Ray worker gets it,
writing the records to a scratch directory there, and returns them; the driver writes each one
atomically into its own results directory, skipping a record that already exists. So the results
directory has the same layout as a local sweep, needs no shared filesystem, and a resumed sweep
skips finished runs exactly as locally. A worker that dies mid-task (a lost node, a killed
process) makes Ray retry the task (``max_retries``); nothing of it was written, so nothing is lost
or written twice.

Ray is an optional extra (``pip install "mjinspect[ray]"``). Workers need mjinspect installed in
the same version (or a ``runtime_env``); ``address`` is that of an existing cluster (``ray start
--head`` prints it), or None to start a local one for this sweep.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from typing import Any

from mjinspect.agents import registry
from mjinspect.bench.errors import RayMissing, RayUnreachable
from mjinspect.bench.execute import (
    Chunk,
    Progress,
    budget_progress,
    check_workers,
    default_command,
    make_chunks,
    recorded,
    train_chunk,
)
from mjinspect.bench.plan import SweepPlan
from mjinspect.bench.record import RunRecord, write_record
from mjinspect.bench.rerun import Command

MAX_RETRIES = 3


def _train_remote(chunk: Chunk, command: Command) -> list[tuple[str, str]]:
    """Ray task body: train ``chunk`` into a scratch directory, return (relative path, text)."""
    with tempfile.TemporaryDirectory(prefix="mjinspect-ray-") as scratch:
        paths = train_chunk(chunk, scratch, command, None)
        return [(Path(p).relative_to(scratch).as_posix(), Path(p).read_text()) for p in paths]


def _ray() -> Any:
    try:
        import ray
    except ImportError:
        raise RayMissing() from None
    return ray


def run_sweep_ray(
    plan: SweepPlan,
    *,
    address: str | None = None,
    lockstep: int | None = None,
    progress: Progress | None = None,
    command: Command | None = None,
    max_retries: int = MAX_RETRIES,
) -> list[RunRecord]:
    """Train every run of ``plan`` without a record as Ray tasks; return all the sweep's records.

    Args:
        plan: from `mjinspect.bench.plan_sweep`.
        address: a running cluster's address (``host:port``, or ``auto``); None starts a local one.
        lockstep: at most this many runs per task (default: a whole group, within the memory cap).
        progress: receives ``run_finished`` for each run as its task returns.
        command: what the records name as their command: one text, or `SingleRun` for
            each run's own (`mjinspect.bench.rerun`; default: ``sys.argv`` joined
            shell-style).
        max_retries: times Ray reruns a task whose worker died.

    Raises:
        BenchError: Ray is missing (`RayMissing`) or the cluster cannot be reached
            (`RayUnreachable`).
    """
    ray = _ray()
    check_workers(jobs=1, lockstep=lockstep)
    if command is None:
        command = default_command()
    spec = registry.get(plan.algo)
    chunks = make_chunks(plan, spec, jobs=1, lockstep=lockstep)
    started_here = not ray.is_initialized()
    if started_here:
        try:
            ray.init(
                address=address,
                include_dashboard=False,
                log_to_driver=False,
                configure_logging=False,
            )
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise RayUnreachable(address, str(exc)) from None
    try:
        task = ray.remote(num_cpus=1, max_retries=max_retries, retry_exceptions=False)(
            _train_remote
        )
        pending = {task.remote(chunk, command): chunk for chunk in chunks}
        by_key = {r.key: r for r in plan.runs}
        if progress is not None:  # per-episode progress stays on the workers; runs show here
            for run in plan.todo:
                total, unit = budget_progress(run)
                progress.run_started(run, total=total, unit=unit)
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                pending.pop(ref)
                for rel, text in ray.get(ref):
                    path = plan.results_dir / rel
                    record = RunRecord.from_json(json.loads(text))
                    if not path.exists():  # a record is written once, by the driver
                        write_record(path, record)
                    run = by_key.get(record.key)
                    if progress is not None and run is not None:
                        progress.run_finished(run, record)
    finally:
        if started_here:
            ray.shutdown()
    return recorded(plan)
