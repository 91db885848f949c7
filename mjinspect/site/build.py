"""Building the site (``build_site``) and checking a committed one (``check_site``).

A build plans the pages (tasks, v4-vs-v5 version pages), finds each report and picture set in the
cache (`mjinspect.site.cache`) or has a worker make it (`mjinspect.site.jobs`), loads the run
records (`mjinspect.site.benchmarks`), renders every text file (`mjinspect.site.pages`) and writes
what changed. A check makes the same text in memory and compares it with the files on disk.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import re
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mjinspect.audit.stored import read_audit, refresh_audits
from mjinspect.errors import UserError
from mjinspect.introspect.model import model_digest
from mjinspect.introspect.versions import versions as installed_versions
from mjinspect.render import fmt
from mjinspect.site.benchmarks import load_benchmarks, sweep_asset
from mjinspect.site.cache import (
    introspection_digest,
    pictures_digest,
    pictures_key,
    registration_hash,
    report_key,
    write_file,
)
from mjinspect.site.jobs import Job, JobResult, run_jobs, worker_count
from mjinspect.site.pages import DOCS, MANIFEST, manifest, pages, static_assets
from mjinspect.site.store import (
    FAMILY_FILE,
    StoredFamily,
    TaskMeta,
    family_dir,
    read_family,
    read_meta,
    read_report,
    store_has_report,
    write_family,
    write_meta,
    write_task,
)
from mjinspect.site.tasks import (
    Described,
    FamilyId,
    Task,
    VersionMember,
    VersionPair,
    default_targets,
    family_of,
    safe_name,
    task_for,
)

DESCRIBE_STEPS = 5_000
# the reference sweep file (its [[target]] tables and sweeps), relative to the working directory
SWEEPS = "benchmarks/reference.toml"
DESCRIBE_SEED = 0
UNLIMITED_STEPS = 1_000


def busy_note(load: float | None = None, cores: int | None = None) -> str | None:
    """A warning when the machine is too busy for the env steps/s a build measures to be fair.

    The pages show how fast each task steps on the building machine; other processes on its
    cores (a benchmark sweep, say) make those figures several times too low. ``load`` is the
    1-minute load average and ``cores`` the usable cores (both read from the OS if None).
    """
    if load is None:
        load = os.getloadavg()[0]
    if cores is None:
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    cores = max(cores or 1, 1)
    if load < 0.5 * cores:
        return None
    return (
        f"the machine is busy (load average {load:.1f} on {fmt.count(cores, 'core')})"
        ": the env steps/s measured for the pages will be too low; build on a quiet machine"
    )


# Machine-dependent measurements, masked on both sides by `check_site`.
_MEASURED = (
    re.compile(r'<span class="mji-measured"[^>]*>[^<]*</span>'),
    re.compile(r"env steps per second [-+0-9.einf]+"),
)


@dataclass(frozen=True)
class BuildResult:
    """What ``build_site`` did."""

    out: Path
    tasks: tuple[str, ...]
    written: tuple[str, ...]  # files (relative to out) whose content changed
    removed: tuple[str, ...]
    described: int  # reports computed (not from the cache)
    rendered: int  # picture sets rendered (not kept)
    seconds: float


@dataclass(frozen=True)
class CheckResult:
    """What ``check_site`` found: files that differ, are missing, or should not be there."""

    out: Path
    stale: tuple[str, ...]
    missing: tuple[str, ...]
    extra: tuple[str, ...]
    built_with: Mapping[str, str] | None = None  # versions the manifest names (None: no manifest)
    installed: Mapping[str, str] | None = None  # versions a build would name now

    @property
    def ok(self) -> bool:
        """Whether every file is current."""
        return not (self.stale or self.missing or self.extra)

    @property
    def version_changes(self) -> dict[str, tuple[str, str]]:
        """Libraries whose version differs between the committed build and this install."""
        if self.built_with is None or self.installed is None:
            return {}
        return {
            lib: (self.built_with.get(lib, "unknown"), now)
            for lib, now in self.installed.items()
            if self.built_with.get(lib) != now
        }


Progress = Callable[[str, int, int], None]
"""``progress(label, done, total)`` after each target is described (and pictured)."""


@dataclass(frozen=True)
class _Generated:
    """What one generation made: text files (by path under ``out``), binary files (by path under
    docs/), the described tasks, and how many reports were described and picture sets rendered."""

    texts: dict[str, str]
    binary: dict[str, bytes]
    described: list[Described]
    described_count: int
    rendered_count: int


@dataclass
class _Plan:
    """The tasks with pages, the companions described for the version pages, the version pages
    and the families' plans; which tasks this install describes, and the stored meta of the
    others."""

    tasks: list[Task]
    companions: list[Task]
    pairs: list[VersionPair]  # version pages (older vs newer of one task)
    atlases: list[StoredFamily] = field(default_factory=list)
    here: set[str] = field(default_factory=set)  # slugs described (and pictured) by this install
    missing: dict[str, str] = field(default_factory=dict)  # family → why the site has none
    steps: dict[str, int] = field(default_factory=dict)  # slug → random-policy steps


def _steps(max_episode_steps: int | None) -> int:
    """Random-policy steps for a task's statistics: five episodes, at most `DESCRIBE_STEPS`;
    `UNLIMITED_STEPS` when the registry states no time limit (dm_control keeps its own inside
    the env, and a composer task's rollout of 5000 steps takes minutes)."""
    if not max_episode_steps:
        return UNLIMITED_STEPS
    return min(DESCRIBE_STEPS, 5 * int(max_episode_steps))


def _explicit_plan(targets: Sequence[Any], *, versions: bool) -> _Plan:
    """Pages for ``targets`` (all described here), and the v4/v5 version pages of their ids."""
    import gymnasium as gym

    from mjinspect.introspect.targets import load

    tasks = list(dict.fromkeys(_explicit_task(t) for t in targets))
    slugs = [t.slug for t in tasks]
    if len(set(slugs)) != len(slugs):
        raise UserError("two targets map to the same page name; give distinct targets")
    plan = _Plan(tasks, [], [], here=set(slugs))
    for t in tasks:
        if t.kind == "env" and t.target in gym.registry:
            plan.steps[t.slug] = _steps(gym.spec(t.target).max_episode_steps)
    if not versions:
        return plan
    ids = {t.target for t in tasks if t.kind == "env"}
    names = dict.fromkeys(
        f[0] for t in tasks if t.kind == "env" and (f := family_of(t.target)) and f[1] in (4, 5)
    )
    slug_of = {t.target: t.slug for t in tasks}
    for name in names:
        members = []
        for version in (4, 5):
            env_id = f"{name}-v{version}"
            if env_id not in gym.registry:
                continue
            error = None
            if env_id not in ids:
                try:
                    load(env_id, {}).close()
                    companion = task_for(env_id)
                    plan.companions.append(companion)
                    plan.here.add(companion.slug)
                    plan.steps[companion.slug] = _steps(gym.spec(env_id).max_episode_steps)
                except UserError as exc:
                    error = str(exc)
            members.append(VersionMember(env_id, slug_of.get(env_id), error))
        if len(members) > 1:
            plan.pairs.append(VersionPair(name, safe_name(name), tuple(members)))
    return plan


def _explicit_task(target: Any) -> Task:
    """The page of a target given as a string (env id or model file) or as ``(env id, task
    kwargs)`` (``("Meta-World/MT1", {"env_name": "reach-v3"})``)."""
    from mjinspect.site.atlas import task_slug, task_title

    if isinstance(target, str):
        return task_for(target)
    env_id, kwargs = target
    task = task_for(env_id)
    return dataclasses.replace(
        task,
        slug=task_slug(env_id, kwargs),
        title=task_title(env_id, kwargs),
        task_kwargs=tuple(sorted(kwargs.items())),
    )


def _describes_here(family: Any, stored: StoredFamily | None) -> str | None:
    """Why this install does not describe ``family`` (None: it does). It does when the family's
    package is installed, the installed MuJoCo is one the family was measured to build on, and
    its committed reports were not made on a newer MuJoCo."""
    from mjinspect.introspect.families import mujoco_version, packages, version_key

    package = next((p for p in packages() if p.pypi == family.package), None)
    if package is not None and not package.importable:
        return f"{package.pypi} is not installed; {package.how_to_install()}"
    installed = mujoco_version()
    good = family.builds_on()
    if good and not version_key(good[0]) <= version_key(installed) <= version_key(good[-1]):
        return (
            f"{family.title} builds on mujoco {family.range_text()} and mujoco {installed} is "
            f"installed; build it in a venv with its pins (`bash scripts/build-site`)"
        )
    made = None if stored is None else stored.versions.get("mujoco")
    if made is not None and version_key(made) > version_key(installed):
        return f"its reports were made on the newer mujoco {made}"
    return None


def _atlas_plan(out: Path, *, versions: bool, only: Sequence[str] | None, write: bool) -> _Plan:
    """Pages for every task of every family (`mjinspect.site.atlas`): described here where the
    family builds here (and ``write``), else read from its committed reports."""
    from mjinspect.catalog import env_catalog
    from mjinspect.introspect import families as registry
    from mjinspect.site.atlas import plan_family

    plan = _Plan([], [], [])
    rows = None
    known = {f.name for f in registry.families()}
    unknown = sorted(set(only or ()) - known)
    if unknown:
        raise UserError(f"unknown family {unknown[0]!r}; choose from {', '.join(sorted(known))}")
    for fam in registry.families():
        stored = read_family(out, fam.name)
        why_not = _describes_here(fam, stored)
        here = write and why_not is None and (only is None or fam.name in only)
        if here:
            if rows is None:
                rows = env_catalog()
            mine = [r for r in rows if r.family == fam.title]
            package = next((p for p in registry.packages() if p.pypi == fam.package), None)
            prefixes = package.id_prefixes if package is not None else ()
            atlas = plan_family(fam.name, fam.title, fam.package, mine, prefixes=prefixes)
            stored = StoredFamily(atlas, _family_versions(mine))
        elif stored is None:
            plan.missing[fam.name] = why_not or "not built yet: run `mjinspect site build`"
            continue
        plan.atlases.append(stored)
        limits = {(r.row.id, repr(sorted(r.row.kwargs.items()))): r.row for r in stored.atlas.rows}
        pages = {r.page: r.row for r in stored.atlas.rows if r.relation == "page"}
        for t in stored.atlas.tasks:
            task = Task(t.env_id, t.slug, t.title, "env", fam.name, tuple(sorted(t.kwargs.items())))
            plan.tasks.append(task)
            # the page's own row (its kwargs are the task's, without the seed it is described with)
            row = pages.get(t.slug)
            plan.steps[t.slug] = _steps(row.max_episode_steps if row is not None else None)
            if here:
                plan.here.add(t.slug)
            if not versions or t.companion is None:
                continue
            companion = Task(
                t.companion, safe_name(t.companion), safe_name(t.companion), "env", fam.name
            )
            plan.companions.append(companion)
            crow = limits.get((t.companion, repr([])))
            plan.steps[companion.slug] = _steps(crow.max_episode_steps if crow else None)
            if here:
                plan.here.add(companion.slug)
            name = (family_of(t.env_id) or FamilyId(t.env_id, 0)).name
            plan.pairs.append(
                VersionPair(
                    name,
                    safe_name(name),
                    (
                        VersionMember(t.companion, None, None),
                        VersionMember(t.env_id, t.slug, None),
                    ),
                )
            )
    return plan


def _family_versions(rows: Sequence[Any]) -> dict[str, str]:
    """The versions of this install and of the package the family's ids come from."""
    import gymnasium as gym

    from mjinspect.introspect.families import package_versions

    extra: dict[str, str] = {}
    for row in rows[:1]:
        with contextlib.suppress(Exception):
            extra = package_versions(gym.spec(row.id))
    return installed_versions() | extra


def _task_keys(
    task: Task, steps: int, code: str, picture_code: str, settings: Any
) -> tuple[str, str]:
    """The report key and the pictures inputs hash of a task, without building an env id (its
    registration stands for its model, `registration_hash`); a model file is compiled."""
    from mjinspect.introspect.targets import load

    mark = None
    if task.kind == "env":
        mark = registration_hash(task.target, task.kwargs)
    if mark is None:
        loaded = load(task.target, task.kwargs)
        try:
            mark = model_digest(loaded.model)
        finally:
            loaded.close()
    return (
        report_key(task.target, mark, code, steps, DESCRIBE_SEED, task.kwargs),
        pictures_key(task.target, mark, picture_code, settings, task.kwargs),
    )


def _generate(
    targets: Sequence[Any] | None,
    *,
    out: Path,
    results: Path,
    pictures: bool,
    versions: bool,
    v4: bool,
    jobs: int | None,
    progress: Progress | None,
    write: bool,
    sweeps: Path | None = None,
    only: Sequence[str] | None = None,
    reports_only: bool = False,
    steps: int | None = None,
) -> _Generated:
    """Describe, picture and render everything (in memory; reports and pictures are written
    when ``write``, and for explicit ``targets`` always: the stored reports are the cache)."""
    import warnings

    from mjinspect.diff import compare
    from mjinspect.introspect.targets import import_installed_packages
    from mjinspect.render.images import ImageSettings

    import_installed_packages()  # the ecosystem's ids (gymnasium_robotics, shimmy, metaworld)
    settings = ImageSettings()
    if targets:
        plan = _explicit_plan(list(targets), versions=versions)
    elif v4:
        plan = _explicit_plan(default_targets(v4=True), versions=versions)
    else:
        plan = _atlas_plan(out, versions=versions, only=only, write=write)
    if steps is not None:
        plan.steps = {t.slug: steps for t in [*plan.tasks, *plan.companions]}
    store = write or bool(targets) or v4
    docs = out / DOCS
    code = introspection_digest()
    picture_code = pictures_digest()
    everything = [*plan.tasks, *plan.companions]
    pages_of = {t.slug for t in plan.tasks}
    metas: dict[str, TaskMeta | None] = {}
    todo: list[Job] = []
    keys: dict[str, tuple[str, str]] = {}
    total = len(everything)
    finished = 0

    def tick(label: str) -> None:
        nonlocal finished
        finished += 1
        if progress is not None:
            progress(label, finished, total)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for task in everything:
            meta = read_meta(out, task.family, task.slug)
            metas[task.slug] = meta
            if task.slug not in plan.here:
                tick(task.target)
                continue
            n_steps = plan.steps.get(task.slug, DESCRIBE_STEPS)
            rkey, pkey = _task_keys(task, n_steps, code, picture_code, settings)
            keys[task.slug] = (rkey, pkey)
            stored = (
                meta is not None
                and meta.key == rkey
                and meta.steps == n_steps
                and (meta.error is not None or store_has_report(out, task.family, task.slug))
            )
            want_pictures = (
                pictures and task.slug in pages_of and (meta is None or meta.error is None)
            )
            current = (
                not want_pictures
                or (
                    meta is not None
                    and meta.pictures is not None
                    and meta.pictures.inputs == pkey
                    and all((docs / f).is_file() for f in meta.pictures.files())
                )
                # the env's own step failed while animating: tried again with a new report
                or (stored and meta is not None and meta.pictures_error is not None)
                or not write
            )
            if stored and current:
                tick(task.target)
                continue
            todo.append(
                Job(
                    task=task,
                    describe=not stored,
                    pictures=pkey if want_pictures and not current else None,
                    docs=str(docs),
                    settings=settings,
                    steps=n_steps,
                    seed=DESCRIBE_SEED,
                )
            )

    described_count = sum(j.describe for j in todo)
    rendered_count = sum(j.pictures is not None for j in todo)
    todo.sort(key=lambda j: (j.pictures is None, not j.describe))

    def done(result: JobResult) -> None:
        task = result.task
        old = metas.get(task.slug)
        rkey, _ = keys[task.slug]
        outcome = result.outcome
        report = None
        if outcome is not None:
            meta = TaskMeta(
                target=task.target,
                kwargs=task.kwargs,
                steps=plan.steps.get(task.slug, DESCRIBE_STEPS),
                seed=DESCRIBE_SEED,
                key=rkey,
                layout_error=outcome.layout_error,
                error=outcome.error,
                pictures=old.pictures if old is not None else None,
            )
            report = outcome.report
        else:
            assert old is not None
            meta = old
        if result.pictures_error is not None:
            meta = dataclasses.replace(meta, pictures=None, pictures_error=result.pictures_error)
        if result.pictures is not None:
            meta = dataclasses.replace(meta, pictures=result.pictures, pictures_error=None)
            if result.glb is not None and write:
                write_file(docs / result.pictures.glb.path, result.glb)
        if store:
            if outcome is not None:
                write_task(out, task.family, task.slug, meta, report)
            else:
                write_meta(out, task.family, task.slug, meta)
        metas[task.slug] = meta
        tick(task.target)

    run_jobs(todo, worker_count(jobs, len(todo)), done)
    if write:
        described_here = {t.family for t in everything if t.slug in plan.here}
        for stored_family in plan.atlases:
            name = stored_family.atlas.name
            if name not in described_here:
                continue
            write_family(out, stored_family)
            # reports of ids the family no longer plans a page (or comparison) for
            keep = {
                f"{t.slug}{ext}"
                for t in everything
                if t.family == name
                for ext in (".json", ".site.json", ".audit.json")
            }
            for path in family_dir(out, name).glob("*.json"):
                if path.name != FAMILY_FILE and path.name not in keep:
                    path.unlink()
    if reports_only:
        return _Generated({}, {}, [], described_count, rendered_count)

    def described_of(task: Task, with_pictures: bool) -> Described:
        meta = metas.get(task.slug)
        report = read_report(out, task.family, task.slug) if meta is not None else None
        return Described(
            task,
            report,
            meta.pictures if (with_pictures and meta is not None and pictures) else None,
            meta.layout_error if meta is not None else None,
            pictures_error=meta.pictures_error if meta is not None and pictures else None,
            error=None
            if meta is not None and report is not None
            else (
                meta.error if meta is not None and meta.error else "no report: not described yet"
            ),
        )

    described = [described_of(t, True) for t in plan.tasks]
    companions = {c.target: described_of(c, False) for c in plan.companions}
    reports = {d.task.target: d for d in described} | companions
    comparisons = {}
    for fam in plan.pairs:
        ok = [m.env_id for m in fam.members if m.error is None]
        if len(ok) == 2 and all(reports.get(i) is not None and reports[i].report for i in ok):
            a, b = reports[ok[0]], reports[ok[1]]
            comparisons[fam.name] = compare(
                a.report, b.report, kwargs_a=a.report.constructor, kwargs_b=b.report.constructor
            )
    good = [d for d in described if d.report is not None]
    bench = load_benchmarks(
        results, docs if write else None, curves_for={t.target for t in plan.tasks}
    )
    if write:  # every stored report's audit (companions' too): reports and docstrings only
        refresh_audits(out)
    audits = {d.task.slug: read_audit(out, d.task.family, d.task.slug) for d in good}
    texts = pages(
        good,
        {k: v for k, v in companions.items() if v.report is not None},
        [f for f in plan.pairs if f.name in comparisons or not plan.atlases],
        comparisons,
        bench,
        settings=settings,
        pictures=pictures,
        results=results,
        sweeps=sweeps,
        atlases=plan.atlases,
        all_described=described,
        missing=plan.missing,
        audits=audits,
    )
    binary: dict[str, bytes] = dict(static_assets())
    for path, data in bench.files:  # the run records, so the records page can link them
        binary[path] = data
    if sweeps is not None and sweeps.is_file():
        binary[sweep_asset(sweeps)] = sweeps.read_bytes()
    assets = [
        *binary,
        *(f for d in good if d.pictures is not None for f in d.pictures.files()),
        *(p for t in bench.tasks.values() for _, p in t.curves),
    ]
    texts[MANIFEST] = manifest(good, texts, sorted(set(assets)))
    return _Generated(texts, binary, good, described_count, rendered_count)


def build_site(
    targets: Sequence[Any] | None = None,
    *,
    out: str | os.PathLike[str] = "site",
    results: str | os.PathLike[str] = "results",
    pictures: bool = True,
    versions: bool = True,
    v4: bool = False,
    jobs: int | None = None,
    progress: Progress | None = None,
    sweeps: str | os.PathLike[str] | None = SWEEPS,
    only: Sequence[str] | None = None,
    reports_only: bool = False,
    steps: int | None = None,
) -> BuildResult:
    """Write the MkDocs project for ``targets`` under ``out`` (see the module docstring).

    Args:
        targets: env ids or model files, or ``(env id, task kwargs)`` pairs (a Meta-World
            task: ``("Meta-World/MT1", {"env_name": "reach-v3"})``); default the atlas: every
            task of every family
            (`mjinspect.site.atlas`), described where the family builds here, else rendered
            from its committed reports (``out/reports``).
        out: the project directory.
        results: the run-records directory (a missing one means no runs yet).
        pictures: render pictures, animations and GLB files (False: pages say they were not).
        versions: write the version pages (an older version against the newest, v4 vs v5),
            describing the older version too.
        v4: add the v4 ids to the default targets.
        jobs: worker processes for describing and rendering (default: the usable cores).
        progress: called after each target is done.
        sweeps: a sweep file whose ``[[target]]`` tables and sweeps the benchmark page checks
            against the records (skipped if the file does not exist).
        only: describe only these families (names from ``families.toml``); the others are
            rendered from their committed reports.
        reports_only: describe and picture, write the reports, render no page.
        steps: random-policy steps per task (default: five episodes, at most 5000).

    Returns:
        A ``BuildResult``.

    Raises:
        UserError: a bad target, or an unwritable ``out``.
    """
    start = time.perf_counter()
    root = Path(out)
    made = _generate(
        targets,
        out=root,
        results=Path(results),
        pictures=pictures,
        versions=versions,
        v4=v4,
        jobs=jobs,
        progress=progress,
        write=True,
        sweeps=None if sweeps is None else Path(sweeps),
        only=only,
        reports_only=reports_only,
        steps=steps,
    )
    written = []
    if reports_only:
        return BuildResult(
            out=root,
            tasks=(),
            written=(),
            removed=(),
            described=made.described_count,
            rendered=made.rendered_count,
            seconds=time.perf_counter() - start,
        )
    files = {p: s.encode("utf-8") for p, s in made.texts.items()}
    files.update({f"{DOCS}/{p}": b for p, b in made.binary.items()})
    old = _previous_files(root)
    for rel, data in files.items():
        path = root / rel
        with contextlib.suppress(OSError):
            if path.read_bytes() == data:
                continue
        write_file(path, data)
        written.append(rel)
    keep = set(files) | {f"{DOCS}/{f}" for f in json.loads(made.texts[MANIFEST])["assets"]}
    removed = []
    for rel in sorted(old - keep):
        with contextlib.suppress(FileNotFoundError):
            (root / rel).unlink()
            removed.append(rel)
    return BuildResult(
        out=root,
        tasks=tuple(d.task.target for d in made.described),
        written=tuple(written),
        removed=tuple(removed),
        described=made.described_count,
        rendered=made.rendered_count,
        seconds=time.perf_counter() - start,
    )


def _previous_files(root: Path) -> set[str]:
    """Files an earlier build generated (from its manifest), relative to ``root``."""
    try:
        data = json.loads((root / MANIFEST).read_text())
    except (OSError, json.JSONDecodeError):
        return set()
    files = set(data.get("files", []))
    files |= {f"{DOCS}/{a}" for a in data.get("assets", [])}
    # Only paths inside the project: a hand-edited manifest must not delete anything else.
    return {f for f in files if not Path(f).is_absolute() and ".." not in Path(f).parts}


def mask_measured(text: str) -> str:
    """``text`` with machine-dependent measurements replaced by a placeholder."""
    for pattern in _MEASURED:
        text = pattern.sub("<measured>", text)
    return text


def check_site(
    targets: Sequence[Any] | None = None,
    *,
    out: str | os.PathLike[str] = "site",
    results: str | os.PathLike[str] = "results",
    pictures: bool = True,
    versions: bool = True,
    v4: bool = False,
    jobs: int | None = None,
    progress: Progress | None = None,
    sweeps: str | os.PathLike[str] | None = SWEEPS,
) -> CheckResult:
    """Whether the text files under ``out`` are what ``build_site`` would write now.

    Writes nothing but the report cache. Same arguments as ``build_site``; compares as the module
    docstring says.
    """
    root = Path(out)
    texts = _generate(
        targets,
        out=root,
        results=Path(results),
        pictures=pictures,
        versions=versions,
        v4=v4,
        jobs=jobs,
        progress=progress,
        write=False,
        sweeps=None if sweeps is None else Path(sweeps),
    ).texts
    stale, missing = [], []
    for rel, text in texts.items():
        path = root / rel
        try:
            current = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            missing.append(rel)
            continue
        if mask_measured(current) != mask_measured(text):
            stale.append(rel)
    docs = root / DOCS
    extra = sorted(
        rel
        for p in (docs.rglob("*.md") if docs.is_dir() else ())
        if (rel := p.relative_to(root).as_posix()) not in texts
    )
    try:
        built_with = json.loads((root / MANIFEST).read_text(encoding="utf-8")).get("versions")
    except (OSError, ValueError, AttributeError):
        built_with = None
    return CheckResult(
        root, tuple(stale), tuple(missing), tuple(extra), built_with, installed_versions()
    )
