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

**Incremental builds.** Reports and pictures are cached (`mjinspect.site.cache` says under which
keys). Learning curves are named after a hash of their run records. Text files are rewritten only
when their content changes.

**What ``check_site`` compares** (``mjinspect site build --check``, for a ``site/`` committed to
the repository): the text it would write — mkdocs.yml, .gitignore, manifest.json and every page —
against the files on disk, byte for byte except *measured* values (env steps per second, which
depend on the machine and its load): spans of class ``mji-measured`` and the ``env steps per
second N`` phrase of the rollout-statistics partial are masked on both sides. Pictures are not
compared as pixels (llvmpipe's output may differ across machines in the last bits); the manifest
holds each picture set's inputs hash, so a change in what a picture would show changes the text.

**Modules.** `tasks` (what has a page), `cache` (keys and cached files), `jobs` (describing and
rendering in worker processes), `pictures`, `benchmarks` (the run records' tables and the
reference benchmark's facts), `paper`, `faq`, `pages` (every text file, through jinja2) and
`build` (``build_site``, ``check_site``).
"""

from mjinspect.site.benchmarks import CommandRow, RecordEntry, command_rows, load_benchmarks
from mjinspect.site.build import (
    DESCRIBE_SEED,
    DESCRIBE_STEPS,
    SWEEPS,
    BuildResult,
    CheckResult,
    Progress,
    build_site,
    busy_note,
    check_site,
    mask_measured,
)
from mjinspect.site.jobs import RenderError
from mjinspect.site.tasks import Described, Task, default_targets, family_of, task_for

__all__ = [
    "DESCRIBE_SEED",
    "DESCRIBE_STEPS",
    "SWEEPS",
    "BuildResult",
    "CheckResult",
    "CommandRow",
    "Described",
    "Progress",
    "RecordEntry",
    "RenderError",
    "Task",
    "build_site",
    "busy_note",
    "check_site",
    "command_rows",
    "default_targets",
    "family_of",
    "load_benchmarks",
    "mask_measured",
    "task_for",
]
