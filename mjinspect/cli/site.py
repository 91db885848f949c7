"""``mjinspect site``: write the MkDocs documentation site (``build``), serve it (``serve``) and
recompute its documentation audits from the committed reports (``audit``).

Thin wrappers over `mjinspect.site`. A user mistake prints one line to stderr and exits with
code 2; ``build --check`` on pages that are not current lists them and exits with code 1. So does a
module of the ``site`` extra that is not installed (trimesh and Pillow for the pictures, MkDocs to
serve): the line names the extra to install.
"""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from mjinspect.cli.common import fail
from mjinspect.errors import UserError

if TYPE_CHECKING:
    from mjinspect.site import BuildResult, CheckResult

app = typer.Typer(
    help="Write the documentation site — the atlas of MuJoCo tasks: a section per env family, "
    "one page per task, version pages, an overview, benchmarks, the paper's findings judged — "
    "as a MkDocs-material project, and serve it locally.\n\n"
    "Which ids get a page is read from the registry: reward variants (same entry point, version "
    "and kwargs but `reward_type`: `FetchReachDense-v4`) and older versions share the newest "
    "task's page. A family is described where it builds (Gymnasium, Adroit, Maze and dm_control "
    "with the pinned mujoco 4.0.1; Fetch, Shadow Hand, Kitchen and Meta-World in a venv with "
    "mujoco 3.3.0, `constraints-mujoco33.txt`; `scripts/build-site` runs both) and its reports are "
    "committed under `reports/<family>/` as `describe --format json` data, checked against the "
    "schema when written and read; every page is rendered from them, and `build --check` compares "
    "the committed pages with what they render, describing nothing. `mkdocs build --strict -f "
    "site/mkdocs.yml` (or `cd site && zensical build`) writes the static HTML to `site/_build/`; "
    "pictures and 3D models are rebuilt locally, not committed.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _split(values: list[str] | None) -> list[str] | None:
    if not values:
        return None
    out = [v.strip() for item in values for v in item.split(",") if v.strip()]
    return out or None


EnvsOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--envs",
        help="Env ids or MJCF/URDF files to give pages (repeatable, or comma-separated); "
        "default the atlas: every task of every family, described where its family builds "
        "here, else rendered from its committed reports (--out/reports).",
        show_default=False,
    ),
]
SweepsOpt = Annotated[
    Path,
    typer.Option(
        "--sweeps",
        help=escape(
            "Sweep file whose [[target]] tables and sweeps the benchmark page checks against "
            "the records (skipped if it does not exist)."
        ),
    ),
]
OutOpt = Annotated[Path, typer.Option("--out", help="The MkDocs project directory.")]
# The importable modules of the `site` extra (pyproject.toml); those a build with pictures needs.
SITE_EXTRA_MODULES = frozenset({"trimesh", "PIL", "mkdocs", "material", "zensical"})
PICTURE_MODULES = ("trimesh", "PIL")


def _missing_extra(module: str, *, pictures: bool) -> typer.Exit:
    skip = " (or build with --no-pictures)" if pictures else ""
    return fail(
        f'{module} is not installed: the site needs the `site` extra, pip install "mjinspect[site]"'
        + skip
    )


ResultsOpt = Annotated[
    Path, typer.Option("--results", help="Directory of benchmark run records (may not exist).")
]
V4Opt = Annotated[bool, typer.Option("--v4", help="Also give the v4 ids pages.")]
CheckOpt = Annotated[
    bool,
    typer.Option(
        "--check",
        help="Write nothing; exit 1 if the pages, mkdocs.yml or manifest under --out are "
        "not what a build would write now (measured env steps/s aside).",
    ),
]
PicturesOpt = Annotated[
    bool, typer.Option("--pictures/--no-pictures", help="Render pictures, animations, GLB.")
]
VersionsOpt = Annotated[
    bool,
    typer.Option(
        "--versions/--no-versions",
        help="Write the version pages (a task's older version against its newest: v4 vs "
        "v5), describing the older version too.",
    ),
]
JobsOpt = Annotated[
    int | None,
    typer.Option("--jobs", help="Worker processes (default: the usable cores).", min=1),
]
FamilyOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--family",
        help="Describe only these families (families.toml names: gymnasium, fetch, hand, "
        "kitchen, adroit, maze, metaworld, dm_control; repeatable or comma-separated); the "
        "others are rendered from their committed reports.",
        show_default=False,
    ),
]
ReportsOnlyOpt = Annotated[
    bool,
    typer.Option(
        "--reports-only",
        help="Describe and picture the families that build here and write their reports; "
        "render no page (the step a venv with other pins runs: scripts/build-site).",
    ),
]


def _progress_bar(console: Console) -> Progress:
    """The transient bar a build or check shows on a terminal (none elsewhere)."""
    columns = (
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("{task.fields[last]}"),
    )
    return Progress(*columns, console=console, transient=True, disable=not console.is_terminal)


@app.command()
def build(
    envs: EnvsOpt = None,
    v4: V4Opt = False,
    results: ResultsOpt = Path("results"),
    sweeps: SweepsOpt = Path("benchmarks/reference.toml"),
    out: OutOpt = Path("site"),
    check: CheckOpt = False,
    pictures: PicturesOpt = True,
    versions: VersionsOpt = True,
    jobs: JobsOpt = None,
    family: FamilyOpt = None,
    reports_only: ReportsOnlyOpt = False,
) -> None:
    """Write (or --check) the MkDocs project: mkdocs.yml, pages, pictures, 3D views."""
    # mujoco picks its GL backend when first imported: before the site layer imports it
    os.environ.setdefault("MUJOCO_GL", "egl")
    from mjinspect import site

    kwargs = {
        "out": out,
        "results": results,
        "sweeps": sweeps,
        "pictures": pictures,
        "versions": versions,
        "v4": v4,
        "jobs": jobs,
    }
    if pictures:  # before a minute of describing, not at the first picture
        for module in PICTURE_MODULES:
            if not _has_module(module):
                raise _missing_extra(module, pictures=True)
    busy = None if check else site.busy_note()  # before the build's own workers load the cores
    try:
        with warnings.catch_warnings(), _progress_bar(Console(stderr=True, highlight=False)) as bar:
            warnings.simplefilter("ignore")
            task = bar.add_task("checking" if check else "building", total=None, last="")

            def progress(label: str, done: int, total: int) -> None:
                bar.update(task, completed=done, total=total, last=label)

            if check:
                result = site.check_site(_split(envs), progress=progress, **kwargs)
            else:
                built = site.build_site(
                    _split(envs),
                    progress=progress,
                    only=_split(family),
                    reports_only=reports_only,
                    **kwargs,
                )
    except UserError as exc:
        raise fail(str(exc)) from None
    except ModuleNotFoundError as exc:
        top = (exc.name or "").partition(".")[0]
        if top not in SITE_EXTRA_MODULES:
            raise
        raise _missing_extra(top, pictures=pictures) from None
    if check:
        _say_checked(result, out)
        return
    _say_built(built, out, reports_only=reports_only, busy=busy)


def _say_checked(result: CheckResult, out: Path) -> None:
    """What a check found; exits with 1 when the pages are not current."""
    if result.ok:
        print(f"{out}: up to date")
        return
    for label, files in (
        ("differs", result.stale),
        ("missing", result.missing),
        ("not generated", result.extra),
    ):
        for name in files:
            print(f"{label}: {out / name}", file=sys.stderr)
    if result.version_changes:
        changes = ", ".join(
            f"{lib} {then} (installed {now})" for lib, (then, now) in result.version_changes.items()
        )
        print(
            f"note: {out} was built with {changes}; install those versions "
            "(`pip install -e . -c constraints.txt`) or rebuild with the installed ones",
            file=sys.stderr,
        )
    print(
        f"error: {out} is not current; rerun `mjinspect site build` with the same options",
        file=sys.stderr,
    )
    raise typer.Exit(1)


def _say_built(built: BuildResult, out: Path, *, reports_only: bool, busy: str | None) -> None:
    """What a build did, and the note of a busy machine."""
    if reports_only:
        print(
            f"{out}/reports: {built.described} reports described, {built.rendered} picture sets "
            f"rendered, in {built.seconds:.1f} s. Next: `mjinspect site build --out {out}`."
        )
        return
    print(
        f"{out}: {len(built.tasks)} task pages; {built.described} reports described, "
        f"{built.rendered} picture sets rendered, {len(built.written)} files written, "
        f"{len(built.removed)} removed, in {built.seconds:.1f} s. "
        f"Next: `mjinspect site serve --out {out}` or `mkdocs build --strict -f {out}/mkdocs.yml`."
    )
    if busy:
        print(f"note: {busy}", file=sys.stderr)


@app.command()
def serve(
    out: OutOpt = Path("site"),
    addr: Annotated[
        str, typer.Option("--addr", help="Address to serve on (host:port).")
    ] = "127.0.0.1:8000",
) -> None:
    """Serve the built project locally with `mkdocs serve` (rebuilds pages on change)."""
    config = out / "mkdocs.yml"
    if not config.is_file():
        raise fail(f"no {config}: run `mjinspect site build --out {out}` first")
    if not _has_module("mkdocs"):
        raise _missing_extra("mkdocs", pictures=False)
    command = [sys.executable, "-m", "mkdocs", "serve", "-f", str(config), "-a", addr]
    print(f"serving {out} on http://{addr}/ (Ctrl-C to stop)", file=sys.stderr)
    sys.stderr.flush()
    # Replace this process, so that Ctrl-C and signals reach mkdocs itself.
    os.execv(sys.executable, command)


def _has_module(name: str) -> bool:
    import importlib.util

    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):  # a broken install, or None in sys.modules
        return False


if __name__ == "__main__":
    app()


@app.command("audit")
def audit(out: OutOpt = Path("site")) -> None:
    """Recompute the documentation audits of the committed reports (reports/*/<slug>.audit.json) from each report and its env class's docstring; describes nothing."""  # noqa: E501
    from mjinspect.audit.stored import refresh_audits

    try:
        result = refresh_audits(out)
    except UserError as exc:
        raise fail(str(exc)) from None
    print(
        f"{len(result.written)} audits written, {result.unchanged} unchanged, "
        f"{len(result.reused)} not computed here (a stored audit is kept)",
        file=sys.stderr,
    )
    for task, why in result.reused.items():
        print(f"  {task}: {why}", file=sys.stderr)
