"""The documentation site: a MkDocs-material project from the describe layer and the run records.

``build_site`` writes, under ``out`` (default ``site/``)::

    mkdocs.yml            material theme, navigation, search; site_dir _build
    manifest.json         the generated files, and a hash of what every picture is made from
    .gitignore            _build/, .cache/ and docs/assets/ (pictures, the 3D viewer): rebuilt
    docs/index.md         one row per task
    docs/tasks/*.md       one page per task (all buildable v5 ids by default)
    docs/families/*.md    v4 vs v5 of each task family
    docs/benchmarks.md, paper.md, faq.md, about.md
    docs/assets/          pictures, GLB files, learning curves, the bundled 3D viewer, CSS
    .cache/               described reports (pickles), keyed by a hash of their inputs

Every page comes from a jinja2 template under ``templates/site/`` (which includes the describe
partials of ``templates/partials/``); names read from models pass the ``md`` filter.

**Incremental builds.** A task's report is cached under a key hashing the versions of mjinspect,
mujoco, gymnasium and numpy, the source of mjinspect's introspection modules, the target and its
kwargs, the describe settings, and the compiled model (``mj_saveModel`` bytes). Its pictures are
kept while their *inputs hash* (the same model hash and versions, the source of
``render/images.py`` and ``render/glb.py``, and the picture settings) is unchanged and every file
exists. Learning curves are named after a hash of their run records. Text files are rewritten only
when their content changes.

**What ``check_site`` compares** (``mjinspect site build --check``, for a ``site/`` committed to
the repository): the text it would write — mkdocs.yml, .gitignore, manifest.json and every page —
against the files on disk, byte for byte except *measured* values (env steps per second, which
depend on the machine and its load): spans of class ``mji-measured`` and the ``env steps per
second N`` phrase of the rollout-statistics partial are masked on both sides. Pictures are not
compared as pixels (llvmpipe's output may differ across machines in the last bits); the manifest
holds each picture set's inputs hash, so a change in what a picture would show changes the text.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import hashlib
import json
import multiprocessing
import os
import pickle
import re
import time
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import jinja2

from mjinspect.errors import UserError
from mjinspect.render import fmt
from mjinspect.report import EnvReport

DOCS = "docs"
BUILD_DIR = "_build"
CACHE_DIR = ".cache"
TEMPLATES = "site"
MANIFEST = "manifest.json"
SITE_NAME = "mjinspect: MuJoCo tasks, exactly"
DESCRIBE_STEPS = 5_000
# the reference sweep file (its [[target]] tables and sweeps), relative to the working directory
SWEEPS = "benchmarks/reference.toml"
DESCRIBE_SEED = 0

# The modules whose code decides what a report contains: those `describe` imports (its cache key
# hashes their source; tests/test_site.py checks this list against a real describe's imports).
_INTROSPECTION_MODULES = (
    "__init__.py",
    "action.py",
    "describe.py",
    "errors.py",
    "model.py",
    "naming.py",
    "observation/__init__.py",
    "observation/fields.py",
    "observation/probe.py",
    "observation/verify.py",
    "report.py",
    "reward.py",
    "stats.py",
    "targets.py",
)
_PICTURE_MODULES = ("render/images.py", "render/glb.py")
_MEASURED = (
    re.compile(r'<span class="mji-measured"[^>]*>[^<]*</span>'),
    re.compile(r"env steps per second [-+0-9.einf]+"),
)


# --------------------------------------------------------------------------- data for the pages


@dataclass(frozen=True)
class Task:
    """One page of the site: a target and where its page lives."""

    target: str  # env id or model file path, as given
    slug: str  # file-name stem of its page and asset folder
    title: str  # navigation title (safe characters only)
    kind: str  # env or file


@dataclass(frozen=True)
class StillFile:
    key: str  # free, camera-0 …
    title: str  # free camera, or the camera's label
    index: int | None  # camera id, None for the free camera
    path: str  # relative to docs/


@dataclass(frozen=True)
class AnimationFile:
    path: str
    frames: int
    stride: int  # control steps between frames
    substeps: int  # mj_step calls per control step (frame_skip; 1 for a model file)
    frame_seconds: float
    seconds: float
    width: int
    height: int
    policy: str


@dataclass(frozen=True)
class GlbFile:
    path: str
    exported: int
    skipped: dict[str, int]


@dataclass(frozen=True)
class PictureSet:
    """The pictures of one task and the hash of everything they are made from."""

    inputs: str
    seed: int
    still_width: int
    still_height: int
    stills: tuple[StillFile, ...]
    thumb: str
    animation: AnimationFile
    glb: GlbFile

    def files(self) -> tuple[str, ...]:
        return (*(s.path for s in self.stills), self.thumb, self.animation.path, self.glb.path)


@dataclass(frozen=True)
class Described:
    """A described target: its report and pictures (task pages only)."""

    task: Task
    report: EnvReport
    pictures: PictureSet | None = None
    # why the observation section is missing: the derived layout failed its verification
    layout_error: str | None = None


@dataclass(frozen=True)
class FamilyMember:
    env_id: str
    slug: str | None  # its task page, if the site has one
    error: str | None  # why it cannot be built here


@dataclass(frozen=True)
class Family:
    """A task family (``Ant``) and its v4/v5 members."""

    name: str
    slug: str
    members: tuple[FamilyMember, ...]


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


# --------------------------------------------------------------------------- targets


def default_targets(*, v4: bool = False) -> list[str]:
    """Every buildable v5 MuJoCo env id, in registry order (and the v4 ids with ``v4``)."""
    from mjinspect.targets import buildable_env_ids

    versions = ("-v5", "-v4") if v4 else ("-v5",)
    ids = buildable_env_ids()
    return [i for v in versions for i in ids if i.endswith(v)]


_SAFE = re.compile(r"[^A-Za-z0-9_.-]+")


def _digest(data: bytes | str) -> str:
    raw = data.encode() if isinstance(data, str) else data
    return hashlib.sha256(raw).hexdigest()


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, default=repr, separators=(",", ":"))


def task_for(target: str) -> Task:
    """The page name of a target: the env id itself, or ``file-<stem>-<hash>`` for a file."""
    from mjinspect.targets import looks_like_path

    if looks_like_path(target):
        stem = _SAFE.sub("_", Path(target).stem) or "model"
        slug = f"file-{stem}-{_digest(target)[:8]}"
        return Task(target, slug, f"{stem} (file)", "file")
    slug = _SAFE.sub("_", target)
    return Task(target, slug, slug, "env")


def family_of(env_id: str) -> tuple[str, int] | None:
    """``("Ant", 5)`` for ``Ant-v5``; None when the id has no ``-vN`` suffix."""
    name, sep, version = env_id.rpartition("-v")
    if not sep or not version.isdigit() or not name:
        return None
    return name, int(version)


# --------------------------------------------------------------------------- hashing


def _source_digest(files: Iterable[Path]) -> str:
    h = hashlib.sha256()
    root = _package_dir()
    for path in sorted(files):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _package_dir() -> Path:
    return Path(__file__).resolve().parent


def introspection_digest() -> str:
    """Hash of the source of the modules that decide what a report contains."""
    root = _package_dir()
    return _source_digest(root / name for name in _INTROSPECTION_MODULES)


def pictures_digest() -> str:
    """Hash of the source of the picture and GLB writers."""
    root = _package_dir()
    return _source_digest(root / name for name in _PICTURE_MODULES)


def model_digest(model: Any) -> str:
    """Hash of the compiled model (``mj_saveModel`` bytes)."""
    import mujoco
    import numpy as np

    buf = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buf)
    return _digest(buf.tobytes())


# --------------------------------------------------------------------------- describing


@dataclass(frozen=True)
class _Job:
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
class _Outcome:
    """A described report (what the report cache holds)."""

    report: EnvReport
    layout_error: str | None


@dataclass(frozen=True)
class _JobResult:
    target: str
    outcome: _Outcome | None
    seconds: float


class RenderError(UserError):
    """Pictures could not be rendered (no working OpenGL backend, most often)."""


def _describe(loaded: Any, *, steps: int, seed: int) -> _Outcome:
    """Every section; without the observation layout (and saying why) when it fails to verify."""
    from mjinspect.describe import SECTIONS, describe_loaded
    from mjinspect.errors import LayoutError

    try:
        return _Outcome(describe_loaded(loaded, steps=steps, seed=seed), None)
    except LayoutError as exc:
        sections = tuple(s for s in SECTIONS if s != "observation")
        report = describe_loaded(loaded, steps=steps, seed=seed, sections=sections)
        return _Outcome(report, str(exc))


def _reset(loaded: Any, seed: int) -> None:
    """The seeded reset state (env) or the model's default state (file), forward-computed."""
    import mujoco

    if loaded.env is not None:
        loaded.env.reset(seed=seed)
    else:
        mujoco.mj_resetData(loaded.model, loaded.data)
    mujoco.mj_forward(loaded.model, loaded.data)


def _run_job(job: _Job) -> _JobResult:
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
                outcome = _describe(loaded, steps=job.steps, seed=job.seed)
                _write_pickle(Path(job.report_cache), outcome)
            if job.pictures is not None:
                try:
                    _render_pictures(loaded, job.pictures, Path(job.docs), job.settings)
                except Exception as exc:  # noqa: BLE001 - GL and codec failures, in one line
                    raise RenderError(
                        f"cannot render the pictures of '{job.target}' "
                        f"(MUJOCO_GL={os.environ.get('MUJOCO_GL', 'unset')}): "
                        f"{type(exc).__name__}: {exc}; build with --no-pictures to skip them"
                    ) from None
        finally:
            loaded.close()
    return _JobResult(job.target, outcome, time.perf_counter() - start)


def _write(path: Path, data: bytes) -> None:
    """Write atomically, readable by all (a web server may run as another user)."""
    from mjinspect.atomic import atomic_write_bytes

    atomic_write_bytes(path, data)
    os.chmod(path, 0o644)


def _write_pickle(path: Path, value: Any) -> None:
    _write(path, pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))


def _read_pickle(path: Path) -> Any | None:
    try:
        return pickle.loads(path.read_bytes())
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError, TypeError):
        return None


# --------------------------------------------------------------------------- pictures


def _plan_pictures(loaded: Any, task: Task, settings: Any, inputs: str) -> tuple[PictureSet, bytes]:
    """The picture set of a task (names, sizes, timing) and its GLB bytes, without rendering."""
    from mjinspect.naming import Labels
    from mjinspect.render.glb import export_glb
    from mjinspect.render.images import frame_stride

    base = f"assets/tasks/{task.slug}"
    labels = Labels(loaded.model)
    stills = [StillFile("free", "free camera", None, f"{base}/free.png")]
    stills += [
        StillFile(f"camera-{i}", labels.camera(i)[0], i, f"{base}/camera-{i}.png")
        for i in range(loaded.model.ncam)
    ]
    if loaded.env is not None:
        dt, substeps = float(loaded.env.unwrapped.dt), int(loaded.env.unwrapped.frame_skip)
        policy = f"uniform random actions (seed {settings.seed}); an episode that ends is reset"
    else:
        timestep = float(loaded.model.opt.timestep)
        substeps = max(1, round(0.01 / timestep))  # about 10 ms of simulated time per step
        dt = substeps * timestep
        policy = (
            f"uniform random controls within ctrlrange (seed {settings.seed})"
            if loaded.model.nu
            else "passive dynamics (no actuators)"
        )
    stride = frame_stride(dt, settings.fps)
    animation = AnimationFile(
        path=f"{base}/rollout.webp",
        frames=settings.frames,
        stride=stride,
        substeps=substeps,
        frame_seconds=stride * dt,
        seconds=(settings.frames - 1) * stride * dt,
        width=settings.anim_width,
        height=settings.anim_height,
        policy=policy,
    )
    _reset(loaded, settings.seed)
    glb = export_glb(loaded.model, loaded.data)
    pictures = PictureSet(
        inputs=inputs,
        seed=settings.seed,
        still_width=settings.still_width,
        still_height=settings.still_height,
        stills=tuple(stills),
        thumb=f"{base}/thumb.png",
        animation=animation,
        glb=GlbFile(f"{base}/model.glb", glb.exported, dict(sorted(glb.skipped.items()))),
    )
    return pictures, glb.data


def _render_pictures(loaded: Any, pictures: PictureSet, docs: Path, settings: Any) -> None:
    """Render the stills, thumbnail and animation of ``pictures`` into ``docs``."""
    import numpy as np

    from mjinspect.render import images

    _reset(loaded, settings.seed)
    stills = images.render_stills(loaded.model, loaded.data, settings)
    for still, planned in zip(stills, pictures.stills, strict=True):
        _write(docs / planned.path, images.png_bytes(still.pixels))
    _write(docs / pictures.thumb, images.png_bytes(stills[0].pixels, width=settings.thumb_width))
    _reset(loaded, settings.seed)
    rng = np.random.default_rng(settings.seed)
    anim = pictures.animation
    if loaded.env is not None:
        step = images.env_stepper(loaded.env, rng)
    else:
        step = images.model_stepper(loaded.model, loaded.data, rng, substeps=anim.substeps)
    clip = images.render_animation(
        loaded.model,
        loaded.data,
        step,
        dt=anim.frame_seconds / anim.stride,
        settings=settings,
    )
    _write(
        docs / anim.path,
        images.webp_bytes(clip.frames, frame_ms=clip.frame_ms, quality=settings.quality),
    )


def _pictures_current(docs: Path, record: Path, pictures: PictureSet) -> bool:
    try:
        kept = json.loads(record.read_text())
    except (OSError, json.JSONDecodeError):
        return False
    return kept.get("inputs") == pictures.inputs and all(
        (docs / f).is_file() for f in pictures.files()
    )


# --------------------------------------------------------------------------- benchmarks


@dataclass(frozen=True)
class BenchRow:
    """One configuration (over seeds) of one task and algorithm, from recorded runs."""

    group: Any  # mjinspect.bench.GroupSummary
    first_return: Any  # Stat of the first training episode's return
    tenth_return: Any  # Stat of the 10th training episode's return (None if fewer)
    versions: tuple[str, ...]  # distinct "mujoco X, gymnasium Y, mjinspect Z" of its records
    budget: str


@dataclass(frozen=True)
class BenchTask:
    """The recorded runs of one env id: table rows and a learning-curve picture per algorithm."""

    env_id: str
    rows: tuple[BenchRow, ...]
    curves: tuple[tuple[str, str], ...]  # (algo, path relative to docs/)


@dataclass(frozen=True)
class RecordEntry:
    """One run record, for the page that lists them all."""

    record: dict[str, Any]
    link: str  # its JSON under docs/, relative to docs/
    setting: str  # preset and overrides
    final_train: float | None
    final_eval: float | None


@dataclass(frozen=True)
class Benchmarks:
    records: int
    tasks: dict[str, BenchTask]  # env id → runs (kwargs-free runs and runs with kwargs alike)
    algos: tuple[str, ...]
    problem: str | None  # why no records could be read, if so
    listing: tuple[RecordEntry, ...] = ()  # every record (ours), by env, algo, setting, seed
    external: tuple[RecordEntry, ...] = ()  # other libraries' runs (schema external-run)
    files: tuple[tuple[str, bytes], ...] = ()  # (path under docs/, JSON bytes) to publish


def _budget_text(budget: Mapping[str, Any]) -> str:
    parts = [f"{v} {k}" for k, v in budget.items() if v is not None]
    return ", ".join(parts) or "-"


def _versions_text(record: Mapping[str, Any]) -> str:
    v = record.get("versions", {})
    return ", ".join(f"{k} {v[k]}" for k in ("mujoco", "gymnasium", "mjinspect") if k in v)


def _episode_stat(records: Sequence[Mapping[str, Any]], index: int) -> Any:
    from mjinspect.bench import Stat

    if any(len(r["episodes"]["returns"]) <= index for r in records):
        return None
    return Stat.of([r["episodes"]["returns"][index] for r in records])


def load_benchmarks(
    results: Path, docs: Path | None, *, curves_for: Collection[str] = ()
) -> Benchmarks:
    """Summaries of the run records under ``results`` and their learning-curve pictures.

    Args:
        results: the results directory (a missing one means no runs).
        docs: where to write learning curves (``assets/bench/``); None writes nothing.
        curves_for: the env ids that get learning curves (those with task pages).
    """
    try:
        from mjinspect import bench, reference
    except ImportError as exc:  # the bench layer needs the agents; say so on the pages
        return Benchmarks(0, {}, (), f"the benchmark layer cannot be imported here ({exc})")
    if not Path(results).is_dir():
        return Benchmarks(0, {}, (), None)
    try:
        found = bench.load_record_files(results)
        found_external = bench.load_record_files(results, schema=reference.EXTERNAL_SCHEMA)
    except UserError as exc:
        return Benchmarks(0, {}, (), str(exc))
    records = [r for _, r in found]
    files = []
    listing, external = [], []
    for path, rec in found + found_external:
        link = "assets/records/" + path.relative_to(results).as_posix()
        files.append((link, path.read_bytes()))
        ours = rec.get("schema") == bench.RECORD_SCHEMA
        entry = RecordEntry(
            record=rec,
            link=link,
            setting=" ".join(
                [str(rec.get("preset", "-"))]
                + [f"{k}={v}" for k, v in rec.get("overrides", {}).items()]
            ),
            final_train=bench.final_train_return(rec) if ours else None,
            final_eval=bench.final_eval_return(rec),
        )
        (listing if ours else external).append(entry)
    listing.sort(key=lambda e: (e.record["env_id"], e.record["algo"], e.setting,
                                _canonical(e.record["budget"]), e.record["seed"]))  # fmt: skip
    groups = bench.summarize(records)
    tasks: dict[str, list[BenchRow]] = {}
    by_algo: dict[tuple[str, str], list[Any]] = {}
    for g in groups:
        recs = g.records
        tasks.setdefault(g.env_id, []).append(
            BenchRow(
                group=g,
                first_return=_episode_stat(recs, 0),
                tenth_return=_episode_stat(recs, 9),
                versions=tuple(dict.fromkeys(_versions_text(r) for r in recs)),
                budget=_budget_text(g.budget),
            )
        )
        by_algo.setdefault((g.env_id, g.algo), []).append(g)
    curves: dict[str, list[tuple[str, str]]] = {}
    for (env_id, algo), algo_groups in by_algo.items():
        if env_id not in curves_for:
            continue
        key = _digest(_canonical([r for g in algo_groups for r in g.records]))[:12]
        path = f"assets/bench/{_SAFE.sub('_', env_id)}-{_SAFE.sub('_', algo)}-{key}.png"
        if docs is not None and not (docs / path).is_file():
            _learning_curves(algo_groups, f"{env_id} {algo}", docs / path)
        curves.setdefault(env_id, []).append((algo, path))
    algos = tuple(dict.fromkeys(g.algo for g in groups))
    return Benchmarks(
        records=len(records),
        tasks={
            env_id: BenchTask(env_id, tuple(rows), tuple(curves.get(env_id, ())))
            for env_id, rows in tasks.items()
        },
        algos=algos,
        problem=None,
        listing=tuple(listing),
        external=tuple(external),
        files=tuple(files),
    )


def _learning_curves(groups: Sequence[Any], title: str, path: Path) -> None:
    """The bench layer's learning-curve plot (mean ± std over seeds) of ``groups``."""
    from mjinspect import bench

    # bench draws the curves of its own report; the site reuses that one plot function.
    bench._plot(groups, title, path)  # noqa: SLF001


# --------------------------------------------------------------------------- reference benchmark


@dataclass(frozen=True)
class VsRandom:
    """A tabular configuration's returns against a uniform random policy's on the same task."""

    env_id: str
    row: BenchRow
    random: Any  # TermStats over the random policy's completed episodes, or None
    random_episodes: int
    random_steps: int

    @property
    def beats(self) -> bool | None:
        """Whether the greedy policy's final evaluation return beats the random mean."""
        ev = self.row.group.final_eval
        if ev is None or self.random is None:
            return None
        return ev.mean > self.random.mean


@dataclass(frozen=True)
class OursVsPublished:
    """Our DDPG configurations on a task, measured as the published source measures."""

    row: BenchRow
    value: float  # max average evaluation return over the group's seeds
    at: int  # at this env step
    # The runs' learning_starts when `at` comes before it: the best point is then the score of an
    # actor no gradient step has touched yet (its initial weights), not of anything learned.
    untrained_before: int | None = None


@dataclass(frozen=True)
class PublishedTask:
    env_id: str
    published: tuple[Any, ...]  # mjinspect.reference.Published
    ours: tuple[OursVsPublished, ...]


@dataclass(frozen=True)
class SidePoint:
    env_steps: int
    ours: Any  # reference.AtSteps or None
    theirs: Any  # reference.AtSteps


@dataclass(frozen=True)
class SideBySide:
    """Another library trained with one of our presets' settings, against our runs of it."""

    env_id: str
    library: str
    algo: str
    preset: str
    settings: dict[str, Any]
    versions: str
    commands: tuple[str, ...]
    theirs: int  # runs
    ours: int
    points: tuple[SidePoint, ...]
    # runs trained at the same time, one core each: reference.SidePair at `pairs_at` env steps
    pairs: tuple[Any, ...] = ()
    pairs_at: int | None = None


@dataclass(frozen=True)
class CommandRow:
    """A command that recorded runs, and which sweeps of the sweep file plan the same runs."""

    command: str
    runs: int
    sweeps: tuple[tuple[str, int], ...]  # (sweep name, how many of these runs it plans)


def _sweeps_planning(keys: Sequence[str], progress: Sequence[Any]) -> tuple[tuple[str, int], ...]:
    """(sweep name, how many of ``keys`` its plan has), for each sweep planning any of them."""
    return tuple((p.name, n) for p in progress if (n := sum(k in p.done_keys for k in keys)))


def command_rows(listing: Sequence[RecordEntry], progress: Sequence[Any]) -> tuple[CommandRow, ...]:
    """Each recording command, by name, with the sweeps (``reference.SweepProgress``) that plan
    its runs: a run recorded by a one-off command or a config file outside the repository is
    rerun by the sweep whose plan has its key."""
    by_command: dict[str, list[str]] = {}
    for e in listing:
        by_command.setdefault(str(e.record.get("command", "-")), []).append(e.record["key"])
    rows = []
    for command, keys in sorted(by_command.items()):
        rows.append(CommandRow(command, len(keys), _sweeps_planning(keys, progress)))
    return tuple(rows)


@dataclass(frozen=True)
class ReferenceFacts:
    sweep_file: str | None
    sweep_link: str | None  # its copy under docs/
    problem: str | None  # why the sweep file could not be read
    progress: tuple[Any, ...]  # reference.SweepProgress
    judged: tuple[Any, ...]  # reference.Judged
    vs_random: dict[str, tuple[VsRandom, ...]]
    published: dict[str, PublishedTask]
    side: dict[str, tuple[SideBySide, ...]]
    commands: tuple[CommandRow, ...] = ()

    def sweeps_of(self, records: Sequence[Mapping[str, Any]]) -> tuple[tuple[str, int, int], ...]:
        """(sweep name, how many of ``records`` it plans, how many runs of their setting it has
        still to do), for each sweep planning any of them."""
        by_name = {p.name: p for p in self.progress}
        return tuple(
            (name, n, by_name[name].left_like(records))
            for name, n in _sweeps_planning([r["key"] for r in records], self.progress)
        )


def sweep_asset(sweeps: Path) -> str:
    """Where the site publishes its copy of the sweep file, relative to docs/."""
    return f"assets/sweeps/{_SAFE.sub('_', sweeps.name)}"


_SIDE_EVERY = 20_000  # side-by-side tables show every 20k steps (and the last shared point)


def _side_by_side(bench: Benchmarks) -> dict[str, tuple[SideBySide, ...]]:
    from mjinspect import reference

    ours_all = [e.record for e in bench.listing]
    groups: dict[tuple[str, str, str, str], list[dict[str, Any]]] = {}
    for e in bench.external:
        r = e.record
        key = (r["env_id"], str(r.get("library")), r["algo"], str(r.get("preset")))
        groups.setdefault(key, []).append(r)
    out: dict[str, list[SideBySide]] = {}
    for (env_id, library, algo, preset), theirs in sorted(groups.items()):
        ours = reference.matching(ours_all, env_id=env_id, algo=algo, preset=preset)
        shared = sorted(set().union(*(reference.eval_means(r) for r in theirs)))
        last = shared[-1] if shared else None
        points = []
        for steps in shared:
            if steps % _SIDE_EVERY and steps != last:
                continue
            t = reference.at_steps(theirs, steps)
            if t is not None:
                points.append(SidePoint(steps, reference.at_steps(ours, steps), t))
        pairs = tuple(reference.side_by_side_pairs(theirs, ours, last)) if last is not None else ()
        v = theirs[0].get("versions", {})
        out.setdefault(env_id, []).append(
            SideBySide(
                env_id=env_id,
                library=library,
                algo=algo,
                preset=preset,
                settings=dict(theirs[0].get("settings", {})),
                versions=", ".join(f"{k} {x}" for k, x in v.items()),
                commands=tuple(dict.fromkeys(str(r.get("command", "-")) for r in theirs)),
                theirs=len(theirs),
                ours=len(ours),
                points=tuple(points),
                pairs=pairs,
                pairs_at=last,
            )
        )
    return {k: tuple(v) for k, v in out.items()}


def _reference_facts(
    bench: Benchmarks, described: Sequence[Described], sweeps: Path | None, results: Path
) -> ReferenceFacts:
    """Targets, sweep progress, random baselines, published numbers and other libraries."""
    from mjinspect import reference
    from mjinspect.stats import random_policy_return

    judged: list[Any] = []
    progress: list[Any] = []
    problem = None
    if sweeps is not None and sweeps.is_file():
        try:
            records = [e.record for e in bench.listing]
            external = [e.record for e in bench.external]
            judged = [reference.judge(t, records, external) for t in reference.load_targets(sweeps)]
            progress = reference.sweep_progress(sweeps, results)
        except UserError as exc:
            problem = str(exc)
    by_target = {d.task.target: d for d in described}
    vs_random: dict[str, tuple[VsRandom, ...]] = {}
    for env_id, bt in bench.tasks.items():
        d = by_target.get(env_id)
        stats = None if d is None else d.report.stats
        rows = []
        for row in bt.rows:
            if row.group.algo == "ddpg" or row.group.env_kwargs:
                continue
            rows.append(
                VsRandom(
                    env_id=env_id,
                    row=row,
                    random=None if stats is None else random_policy_return(stats),
                    random_episodes=0 if stats is None else len(stats.episode_returns),
                    random_steps=0 if stats is None else stats.steps,
                )
            )
        if rows:
            vs_random[env_id] = tuple(rows)
    pub = reference.published()
    published: dict[str, PublishedTask] = {}
    env_ids = sorted(set(bench.tasks) | {d.task.target for d in described if d.task.kind == "env"})
    for env_id in env_ids:
        theirs = tuple(p for p in pub if p.family == reference.family(env_id))
        if not theirs:
            continue
        ours = []
        for row in bench.tasks[env_id].rows if env_id in bench.tasks else ():
            if row.group.algo not in {p.algo for p in theirs} or row.group.env_kwargs:
                continue
            best = reference.max_average_eval(row.group.records)
            if best is not None:
                starts = {r.get("config", {}).get("learning_starts") for r in row.group.records}
                first = min((x for x in starts if isinstance(x, int)), default=None)
                untrained = first if first is not None and best[1] < first else None
                ours.append(OursVsPublished(row, best[0], best[1], untrained))
        published[env_id] = PublishedTask(env_id, theirs, tuple(ours))
    return ReferenceFacts(
        sweep_file=None if sweeps is None or not sweeps.is_file() else sweeps.as_posix(),
        sweep_link=None if sweeps is None else sweep_asset(sweeps),
        problem=problem,
        progress=tuple(progress),
        judged=tuple(judged),
        vs_random=vs_random,
        published=published,
        side=_side_by_side(bench),
        commands=command_rows(bench.listing, progress),
    )


# --------------------------------------------------------------------------- the paper


@dataclass(frozen=True)
class PaperDDPG:
    """One DDPG architecture as the paper reports it (HalfCheetah, 10 episodes of 1000 steps)."""

    hidden: tuple[int, ...]
    preset: str  # mjinspect's preset for it
    first: str  # the paper's number, verbatim
    after_ten: str
    quote: str


PAPER_TITLE = (
    "Exploring reinforcement learning techniques for discrete and continuous control tasks in the "
    "MuJoCo environment"
)
PAPER_DDPG = (
    PaperDDPG(
        hidden=(32, 16),
        preset="paper",
        first="-1200",
        after_ten="-300",
        quote="For the former architecture [32, 16] we observe the average rewards begin with "
        "-1200 and after 10 episodes amounted to -300.",
    ),
    PaperDDPG(
        hidden=(32, 64, 32, 16),
        preset="paper_deep",
        first="-0.621",
        after_ten="-0.401",
        quote="The latter architecture [32, 64, 32, 16] comparatively performed much better with "
        "an initial average reward of -0.621 and converged to -0.401 at the end of 10 episodes.",
    ),
)
PAPER_TABULAR_QUOTES = (
    "The plot shows that Q-learning has extremely stochastic behavior, whereas SARSA exhibits "
    "more stable behavior over time.",
    "The plot shows that with a learning rate of 0.5, both Q-learning and SARSA acquire "
    "sub-optimal rewards, while for a learning rate of 1 they perform poorly.",
    "Q-learning performance improves as the learning rate rises until the learning rate reaches "
    "one. However, SARSA's performance is rather stable across all learning rates.",
    "Over a large number of episodes, Q-learning outscored SARSA, but DDPG outperformed both in a "
    "small number of episodes.",
)
PAPER_ALPHAS = (0.01, 0.05, 0.1, 0.5, 1.0)


@dataclass(frozen=True)
class AlphaRow:
    alpha: float
    qlearning: tuple[BenchRow, ...]
    sarsa: tuple[BenchRow, ...]


@dataclass(frozen=True)
class DDPGRow:
    paper: PaperDDPG
    ours: tuple[BenchRow, ...]


def _paper_rows(bench: Benchmarks) -> tuple[tuple[AlphaRow, ...], tuple[DDPGRow, ...]]:
    """Our recorded HalfCheetah runs that match the paper's experiments."""
    cheetah = [
        row
        for env_id, t in sorted(bench.tasks.items())
        if (family_of(env_id) or ("",))[0] == "HalfCheetah"
        for row in t.rows
        if not row.group.env_kwargs
    ]
    alphas = sorted(
        {float(r.group.records[0]["config"]["alpha"]) for r in cheetah if "alpha" in _cfg(r)}
        | set(PAPER_ALPHAS)
    )
    tabular = tuple(
        AlphaRow(
            alpha=a,
            qlearning=tuple(
                r for r in cheetah if r.group.algo == "qlearning" and _cfg(r).get("alpha") == a
            ),
            sarsa=tuple(
                r for r in cheetah if r.group.algo == "sarsa" and _cfg(r).get("alpha") == a
            ),
        )
        for a in alphas
    )
    ddpg = tuple(
        DDPGRow(
            paper=p,
            ours=tuple(
                r
                for r in cheetah
                if r.group.algo == "ddpg" and tuple(_cfg(r).get("hidden") or ()) == p.hidden
            ),
        )
        for p in PAPER_DDPG
    )
    return tabular, ddpg


def _cfg(row: BenchRow) -> dict[str, Any]:
    return row.group.records[0]["config"]


# --------------------------------------------------------------------------- FAQ data


@dataclass(frozen=True)
class DeadRow:
    task: Task
    size: int
    dead: int
    fields: tuple[tuple[str, int], ...]  # (field, dead indices of that field)


@dataclass(frozen=True)
class GearRow:
    task: Task
    low: float
    high: float
    units: tuple[str, ...]


@dataclass(frozen=True)
class Faq:
    dead: tuple[DeadRow, ...]
    order: tuple[tuple[Task, str], ...]  # tasks whose action order differs, with the note
    # a task, the components of one body's cfrc_ext rows, their transform and clip bounds
    cfrc: tuple[Task, tuple[str, ...], str, tuple[float, float] | None] | None
    gear: tuple[GearRow, ...]
    joint: tuple[Task, Any] | None  # a task and one of its hinge/slide joints
    sizes: tuple[tuple[str, str, int | None, str, int | None], ...]  # family, v4 id, n, v5 id, n


def _faq(described: Sequence[Described], comparisons: Mapping[str, Any]) -> Faq:
    dead, order, gear = [], [], []
    cfrc = joint = None
    for d in described:
        r = d.report
        if r.observation is not None:
            by_field: dict[str, int] = {}
            for row in r.observation.rows:
                if row.dead:
                    by_field[row.field or "unattributed"] = (
                        by_field.get(row.field or "unattributed", 0) + 1
                    )
            dead.append(
                DeadRow(d.task, r.observation.size, r.observation.dead, tuple(by_field.items()))
            )
            rows = [row for row in r.observation.rows if row.field == "cfrc_ext"]
            if cfrc is None and rows:
                first = [row for row in rows if row.entity == rows[0].entity]
                components = tuple(row.component or "-" for row in first)
                cfrc = (d.task, components, first[0].transform, first[0].clip)
        if r.model.action_order_differs:
            order.append((d.task, r.model.action_order_note or ""))
        if r.action is not None and r.action.rows:
            gears = [a.gear for a in r.action.rows]
            units = tuple(dict.fromkeys(a.force_unit for a in r.action.rows))
            gear.append(GearRow(d.task, min(gears), max(gears), units))
        if joint is None:
            hinge = [j for j in r.model.joints if j.type in ("hinge", "slide") and j.named]
            if hinge:
                joint = (d.task, hinge[len(hinge) // 2])
    sizes = tuple(
        (name, c.a_id, c.obs_size_a, c.b_id, c.obs_size_b) for name, c in comparisons.items()
    )
    return Faq(tuple(dead), tuple(order), cfrc, tuple(gear), joint, sizes)


# --------------------------------------------------------------------------- rendering


def _yaml(value: Any) -> str:
    """A YAML scalar for ``value`` (JSON strings are YAML)."""
    return json.dumps(value, ensure_ascii=False)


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


def _measured(value: Any, digits: int = 3) -> str:
    """A machine-dependent measurement, marked so that ``--check`` masks it."""
    text = fmt.num(value, digits)
    return f'<span class="mji-measured" title="measured while building">{text}</span>'


def _stat(value: Any, digits: int = 1) -> str:
    from mjinspect.bench import format_stat

    return format_stat(value, digits)


@dataclasses.dataclass
class _Templates:
    env: jinja2.Environment

    def render(self, name: str, **context: Any) -> str:
        return self.env.get_template(f"{TEMPLATES}/{name}").render(**context)


def _templates() -> _Templates:
    """The describe layer's jinja2 environment, overlaid with the site's filters."""
    from mjinspect.render.markdown import environment

    env = environment().overlay()
    env.filters.update(yaml=_yaml, measured=_measured, stat=_stat, count=fmt.count)
    return _Templates(env)


def _pages(
    described: Sequence[Described],
    companions: Mapping[str, Described],
    families: Sequence[Family],
    comparisons: Mapping[str, Any],
    bench: Benchmarks,
    *,
    settings: Any,
    pictures: bool,
    results: Path,
    sweeps: Path | None = None,
) -> dict[str, str]:
    """Every text file of the project, by path relative to ``out``."""
    from mjinspect.describe import versions
    from mjinspect.diff import diff_reports

    t = _templates()
    by_family = {m.env_id: f for f in families for m in f.members}
    families_by_slug = {f.slug: f for f in families}
    tabular, ddpg = _paper_rows(bench)
    common = {
        "site": {
            "name": SITE_NAME,
            "description": "Every MuJoCo task described from the live model and env: body tree, "
            "joints, actuators, observation/action/reward layouts (verified), pictures, 3D views, "
            "benchmarks.",
            "site_dir": BUILD_DIR,
        },
        "versions": versions(),
        "tasks": [d.task for d in described],
        "families": families,
        "bench": bench,
        "ref": _reference_facts(bench, described, sweeps, results),
    }
    out: dict[str, str] = {}
    out["mkdocs.yml"] = t.render("mkdocs.yml.j2", **common)
    out[".gitignore"] = t.render("gitignore.j2")
    out[f"{DOCS}/index.md"] = t.render("index.md.j2", described=described, **common)
    for d in described:
        fam = by_family.get(d.task.target)
        out[f"{DOCS}/tasks/{d.task.slug}.md"] = t.render(
            "task.md.j2",
            r=d.report,
            pictures=d.pictures,
            layout_error=d.layout_error,
            family=fam,
            bench_task=bench.tasks.get(d.task.target),
            **common,
        )
    if families:
        out[f"{DOCS}/families/index.md"] = t.render(
            "families.md.j2", comparisons=comparisons, **common
        )
    everything = {d.task.target: d for d in described} | dict(companions)
    for slug, fam in families_by_slug.items():
        c = comparisons.get(fam.name)
        d = None
        if c is not None:  # what `mjinspect diff` says beyond the layout, terms and kwargs
            d = diff_reports(everything[c.a_id].report, everything[c.b_id].report)
        out[f"{DOCS}/families/{slug}.md"] = t.render(
            "family.md.j2",
            family=fam,
            c=c,
            d=d,
            reports={k: everything[k].report for k in everything},
            **common,
        )
    out[f"{DOCS}/benchmarks.md"] = t.render(
        "benchmarks.md.j2", results=str(results), described=described, **common
    )
    out[f"{DOCS}/records.md"] = t.render("records.md.j2", results=str(results), **common)
    cheetah = next((d for d in described if d.task.target == "HalfCheetah-v5"), None)
    out[f"{DOCS}/paper.md"] = t.render(
        "paper.md.j2",
        cheetah=None if cheetah is None else {"report": cheetah.report, "slug": cheetah.task.slug},
        tabular=tabular,
        ddpg=ddpg,
        quotes=PAPER_TABULAR_QUOTES,
        title=PAPER_TITLE,
        **common,
    )
    out[f"{DOCS}/faq.md"] = t.render("faq.md.j2", faq=_faq(described, comparisons), **common)
    out[f"{DOCS}/about.md"] = t.render(
        "about.md.j2",
        settings=settings,
        pictures=pictures,
        described=described,
        results=str(results),
        **common,
    )
    return out


def _manifest(
    described: Sequence[Described], pages: Mapping[str, str], assets: Sequence[str]
) -> str:
    from mjinspect.describe import versions

    data = {
        "generator": "mjinspect site build",
        # A new MuJoCo changes every random-policy statistic, so the pages name what made them.
        "versions": versions(),
        "tasks": {
            d.task.slug: {
                "target": d.task.target,
                "pictures": None
                if d.pictures is None
                else {"inputs": d.pictures.inputs, "files": list(d.pictures.files())},
            }
            for d in described
        },
        "files": sorted([*pages, MANIFEST]),
        "assets": sorted(assets),
    }
    return json.dumps(data, indent=1, sort_keys=False) + "\n"


def _static_assets() -> dict[str, bytes]:
    """The bundled viewer, its licence and the CSS, by path relative to docs/."""
    root = resources.files("mjinspect") / "site_assets"
    return {
        f"assets/mjinspect/{item.name}": item.read_bytes()
        for item in sorted(root.iterdir(), key=lambda p: p.name)
        if item.is_file() and not item.name.startswith(".")
    }


# --------------------------------------------------------------------------- the build


@dataclass
class _Plan:
    tasks: list[Task]
    companions: list[str]
    families: list[Family]
    errors: dict[str, str] = field(default_factory=dict)  # companion id → why it cannot build


def _plan(targets: Sequence[str], *, families: bool) -> _Plan:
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
            plan.families.append(Family(name, _SAFE.sub("_", name), tuple(members)))
    return plan


def _report_key(target: str, model_hash: str, code: str, steps: int, seed: int) -> str:
    from mjinspect.describe import SECTIONS, versions

    return _digest(
        _canonical(
            {
                "versions": versions(),
                "code": code,
                "target": target,
                "kwargs": {},
                "model": model_hash,
                "steps": steps,
                "seed": seed,
                "sections": list(SECTIONS),
            }
        )
    )


def _pictures_key(target: str, model_hash: str, code: str, settings: Any) -> str:
    from mjinspect.describe import versions

    return _digest(
        _canonical(
            {
                "versions": versions(),
                "code": code,
                "target": target,
                "kwargs": {},
                "model": model_hash,
                "settings": dataclasses.asdict(settings),
            }
        )
    )


def _worker_count(jobs: int | None, work: int) -> int:
    if work <= 1:
        return 1
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, min(work, jobs if jobs is not None else (cores or 1)))


def _run_jobs(jobs: Sequence[_Job], workers: int, done: Callable[[_JobResult], None]) -> None:
    if workers <= 1:
        for job in jobs:
            done(_run_job(job))
        return
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = [pool.submit(_run_job, job) for job in jobs]
        for fut in concurrent.futures.as_completed(futures):
            done(fut.result())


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
) -> tuple[dict[str, str], dict[str, bytes], list[Described], int, int]:
    """Describe, picture and render everything; returns texts, binary files and counts."""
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
    cached: dict[str, _Outcome] = {}
    planned: dict[str, PictureSet] = {}
    todo: list[_Job] = []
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
                rkey = _report_key(target, mhash, code, DESCRIBE_STEPS, DESCRIBE_SEED)
                rpath = cache / "reports" / f"{rkey}.pickle"
                hit = _read_pickle(rpath) if rpath.is_file() else None
                if not isinstance(hit, _Outcome):
                    hit = None
                if hit is not None:
                    cached[target] = hit
                task = task_by_target.get(target)
                need_pictures: PictureSet | None = None
                if task is not None and pictures:
                    pkey = _pictures_key(target, mhash, picture_code, settings)
                    pset, glb_bytes = _plan_pictures(loaded, task, settings, pkey)
                    planned[target] = pset
                    binary[pset.glb.path] = glb_bytes
                    record = cache / "pictures" / f"{task.slug}.json"
                    if write and not _pictures_current(docs, record, pset):
                        need_pictures = pset
            finally:
                loaded.close()
            if hit is None or need_pictures is not None:
                todo.append(
                    _Job(
                        target=target,
                        slug=task.slug if task is not None else _SAFE.sub("_", target),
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

    def done(result: _JobResult) -> None:
        if result.outcome is not None:
            cached[result.target] = result.outcome
        job = next(j for j in todo if j.target == result.target)
        if job.pictures is not None:
            task = task_by_target[result.target]
            _write(
                cache / "pictures" / f"{task.slug}.json",
                (json.dumps({"inputs": job.pictures.inputs}) + "\n").encode(),
            )
        tick(result.target)

    _run_jobs(todo, _worker_count(jobs, len(todo)), done)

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
    texts = _pages(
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
    for path, data in _static_assets().items():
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
    texts[MANIFEST] = _manifest(described, texts, sorted(set(assets)))
    return texts, binary, described, described_count, rendered_count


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
    texts, binary, described, n_described, n_rendered = _generate(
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
    files = {p: s.encode("utf-8") for p, s in texts.items()}
    files.update({f"{DOCS}/{p}": b for p, b in binary.items()})
    old = _previous_files(root)
    for rel, data in files.items():
        path = root / rel
        with contextlib.suppress(OSError):
            if path.read_bytes() == data:
                continue
        _write(path, data)
        written.append(rel)
    keep = set(files) | {f"{DOCS}/{f}" for f in json.loads(texts[MANIFEST])["assets"]}
    removed = []
    for rel in sorted(old - keep):
        with contextlib.suppress(FileNotFoundError):
            (root / rel).unlink()
            removed.append(rel)
    return BuildResult(
        out=root,
        tasks=tuple(d.task.target for d in described),
        written=tuple(written),
        removed=tuple(removed),
        described=n_described,
        rendered=n_rendered,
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
    texts, _, _, _, _ = _generate(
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
    )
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
    from mjinspect.describe import versions

    try:
        built_with = json.loads((root / MANIFEST).read_text(encoding="utf-8")).get("versions")
    except (OSError, ValueError, AttributeError):
        built_with = None
    return CheckResult(root, tuple(stale), tuple(missing), tuple(extra), built_with, versions())
