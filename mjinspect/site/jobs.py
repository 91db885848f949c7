"""The site build's work per target — describe it, render its pictures — run in worker
processes (spawned, one per usable core by default) or inline.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mjinspect.errors import UserError
from mjinspect.report import EnvReport
from mjinspect.site.cache import write_pickle
from mjinspect.site.pictures import PictureSet, render_pictures


@dataclass(frozen=True)
class Job:
    """Work for one target, done in a worker process (or inline)."""

    target: str
    slug: str
    report_cache: str | None  # write the described report here; None: already cached
    pictures: PictureSet | None  # render these files; None: nothing to render
    docs: str
    settings: Any  # ImageSettings
    steps: int
    seed: int


@dataclass(frozen=True)
class Outcome:
    """A described report (what the report cache holds)."""

    report: EnvReport
    layout_error: str | None


@dataclass(frozen=True)
class JobResult:
    """What a job made: the described report (None if it only rendered) and how long it took."""

    target: str
    outcome: Outcome | None
    seconds: float


class RenderError(UserError):
    """Pictures could not be rendered (no working OpenGL backend, most often)."""


def describe_for_site(loaded: Any, *, steps: int, seed: int) -> Outcome:
    """Every section; without the observation layout (and saying why) when it fails to verify."""
    from mjinspect.describe import SECTIONS, Section, describe_loaded
    from mjinspect.errors import LayoutError

    try:
        return Outcome(describe_loaded(loaded, steps=steps, seed=seed), None)
    except LayoutError as exc:
        sections = tuple(s for s in SECTIONS if s is not Section.OBSERVATION)
        report = describe_loaded(loaded, steps=steps, seed=seed, sections=sections)
        return Outcome(report, str(exc))


def run_job(job: Job) -> JobResult:
    """Describe and/or render one target (runs in a worker process)."""
    import warnings

    from mjinspect.targets import load

    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        loaded = load(job.target, {})
        try:
            outcome = None
            if job.report_cache is not None:
                outcome = describe_for_site(loaded, steps=job.steps, seed=job.seed)
                write_pickle(Path(job.report_cache), outcome)
            if job.pictures is not None:
                try:
                    render_pictures(loaded, job.pictures, Path(job.docs), job.settings)
                except Exception as exc:  # noqa: BLE001 - GL and codec failures, in one line
                    raise RenderError(
                        f"cannot render the pictures of '{job.target}' "
                        f"(MUJOCO_GL={os.environ.get('MUJOCO_GL', 'unset')}): "
                        f"{type(exc).__name__}: {exc}; build with --no-pictures to skip them"
                    ) from None
        finally:
            loaded.close()
    return JobResult(job.target, outcome, time.perf_counter() - start)


def worker_count(jobs: int | None, work: int) -> int:
    """Worker processes for ``work`` jobs: ``jobs`` if given, else the usable cores."""
    if work <= 1:
        return 1
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(work, jobs if jobs is not None else (cores or 1)))


def run_jobs(jobs: Sequence[Job], workers: int, done: Callable[[JobResult], None]) -> None:
    """Run ``jobs`` on ``workers`` spawned processes (inline for one), calling ``done`` on each."""
    if workers <= 1:
        for job in jobs:
            done(run_job(job))
        return
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = [pool.submit(run_job, job) for job in jobs]
        for fut in concurrent.futures.as_completed(futures):
            done(fut.result())
