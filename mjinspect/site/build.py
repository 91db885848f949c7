"""Building the site (``build_site``) and checking a committed one (``check_site``).

A build plans the pages (tasks, v4-vs-v5 families), finds each report and picture set in the
cache (`mjinspect.site.cache`) or has a worker make it (`mjinspect.site.jobs`), loads the run
records (`mjinspect.site.benchmarks`), renders every text file (`mjinspect.site.pages`) and writes
what changed. A check makes the same text in memory and compares it with the files on disk.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from mjinspect.errors import UserError
from mjinspect.model import model_digest
from mjinspect.render import fmt
from mjinspect.site.benchmarks import load_benchmarks, sweep_asset
from mjinspect.site.cache import (
    introspection_digest,
    pictures_digest,
    pictures_key,
    read_pickle,
    report_key,
    write_file,
)
from mjinspect.site.jobs import Job, JobResult, Outcome, run_jobs, worker_count
from mjinspect.site.pages import DOCS, MANIFEST, manifest, pages, static_assets
from mjinspect.site.pictures import PictureSet, pictures_current, plan_pictures
from mjinspect.site.tasks import (
    Described,
    Family,
    FamilyMember,
    Task,
    default_targets,
    family_of,
    safe_name,
    task_for,
)
from mjinspect.versions import versions

CACHE_DIR = ".cache"
DESCRIBE_STEPS = 5_000
# the reference sweep file (its [[target]] tables and sweeps), relative to the working directory
SWEEPS = "benchmarks/reference.toml"
DESCRIBE_SEED = 0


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
    """The tasks with pages, the other family members to describe, and the families."""

    tasks: list[Task]
    companions: list[str]
    families: list[Family]
    errors: dict[str, str] = field(default_factory=dict)  # companion id → why it cannot build


def _plan(targets: Sequence[str], *, families: bool) -> _Plan:
    """Page names for ``targets``, and the families their ids belong to (``families``)."""
    import gymnasium as gym

    from mjinspect.targets import load

    tasks = [task_for(t) for t in dict.fromkeys(targets)]
    slugs = [t.slug for t in tasks]
    if len(set(slugs)) != len(slugs):
        raise UserError("two targets map to the same page name; give distinct targets")
    plan = _Plan(tasks, [], [])
    if not families:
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
                    plan.companions.append(env_id)
                except UserError as exc:
                    error = str(exc)
            members.append(FamilyMember(env_id, slug_of.get(env_id), error))
        if len(members) > 1:
            plan.families.append(Family(name, safe_name(name), tuple(members)))
    return plan


def _generate(
    targets: Sequence[str] | None,
    *,
    out: Path,
    results: Path,
    pictures: bool,
    families: bool,
    v4: bool,
    jobs: int | None,
    progress: Progress | None,
    write: bool,
    sweeps: Path | None = None,
) -> _Generated:
    """Describe, picture and render everything (in memory; pictures too when ``write``)."""
    import warnings

    from mjinspect.compare import compare
    from mjinspect.render.images import ImageSettings
    from mjinspect.targets import load

    settings = ImageSettings()
    chosen = list(targets) if targets else default_targets(v4=v4)
    plan = _plan(chosen, families=families)
    docs = out / DOCS
    cache = out / CACHE_DIR
    code = introspection_digest()
    picture_code = pictures_digest()
    everything = [*(t.target for t in plan.tasks), *plan.companions]
    task_by_target = {t.target: t for t in plan.tasks}
    binary: dict[str, bytes] = {}
    cached: dict[str, Outcome] = {}
    planned: dict[str, PictureSet] = {}
    todo: list[Job] = []
    sizes: dict[str, int] = {}
    total = len(everything)
    finished = 0

    def tick(label: str) -> None:
        nonlocal finished
        finished += 1
        if progress is not None:
            progress(label, finished, total)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for target in everything:
            loaded = load(target, {})
            try:
                mhash = model_digest(loaded.model)
                sizes[target] = int(loaded.model.nbody) + int(loaded.model.ngeom)
                rkey = report_key(target, mhash, code, DESCRIBE_STEPS, DESCRIBE_SEED)
                rpath = cache / "reports" / f"{rkey}.pickle"
                hit = read_pickle(rpath) if rpath.is_file() else None
                if not isinstance(hit, Outcome):
                    hit = None
                if hit is not None:
                    cached[target] = hit
                task = task_by_target.get(target)
                need_pictures: PictureSet | None = None
                if task is not None and pictures:
                    pkey = pictures_key(target, mhash, picture_code, settings)
                    pset, glb_bytes = plan_pictures(loaded, task, settings, pkey)
                    planned[target] = pset
                    binary[pset.glb.path] = glb_bytes
                    record = cache / "pictures" / f"{task.slug}.json"
                    if write and not pictures_current(docs, record, pset):
                        need_pictures = pset
            finally:
                loaded.close()
            if hit is None or need_pictures is not None:
                todo.append(
                    Job(
                        target=target,
                        slug=task.slug if task is not None else safe_name(target),
                        report_cache=str(rpath) if hit is None else None,
                        pictures=need_pictures,
                        docs=str(docs),
                        settings=settings,
                        steps=DESCRIBE_STEPS,
                        seed=DESCRIBE_SEED,
                    )
                )
            else:
                tick(target)

    described_count = sum(j.report_cache is not None for j in todo)
    rendered_count = sum(j.pictures is not None for j in todo)
    todo.sort(key=lambda j: (j.pictures is None, -sizes[j.target]))

    def done(result: JobResult) -> None:
        if result.outcome is not None:
            cached[result.target] = result.outcome
        job = next(j for j in todo if j.target == result.target)
        if job.pictures is not None:
            task = task_by_target[result.target]
            write_file(
                cache / "pictures" / f"{task.slug}.json",
                (json.dumps({"inputs": job.pictures.inputs}) + "\n").encode(),
            )
        tick(result.target)

    run_jobs(todo, worker_count(jobs, len(todo)), done)

    described = [
        Described(t, cached[t.target].report, planned.get(t.target), cached[t.target].layout_error)
        for t in plan.tasks
    ]
    companions = {
        c: Described(task_for(c), cached[c].report, None, cached[c].layout_error)
        for c in plan.companions
    }
    reports = {d.task.target: d for d in described} | companions
    comparisons = {}
    for fam in plan.families:
        ok = [m.env_id for m in fam.members if m.error is None]
        if len(ok) == 2:
            a, b = reports[ok[0]], reports[ok[1]]
            comparisons[fam.name] = compare(
                a.report, b.report, kwargs_a=a.report.constructor, kwargs_b=b.report.constructor
            )
    bench = load_benchmarks(
        results, docs if write else None, curves_for={t.target for t in plan.tasks}
    )
    texts = pages(
        described,
        companions,
        plan.families,
        comparisons,
        bench,
        settings=settings,
        pictures=pictures,
        results=results,
        sweeps=sweeps,
    )
    for path, data in static_assets().items():
        binary[path] = data
    for path, data in bench.files:  # the run records, so the records page can link them
        binary[path] = data
    if sweeps is not None and sweeps.is_file():
        binary[sweep_asset(sweeps)] = sweeps.read_bytes()
    assets = [
        *binary,
        *(f for d in described if d.pictures is not None for f in d.pictures.files()),
        *(p for t in bench.tasks.values() for _, p in t.curves),
    ]
    texts[MANIFEST] = manifest(described, texts, sorted(set(assets)))
    return _Generated(texts, binary, described, described_count, rendered_count)


def build_site(
    targets: Sequence[str] | None = None,
    *,
    out: str | os.PathLike[str] = "site",
    results: str | os.PathLike[str] = "results",
    pictures: bool = True,
    families: bool = True,
    v4: bool = False,
    jobs: int | None = None,
    progress: Progress | None = None,
    sweeps: str | os.PathLike[str] | None = SWEEPS,
) -> BuildResult:
    """Write the MkDocs project for ``targets`` under ``out`` (see the module docstring).

    Args:
        targets: env ids or model files; default every buildable v5 id (and v4 with ``v4``).
        out: the project directory.
        results: the run-records directory (a missing one means no runs yet).
        pictures: render pictures, animations and GLB files (False: pages say they were not).
        families: write the v4-vs-v5 family pages (describing the other version too).
        v4: add the v4 ids to the default targets.
        jobs: worker processes for describing and rendering (default: the usable cores).
        progress: called after each target is done.
        sweeps: a sweep file whose ``[[target]]`` tables and sweeps the benchmark page checks
            against the records (skipped if the file does not exist).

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
        families=families,
        v4=v4,
        jobs=jobs,
        progress=progress,
        write=True,
        sweeps=None if sweeps is None else Path(sweeps),
    )
    written = []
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
    targets: Sequence[str] | None = None,
    *,
    out: str | os.PathLike[str] = "site",
    results: str | os.PathLike[str] = "results",
    pictures: bool = True,
    families: bool = True,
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
        families=families,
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
    return CheckResult(root, tuple(stale), tuple(missing), tuple(extra), built_with, versions())
