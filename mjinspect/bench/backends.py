"""Which backend trains a sweep: local processes (`mjinspect.bench.execute.run_sweep`) or Ray
tasks (`mjinspect.bench.ray.run_sweep_ray`).

Both backends train the same chunks and write the same records; this module picks one, and
neither backend imports it. Ray itself is imported only when the ``ray`` backend runs.
"""

from __future__ import annotations

from typing import Literal

from mjinspect.bench.errors import AddressWithoutRay, UnknownBackend
from mjinspect.bench.execute import Progress, check_workers, run_sweep
from mjinspect.bench.plan import SweepPlan
from mjinspect.bench.ray import run_sweep_ray
from mjinspect.bench.record import RunRecord
from mjinspect.bench.rerun import Command

Backend = Literal["local", "ray"]
BACKENDS: tuple[Backend, ...] = ("local", "ray")


def check_execution(
    *,
    jobs: int,
    lockstep: int | None,
    backend: str = "local",
    address: str | None = None,
) -> None:
    """Refuse a worker count or lockstep size below 1 (`TooSmall`), an unknown backend
    (`UnknownBackend`) and a cluster address without the Ray backend (`AddressWithoutRay`)."""
    check_workers(jobs=jobs, lockstep=lockstep)
    if backend not in BACKENDS:
        raise UnknownBackend(backend, BACKENDS)
    if address is not None and backend != "ray":
        raise AddressWithoutRay()


def execute(
    plan: SweepPlan,
    *,
    backend: Backend = "local",
    address: str | None = None,
    jobs: int = 1,
    lockstep: int | None = None,
    progress: Progress | None = None,
    checkpoint_every: int = 25_000,
    command: Command | None = None,
) -> list[RunRecord]:
    """Train ``plan`` on ``backend``: local processes (`run_sweep`) or Ray tasks
    (`mjinspect.bench.ray.run_sweep_ray`, at ``address``). Returns all the sweep's records;
    each names ``command`` (`mjinspect.bench.rerun`; default: this process's command line).

    Raises:
        BenchError: an unknown backend, an ``address`` without Ray, or what the backend raises.
    """
    check_execution(jobs=jobs, lockstep=lockstep, backend=backend, address=address)
    if backend == "ray":
        return run_sweep_ray(
            plan, address=address, lockstep=lockstep, progress=progress, command=command
        )
    return run_sweep(
        plan,
        jobs=jobs,
        lockstep=lockstep,
        progress=progress,
        checkpoint_every=checkpoint_every,
        command=command,
    )
