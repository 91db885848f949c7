"""The documentation site: a MkDocs-material project from the describe layer and the run records —
the atlas of MuJoCo tasks, one section per env family.

``build_site`` writes, under ``out`` (default ``site/``)::

    mkdocs.yml            material theme, navigation (a section per family), search; site_dir _build
    manifest.json         the generated files, and the versions the pages were rendered with
    .gitignore            _build/, .cache/ and docs/assets/ (pictures, the 3D viewer): rebuilt
    reports/<family>/     the committed reports the pages are rendered from (`mjinspect.site.store`)
    docs/index.md         the families and every task
    docs/families/<family>/index.md   a family's tasks side by side, and every id it registers
    docs/tasks/*.md       one page per task (`mjinspect.site.atlas` says which ids get one)
    docs/versions/*.md    an older version against the newest of a task (v4 vs v5)
    docs/benchmarks.md, paper.md, faq.md, about.md
    docs/cli.md           every command's help (`mjinspect.site.cli_reference`)
    docs/assets/          pictures, GLB files, learning curves, the bundled 3D viewer, CSS

Every page comes from a jinja2 template under ``templates/site/`` (which includes the describe
partials of ``templates/partials/``); names read from models pass the ``md`` filter.

**Reports made where they can be made.** With no targets, a build plans every family of
``families.toml``: a family that builds on this install (its package installed, the MuJoCo one
it was measured to build on, and its committed reports not made on a newer MuJoCo) is described
here and its reports are written under ``reports/``; every other family is rendered from the
reports committed there by an install with its pins (``scripts/build-site`` runs both venvs).
Every page is rendered from a report read back from its JSON, so a page made from a fresh report
and one made from a committed report are the same text.

**Incremental builds.** A stored report is kept while its key (the versions of this install and
of the family's package, mjinspect's introspection source, the id's registration, the steps and
seed: `mjinspect.site.cache`) is unchanged; pictures while their inputs hash is, and every file
exists. Learning curves are named after a hash of their run records. Text files are rewritten
only when their content changes.

**What ``check_site`` compares** (``mjinspect site build --check``, for a ``site/`` committed to
the repository): the text it would write from the committed reports — mkdocs.yml, .gitignore,
manifest.json and every page — against the files on disk, byte for byte except *measured* values
(env steps per second, which depend on the machine and its load): spans of class
``mji-measured`` and the ``env steps per second N`` phrase of the rollout-statistics partial are
masked on both sides. It describes nothing (``tests/test_site_reports.py`` describes tasks again
and compares them with the committed reports). Pictures are not compared as pixels; the stored
meta holds each picture set's inputs hash, so a change in what a picture would show changes the
text.

**Modules.** `atlas` (which ids get a page), `store` (the committed reports), `tasks` (page
names, version pairs), `plan` (what a build covers), `cache` (keys), `jobs` (describing and
rendering in worker processes), `pictures`, `benchmarks` (the run records' tables and the
reference benchmark's facts), `paper`, `faq`, `cli_reference` (the command-line page), `pages`
(every text file, through jinja2), `generate` (the build's steps, from the plan to the manifest)
and `build` (``build_site``, ``check_site``).
"""

from mjinspect.site.benchmarks import CommandRow, RecordEntry, command_rows, load_benchmarks
from mjinspect.site.build import (
    SWEEPS,
    BuildResult,
    CheckResult,
    build_site,
    busy_note,
    check_site,
    mask_measured,
)
from mjinspect.site.described import Described
from mjinspect.site.jobs import RenderError
from mjinspect.site.plan import DESCRIBE_SEED, DESCRIBE_STEPS, Progress
from mjinspect.site.tasks import Task, default_targets, task_for, task_version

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
    "task_version",
    "load_benchmarks",
    "mask_measured",
    "task_for",
]
