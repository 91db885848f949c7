"""Building the site (``build_site``) and checking a committed one (``check_site``).

A build plans the pages (tasks, v4-vs-v5 version pages: `mjinspect.site.plan`), finds each report
and picture set in the cache (`mjinspect.site.cache`) or has a worker make it
(`mjinspect.site.jobs`), loads the run records (`mjinspect.site.benchmarks`), renders every text
file (`mjinspect.site.pages`) — the steps of `mjinspect.site.generate` — and writes what changed.
A check makes the same text in memory and compares it with the files on disk.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from mjinspect.introspect.versions import versions as installed_versions
from mjinspect.render import fmt
from mjinspect.site.cache import write_file
from mjinspect.site.generate import generate
from mjinspect.site.pages import DOCS, MANIFEST
from mjinspect.site.plan import BuildOptions, Progress, TargetSpec

# the reference sweep file (its [[target]] tables and sweeps), relative to the working directory
SWEEPS = "benchmarks/reference.toml"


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


def build_site(
    targets: Sequence[TargetSpec] | None = None,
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
    made = generate(
        BuildOptions(
            out=root,
            results=Path(results),
            write=True,
            targets=tuple(targets or ()),
            pictures=pictures,
            versions=versions,
            v4=v4,
            jobs=jobs,
            progress=progress,
            sweeps=None if sweeps is None else Path(sweeps),
            only=only,
            reports_only=reports_only,
            steps=steps,
        )
    )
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
    written, removed = _write(root, made.texts, made.binary)
    return BuildResult(
        out=root,
        tasks=tuple(d.task.target for d in made.described),
        written=written,
        removed=removed,
        described=made.described_count,
        rendered=made.rendered_count,
        seconds=time.perf_counter() - start,
    )


def _write(
    root: Path, texts: Mapping[str, str], binary: Mapping[str, bytes]
) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Write the files whose content changed, remove those an earlier build made that this one
    does not (its manifest's); the paths written and removed, relative to ``root``."""
    files = {p: s.encode("utf-8") for p, s in texts.items()}
    files.update({f"{DOCS}/{p}": b for p, b in binary.items()})
    old = _previous_files(root)
    written = []
    for rel, data in files.items():
        path = root / rel
        with contextlib.suppress(OSError):
            if path.read_bytes() == data:
                continue
        write_file(path, data)
        written.append(rel)
    keep = set(files) | {f"{DOCS}/{f}" for f in json.loads(texts[MANIFEST])["assets"]}
    removed = []
    for rel in sorted(old - keep):
        with contextlib.suppress(FileNotFoundError):
            (root / rel).unlink()
            removed.append(rel)
    return tuple(written), tuple(removed)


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
    targets: Sequence[TargetSpec] | None = None,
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
    options = BuildOptions(
        out=root,
        results=Path(results),
        write=False,
        targets=tuple(targets or ()),
        pictures=pictures,
        versions=versions,
        v4=v4,
        jobs=jobs,
        progress=progress,
        sweeps=None if sweeps is None else Path(sweeps),
    )
    texts = generate(options).texts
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
