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
from mjinspect.introspect.report import EnvReport
from mjinspect.site.pictures import PictureSet, camera_images, render_pictures
from mjinspect.site.tasks import Task


@dataclass(frozen=True)
class Job:
    """Work for one task, done in a worker process (or inline)."""

    task: Task
    describe: bool  # describe it (False: its stored report is current; pictures only)
    pictures: str | None  # render its pictures with this inputs hash; None: none to render
    docs: str
    settings: Any  # ImageSettings
    steps: int
    seed: int


@dataclass(frozen=True)
class Outcome:
    """A described task: its report, or why describing it was refused."""

    report: EnvReport | None
    layout_error: str | None
    error: str | None = None  # describe refused the task (one line): no report


@dataclass(frozen=True)
class JobResult:
    """What a job made: the described outcome (None if it only rendered), the picture set and
    its GLB bytes (None if none was rendered), and how long it took."""

    task: Task
    outcome: Outcome | None
    pictures: PictureSet | None
    glb: bytes | None
    seconds: float
    pictures_error: str | None = None  # the env's own step failed while animating


class RenderError(UserError):
    """Pictures could not be rendered (no working OpenGL backend, most often)."""


def describe_for_site(loaded: Any, *, steps: int, seed: int) -> Outcome:
    """Every section; without the observation layout (and saying why) when it fails to verify;
    no report at all (and saying why) when describe refuses the task."""
    from mjinspect.errors import LayoutError
    from mjinspect.introspect.describe import SECTIONS, Section, describe_loaded

    images = camera_images(loaded)
    if images:  # describe would refuse its observation after a rollout that renders every step
        report = describe_loaded(loaded, steps=steps, seed=seed, sections=())
        return Outcome(
            report,
            f"{images}; mjinspect lays out observations computed from MjData, not rendered "
            "pixels, so this page describes the model alone",
        )
    try:
        return Outcome(describe_loaded(loaded, steps=steps, seed=seed), None)
    except LayoutError as exc:
        sections = tuple(s for s in SECTIONS if s is not Section.OBSERVATION)
        report = describe_loaded(loaded, steps=steps, seed=seed, sections=sections)
        return Outcome(report, str(exc))
    except UserError as exc:
        return Outcome(None, None, str(exc))


def _in_env_step(exc: BaseException) -> bool:
    """Whether ``exc`` was raised inside the animation's env or physics step (the env's own
    code or MuJoCo's state checks), not by the renderer."""
    import traceback

    return any(
        frame.name == "step" and frame.filename.replace("\\", "/").endswith("render/images.py")
        for frame in traceback.extract_tb(exc.__traceback__)
    )


def run_job(job: Job) -> JobResult:
    """Describe and/or render one task (runs in a worker process)."""
    import warnings

    from mjinspect.introspect.targets import error_line, import_installed_packages, load
    from mjinspect.site.pictures import plan_pictures

    start = time.perf_counter()
    import_installed_packages()  # a spawned worker has not registered the ecosystem's ids
    task = job.task
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            loaded = load(task.target, task.kwargs)
        except UserError as exc:
            if not job.describe:
                raise
            return JobResult(task, Outcome(None, None, str(exc)), None, None, 0.0)
        try:
            outcome = None
            if job.describe:
                outcome = describe_for_site(loaded, steps=job.steps, seed=job.seed)
            pictures = glb = failed = None
            if job.pictures is not None and (outcome is None or outcome.error is None):
                try:
                    pictures, glb = plan_pictures(loaded, task, job.settings, job.pictures)
                    render_pictures(
                        loaded, pictures, Path(job.docs), job.settings, reset=False
                    )
                except Exception as exc:  # noqa: BLE001 - GL and codec failures, in one line
                    if _in_env_step(exc):  # the env's physics, not the renderer: this task only
                        failed = f"the env's step raised {error_line(exc)}"
                        pictures = glb = None
                        return JobResult(task, outcome, None, None, 0.0, failed)
                    raise RenderError(
                        f"cannot render the pictures of '{task.target}' "
                        f"(MUJOCO_GL={os.environ.get('MUJOCO_GL', 'unset')}): "
                        f"{type(exc).__name__}: {exc}; build with --no-pictures to skip them"
                    ) from None
        finally:
            loaded.close()
    return JobResult(task, outcome, pictures, glb, time.perf_counter() - start)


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
