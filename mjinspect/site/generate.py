"""One generation of the site, in memory, as a pipeline of named steps:

1. `plan_build` (`mjinspect.site.plan`): the tasks, companions and version pages;
2. `find_work`: each task's stored meta and cache keys, and a job for each task whose report or
   pictures are not current;
3. `run_work`: the jobs run (in worker processes), each result stored as it comes
   (`store_result`), and the reports a family no longer plans removed (`prune_reports`);
4. `load`: every task read back from the store, the run records and the stored audits;
5. `compare_versions`: the two reports of each version page (`mjinspect.diff.compare`);
6. `render_pages`: every text file (`mjinspect.site.pages`);
7. `add_manifest`: the static assets, the run records, and the manifest listing them.

`generate` runs them; `mjinspect.site.build` writes (or checks) what it made.
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from mjinspect.audit.stored import read_audit, refresh_audits
from mjinspect.cache import code_digest
from mjinspect.introspect.model import model_digest
from mjinspect.site.benchmarks import Benchmarks, load_benchmarks, sweep_asset
from mjinspect.site.cache import (
    pictures_digest,
    pictures_key,
    registration_hash,
    report_key,
    write_file,
)
from mjinspect.site.described import Described
from mjinspect.site.envcode import read_code, refresh_codes
from mjinspect.site.jobs import Job, JobResult, run_jobs, worker_count
from mjinspect.site.pages import DOCS, MANIFEST, SiteContent, manifest, pages, static_assets
from mjinspect.site.plan import DESCRIBE_SEED, DESCRIBE_STEPS, BuildOptions, Plan, plan_build
from mjinspect.site.store import (
    FAMILY_FILE,
    TaskMeta,
    family_dir,
    read_meta,
    read_report,
    store_has_report,
    write_family,
    write_meta,
    write_task,
)
from mjinspect.site.tasks import Task

if TYPE_CHECKING:
    from mjinspect.audit.stored import StoredAudit
    from mjinspect.diff import Comparison
    from mjinspect.render.images import ImageSettings
    from mjinspect.site.envcode import StoredCode
    from mjinspect.site.plan import Progress


@dataclass(frozen=True)
class Generated:
    """What one generation made: text files (by path under ``out``), binary files (by path under
    docs/), the described tasks, and how many reports were described and picture sets rendered."""

    texts: dict[str, str]
    binary: dict[str, bytes]
    described: list[Described]
    described_count: int
    rendered_count: int


@dataclass
class Work:
    """Each planned task's stored meta (updated as jobs finish) and cache keys, the jobs to run,
    and the progress: every task is ticked once, when found current or when its job is done."""

    metas: dict[str, TaskMeta | None]
    keys: dict[str, tuple[str, str]]  # slug → (report key, pictures inputs hash)
    todo: list[Job]
    total: int
    progress: Progress | None
    finished: int = 0

    def tick(self, label: str) -> None:
        self.finished += 1
        if self.progress is not None:
            self.progress(label, self.finished, self.total)


@dataclass(frozen=True)
class Loaded:
    """What the pages are rendered from: the tasks with pages and the companions read back from
    the store, the run records, and the stored audit of each task with a report."""

    described: list[Described]  # every task with a page, reported or not
    companions: dict[str, Described]  # env id → a companion of a version page
    bench: Benchmarks
    audits: dict[str, StoredAudit | None]
    codes: dict[str, StoredCode | None] = field(default_factory=dict)  # `mjinspect.site.envcode`

    @property
    def good(self) -> list[Described]:
        """The tasks with a report: each gets a page."""
        return [d for d in self.described if d.report is not None]


def generate(options: BuildOptions) -> Generated:
    """Describe, picture and render everything (in memory; reports and pictures are written
    when ``options.write``, and for explicit targets always: the stored reports are the cache)."""
    from mjinspect.introspect.targets import import_installed_packages
    from mjinspect.render.images import ImageSettings

    import_installed_packages()  # the ecosystem's ids (gymnasium_robotics, shimmy, metaworld)
    settings = ImageSettings()
    plan = plan_build(options)
    work = find_work(plan, options, settings)
    described_count = sum(j.describe for j in work.todo)
    rendered_count = sum(j.pictures is not None for j in work.todo)
    run_work(work, plan, options)
    if options.reports_only:
        return Generated({}, {}, [], described_count, rendered_count)
    loaded = load(plan, work.metas, options)
    comparisons = compare_versions(plan, loaded)
    texts = render_pages(plan, loaded, comparisons, options, settings)
    binary = add_manifest(texts, loaded, options)
    return Generated(texts, binary, loaded.good, described_count, rendered_count)


# --------------------------------------------------------------------------- keys and jobs


def task_keys(
    task: Task, steps: int, code: str, picture_code: str, settings: ImageSettings
) -> tuple[str, str]:
    """The report key and the pictures inputs hash of a task, without building an env id (its
    registration stands for its model, `registration_hash`); a model file is compiled."""
    from mjinspect.introspect.targets import load as load_target

    mark = None
    if task.kind == "env":
        mark = registration_hash(task.target, task.kwargs)
    if mark is None:
        loaded = load_target(task.target, task.kwargs)
        try:
            mark = model_digest(loaded.model)
        finally:
            loaded.close()
    return (
        report_key(task.target, mark, code, steps, DESCRIBE_SEED, task.kwargs),
        pictures_key(task.target, mark, picture_code, settings, task.kwargs),
    )


def find_work(plan: Plan, options: BuildOptions, settings: ImageSettings) -> Work:
    """Each task's stored meta and keys (tasks described here only), and the jobs for those
    whose report or wanted pictures are not current, pictures first."""
    code, picture_code = code_digest(), pictures_digest()
    everything = plan.everything
    pages_of = {t.slug for t in plan.tasks}
    work = Work({}, {}, [], len(everything), options.progress)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for task in everything:
            meta = read_meta(options.out, task.family, task.slug)
            work.metas[task.slug] = meta
            if task.slug not in plan.here:
                work.tick(task.target)
                continue
            steps = plan.steps.get(task.slug, DESCRIBE_STEPS)
            keys = task_keys(task, steps, code, picture_code, settings)
            work.keys[task.slug] = keys
            pictures = options.pictures and task.slug in pages_of
            job = _job(task, meta, keys, steps, options, settings, pictures=pictures)
            if job is None:
                work.tick(task.target)
            else:
                work.todo.append(job)
    work.todo.sort(key=lambda j: (j.pictures is None, not j.describe))
    return work


def _pictures_current(meta: TaskMeta | None, inputs: str, docs: Path) -> bool:
    """Whether the stored pictures were made from ``inputs`` and every file exists."""
    return (
        meta is not None
        and meta.pictures is not None
        and meta.pictures.inputs == inputs
        and all((docs / f).is_file() for f in meta.pictures.files())
    )


def _job(
    task: Task,
    meta: TaskMeta | None,
    keys: tuple[str, str],
    steps: int,
    options: BuildOptions,
    settings: ImageSettings,
    *,
    pictures: bool,
) -> Job | None:
    """The job of a task whose report or wanted pictures are not current (None: both are)."""
    rkey, pkey = keys
    docs = options.out / DOCS
    stored = (
        meta is not None
        and meta.key == rkey
        and meta.steps == steps
        and (meta.error is not None or store_has_report(options.out, task.family, task.slug))
    )
    want_pictures = pictures and (meta is None or meta.error is None)
    current = (
        not want_pictures
        or _pictures_current(meta, pkey, docs)
        # the env's own step failed while animating: tried again with a new report
        or (stored and meta is not None and meta.pictures_error is not None)
        or not options.write
    )
    if stored and current:
        return None
    return Job(
        task=task,
        describe=not stored,
        pictures=pkey if want_pictures and not current else None,
        docs=str(docs),
        settings=settings,
        steps=steps,
        seed=DESCRIBE_SEED,
    )


# --------------------------------------------------------------------------- running, storing


def run_work(work: Work, plan: Plan, options: BuildOptions) -> None:
    """Run the jobs, storing each result as it comes; then, when writing, the families' plans
    and the removal of reports they no longer need."""
    done = functools.partial(store_result, work, plan, options)
    run_jobs(work.todo, worker_count(options.jobs, len(work.todo)), done)
    if options.write:
        prune_reports(plan, options)


def store_result(work: Work, plan: Plan, options: BuildOptions, result: JobResult) -> None:
    """A finished job's meta (and report, GLB file) recorded, and stored when the build stores."""
    task = result.task
    old = work.metas.get(task.slug)
    outcome = result.outcome
    if outcome is not None:
        meta = TaskMeta(
            target=task.target,
            kwargs=task.kwargs,
            steps=plan.steps.get(task.slug, DESCRIBE_STEPS),
            seed=DESCRIBE_SEED,
            key=work.keys[task.slug][0],
            layout_error=outcome.layout_error,
            error=outcome.error,
            pictures=old.pictures if old is not None else None,
        )
    else:
        assert old is not None
        meta = old
    if result.pictures_error is not None:
        meta = dataclasses.replace(meta, pictures=None, pictures_error=result.pictures_error)
    if result.pictures is not None:
        meta = dataclasses.replace(meta, pictures=result.pictures, pictures_error=None)
        if result.glb is not None and options.write:
            write_file(options.out / DOCS / result.pictures.glb.path, result.glb)
    if options.store:
        if outcome is not None:
            write_task(options.out, task.family, task.slug, meta, outcome.report)
        else:
            write_meta(options.out, task.family, task.slug, meta)
    work.metas[task.slug] = meta
    work.tick(task.target)


def prune_reports(plan: Plan, options: BuildOptions) -> None:
    """Write the plan of each family described here, and remove its stored reports of ids it no
    longer plans a page (or comparison) for."""
    everything = plan.everything
    described_here = {t.family for t in everything if t.slug in plan.here}
    for stored_family in plan.atlases:
        name = stored_family.atlas.name
        if name not in described_here:
            continue
        write_family(options.out, stored_family)
        keep = {
            f"{t.slug}{ext}"
            for t in everything
            if t.family == name
            for ext in (".json", ".site.json", ".audit.json", ".code.json")
        }
        for path in family_dir(options.out, name).glob("*.json"):
            if path.name != FAMILY_FILE and path.name not in keep:
                path.unlink()


# --------------------------------------------------------------------------- loading, comparing


def _described(
    task: Task, meta: TaskMeta | None, options: BuildOptions, *, page: bool
) -> Described:
    """A task read back from the store, with its picture set if it has a ``page`` and why its
    pictures failed. A build links the picture files found under docs/ (whatever made them:
    this build, an earlier one, the venv of another family), so a page never shows a broken
    picture and says how to build the missing ones; ``--no-pictures`` renders none but still
    links those there. A check compares with the full site the stored metas record (every
    file there), unless it is a ``--no-pictures`` check, whose pages have none."""
    out = options.out
    report = read_report(out, task.family, task.slug) if meta is not None else None
    error = None
    if meta is None or report is None:
        error = meta.error if meta is not None and meta.error else "no report: not described yet"
    wanted = options.pictures or options.write
    pictures = meta.pictures if (page and meta is not None and wanted) else None
    built = None
    if pictures is not None and options.write:
        built = frozenset(f for f in pictures.files() if (out / DOCS / f).is_file())
    return Described(
        task,
        report,
        pictures,
        meta.layout_error if meta is not None else None,
        pictures_error=meta.pictures_error if meta is not None and wanted else None,
        error=error,
        built=built,
    )


def load(plan: Plan, metas: dict[str, TaskMeta | None], options: BuildOptions) -> Loaded:
    """Every planned task read back from the store, the run records (their curves written
    under docs/ when writing), and the stored audits (refreshed first when writing)."""
    described = [_described(t, metas.get(t.slug), options, page=True) for t in plan.tasks]
    companions = {
        c.target: _described(c, metas.get(c.slug), options, page=False) for c in plan.companions
    }
    docs = options.out / DOCS if options.write else None
    bench = load_benchmarks(options.results, docs, curves_for={t.target for t in plan.tasks})
    if options.write:  # every stored report's audit (companions' too): reports and docstrings only
        refresh_audits(options.out)
    audits = {
        d.task.slug: read_audit(options.out, d.task.family, d.task.slug)
        for d in described
        if d.report is not None
    }
    good = [(d.task.family, d.task.slug) for d in described if d.report is not None]
    if options.write:  # the env code each page shows: signatures and docstrings only
        refresh_codes(options.out, [t for t in good if t[0] != "files"])
    codes = {slug: read_code(options.out, family, slug) for family, slug in good}
    return Loaded(described, companions, bench, audits, codes)


def compare_versions(plan: Plan, loaded: Loaded) -> dict[str, Comparison]:
    """The comparison of each version page whose two members were both described."""
    from mjinspect.diff import compare

    reports = {d.task.target: d for d in loaded.described} | loaded.companions
    comparisons = {}
    for pair in plan.pairs:
        ok = [m.env_id for m in pair.members if m.error is None]
        if len(ok) == 2 and all(reports.get(i) is not None and reports[i].report for i in ok):
            a, b = reports[ok[0]].report, reports[ok[1]].report
            assert a is not None and b is not None
            comparisons[pair.name] = compare(a, b, kwargs_a=a.constructor, kwargs_b=b.constructor)
    return comparisons


# --------------------------------------------------------------------------- rendering


def render_pages(
    plan: Plan,
    loaded: Loaded,
    comparisons: dict[str, Comparison],
    options: BuildOptions,
    settings: ImageSettings,
) -> dict[str, str]:
    """Every text file but the manifest (`mjinspect.site.pages`)."""
    content = SiteContent(
        described=loaded.good,
        companions={k: v for k, v in loaded.companions.items() if v.report is not None},
        pairs=[p for p in plan.pairs if p.name in comparisons or not plan.atlases],
        comparisons=comparisons,
        bench=loaded.bench,
        settings=settings,
        pictures=options.pictures,
        results=options.results,
        sweeps=options.sweeps,
        atlases=plan.atlases,
        all_described=loaded.described,
        missing=plan.missing,
        audits=loaded.audits,
        codes=loaded.codes,
    )
    return pages(content)


def add_manifest(texts: dict[str, str], loaded: Loaded, options: BuildOptions) -> dict[str, bytes]:
    """The binary files (static assets, run records, the sweep file), by path under docs/; the
    manifest of every file and asset is added to ``texts``."""
    binary: dict[str, bytes] = dict(static_assets())
    for path, data in loaded.bench.files:  # the run records, so the records page can link them
        binary[path] = data
    sweeps = options.sweeps
    if sweeps is not None and sweeps.is_file():
        binary[sweep_asset(sweeps)] = sweeps.read_bytes()
    good = loaded.good
    assets = [
        *binary,
        *(f for d in good if d.pictures is not None for f in d.pictures.files()),
        *(p for t in loaded.bench.tasks.values() for _, p in t.curves),
    ]
    texts[MANIFEST] = manifest(good, texts, sorted(set(assets)))
    return binary
