"""The inspecting commands: ``list``, ``describe``, ``obs``, ``diff`` and ``schema``.

Each is a thin wrapper: it parses its options, calls the library and hands the result to
`mjinspect.cli.common.emit_as`. `mjinspect.cli` registers them on the ``mjinspect`` app.
"""

from __future__ import annotations

import contextlib
import json
import sys
from collections.abc import Callable, Iterator
from enum import StrEnum
from typing import Annotated

import typer

from mjinspect.cli.common import (
    Format,
    FormatOpt,
    ImportOpt,
    KwOpt,
    OutputOpt,
    TargetArg,
    check_output,
    emit,
    emit_as,
    prepare,
    user_errors,
)
from mjinspect.errors import UserError


def list_envs(
    pattern: Annotated[
        str | None,
        typer.Argument(
            help="Only ids matching this shell pattern, e.g. 'Fetch*' or 'dm_control/*'."
        ),
    ] = None,
    fmt: FormatOpt = Format.rich,
    imports: ImportOpt = None,
    auto_import: Annotated[
        bool,
        typer.Option(
            "--auto-import/--no-auto-import",
            help="Also import gymnasium_robotics, shimmy and metaworld where installed.",
        ),
    ] = True,
    cache: Annotated[
        bool,
        typer.Option(
            "--cache/--no-cache",
            help="Reuse rows cached for these package versions (~/.cache/mjinspect/catalog).",
        ),
    ] = True,
) -> None:
    """Every registered MuJoCo env id: sizes, dt, time limit, what `describe` needs; ids that do not build, and why.

    Gymnasium-Robotics', shimmy's dm_control and Meta-World's ids are listed too where those packages are installed (they are imported for it; one row per Meta-World MT1 task). A row gives the observation and action sizes (a `Dict` observation's keys together), bodies, joints, actuators, dt, time limit and the `--import`/`--kw` that `describe` needs for the id. An id that does not build is listed with the reason in one line: v2/v3 ids and Gymnasium-Robotics' v1/v0 ids need mujoco-py, Pusher-v4 needs mujoco < 3, a family measured not to build on the installed MuJoCo says on which it does, an id needs a kwarg or is a vector env only. With a `pattern` (`'Fetch*'`, `'dm_control/*'`) only the ids it matches are listed, and built.

    Every id is built once to read its sizes, so the rows are cached: one file per package that registers ids, under `catalog/` in mjinspect's cache directory (`$MJINSPECT_CACHE_DIR`, else `$XDG_CACHE_HOME/mjinspect`, by default `~/.cache/mjinspect`), keyed by the versions of that package and of every installed distribution it requires, of MuJoCo, Gymnasium and NumPy, of Python and `MUJOCO_GL`, and by the source of the mjinspect modules that decide a row; any change builds that package's rows again. Ids whose code is in no installed distribution (your module on `PYTHONPATH`) are built every time; `--no-cache` builds everything and writes nothing.
    """  # noqa: E501
    with user_errors():
        from mjinspect.catalog import env_catalog
        from mjinspect.render.markdown import render
        from mjinspect.render.terminal import catalog_table

        prepare(None, imports)
        with build_progress() as on_build:
            rows = env_catalog(pattern, auto_import=auto_import, use_cache=cache, on_build=on_build)
        emit_as(
            fmt,
            rows,
            markdown=lambda: render("list.md.j2", rows=rows),
            rich=lambda console: console.print(catalog_table(rows)),
        )


@contextlib.contextmanager
def build_progress() -> Iterator[Callable[[int, int, str], None] | None]:
    """A progress bar on stderr for the ids `list` builds (a first run builds hundreds), when
    stderr is a terminal; nothing otherwise."""
    if not sys.stderr.isatty():
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as progress:
        task = progress.add_task("importing packages, reading the cache", total=None)

        def on_build(done: int, total: int, env_id: str) -> None:
            text = f"building {env_id} (once: rows are cached)"
            progress.update(task, completed=done, total=total, description=text)

        yield on_build


def describe(
    target: TargetArg,
    kw: KwOpt = None,
    imports: ImportOpt = None,
    fmt: FormatOpt = Format.rich,
    output: OutputOpt = None,
    steps: Annotated[
        int, typer.Option(min=1, help="Seeded random-policy steps for statistics and checks.")
    ] = 1_000,
    seed: Annotated[int, typer.Option(help="Seed of the random-policy rollouts.")] = 0,
    model_only: Annotated[
        bool, typer.Option("--model-only", help="Only the model section (no rollouts).")
    ] = False,
    source: Annotated[
        bool, typer.Option("--source", help="Rich view: also print the env's obs/reward code.")
    ] = False,
    compile_timeout: Annotated[
        float, typer.Option(min=0.1, help="Seconds a model file may take to compile.")
    ] = 30.0,
    cache: Annotated[
        bool,
        typer.Option(
            "--cache/--no-cache",
            help="Reuse a report cached for this model, env, settings and code "
            "(mjinspect's cache directory, $MJINSPECT_CACHE_DIR); --no-cache describes afresh "
            "and keeps nothing.",
        ),
    ] = True,
) -> None:
    """Describe a task: body tree, joints, actuators, tendons, sensors, options and, for an env, the verified observation layout, action layout, reward terms and rollout statistics.

    The target is a registered Gymnasium env id whose env holds MuJoCo physics (Gymnasium's v4 and v5, another package's registered by `--import`, your own) or an MJCF/URDF file (its `<include>`, `<default>` classes and mesh assets resolve relative to the file). `--kw` values are Python literals (`--kw healthy_z_range=(0.3,1.0)`); a bare word is a string. A model file compiles in a forked child first, so a document whose `<replicate>` counts multiply into millions of bodies is stopped after `--compile-timeout` seconds instead of hanging, and a crash inside MuJoCo's compiler cannot take mjinspect down. `--format json` is the report as data (its schema: `mjinspect schema describe`).
    """  # noqa: E501
    with user_errors():
        from mjinspect.api import describe as run_describe
        from mjinspect.introspect.describe import Section
        from mjinspect.render.markdown import describe_markdown
        from mjinspect.render.terminal import render

        check_output(output)
        kwargs = prepare(kw, imports, target)
        report = run_describe(
            target,
            kwargs=kwargs,
            steps=steps,
            seed=seed,
            sections=(Section.MODEL,) if model_only else None,
            cache=cache,
            compile_timeout=compile_timeout,
        )
        emit_as(
            fmt,
            report,
            markdown=lambda: describe_markdown(report),
            rich=lambda console: render(report, console, source=source),
            output=output,
        )


class ObsFormat(StrEnum):
    """The output formats of ``obs``: the inspecting ones, CSV and bare column names."""

    rich = "rich"
    markdown = "markdown"
    json = "json"
    csv = "csv"
    names = "names"


def obs(
    target: TargetArg,
    index: Annotated[
        list[int] | None, typer.Argument(help="Observation indices to explain; none: all.")
    ] = None,
    kw: KwOpt = None,
    imports: ImportOpt = None,
    fmt: Annotated[
        ObsFormat,
        typer.Option(
            "--format",
            "-f",
            help="rich table, markdown (one line per index), json (rows with names), csv "
            "(one record per column) or names (one column name per line).",
        ),
    ] = ObsFormat.rich,
    output: OutputOpt = None,
    steps: Annotated[
        int,
        typer.Option(min=1, help="Random steps for the idle-index check (dead needs no rollout)."),
    ] = 1_000,
    seed: Annotated[int, typer.Option(help="Seed of that rollout.")] = 0,
    no_cache: Annotated[
        bool, typer.Option("--no-cache", help="Derive the layout afresh; keep nothing.")
    ] = False,
) -> None:
    """Explain observation indices in one line each, e.g. obs[27] = clip(cfrc_ext[1].torque_x, -1, 1) — body torso, N·m; or print the named columns as CSV, JSON or names (the names mjinspect.layout(env).names gives).

    Without indices, the whole layout with each index's column name (`--format names`: one name per line; `csv`: one record per column; `json`: every row with its name and flat index). The layout is cached like `mjinspect.layout`'s, in mjinspect's cache directory.
    """  # noqa: E501
    with user_errors():
        from mjinspect.api import layout
        from mjinspect.introspect.report import to_jsonable
        from mjinspect.introspect.targets import load
        from mjinspect.render.explain import explain
        from mjinspect.render.terminal import obs_table

        check_output(output)
        loaded = load(target, prepare(kw, imports, target))
        if loaded.env is None:
            raise UserError(
                f"'{target}' is a model file: it has no observation; give a registered env id"
            )
        try:
            lay = layout(loaded.env, steps=steps, seed=seed, cache=not no_cache)
            rows = lay.rows  # runs the idle-index rollout (on a copy of the env)
        finally:
            loaded.close()
        chosen = list(range(lay.size))
        if index:
            bad = [i for i in index if not 0 <= i < lay.size]
            if bad:
                raise UserError(
                    f"observation index {bad[0]} is out of range: '{target}' has indices "
                    f"0..{lay.size - 1}"
                )
            chosen = list(index)
        if fmt is ObsFormat.csv:
            emit(lay.take(chosen).to_csv() if index else lay.to_csv(), output)
            return
        if fmt is ObsFormat.names:
            emit("".join(lay.names[i] + "\n" for i in chosen), output)
            return
        if fmt is ObsFormat.json:
            records = [
                {"flat_index": i, "name": lay.names[i], **to_jsonable(rows[i])} for i in chosen
            ]
            emit(json.dumps(records, indent=2, ensure_ascii=False) + "\n", output)
            return
        picked = [rows[i] for i in chosen]
        names = [lay.names[i] for i in chosen]
        title = f"{target}: observation layout ({lay.size})"
        emit_as(
            # the one-line explanations are what a list of indices asks for, in any text format
            Format.markdown if index or fmt is ObsFormat.markdown else Format.rich,
            picked,
            markdown=lambda: "".join(explain(r) + "\n" for r in picked),
            rich=lambda console: console.print(obs_table(picked, title=title, names=names)),
            output=output,
        )


def diff(
    target_a: Annotated[str, typer.Argument(help="The first target (env id or model file).")],
    target_b: Annotated[str, typer.Argument(help="The second target.")],
    kw_a: Annotated[
        list[str] | None, typer.Option("--kw-a", help="A kwarg of the first target; repeatable.")
    ] = None,
    kw_b: Annotated[
        list[str] | None, typer.Option("--kw-b", help="A kwarg of the second target; repeatable.")
    ] = None,
    imports: ImportOpt = None,
    fmt: FormatOpt = Format.rich,
    output: OutputOpt = None,
    exit_code: Annotated[
        bool, typer.Option("--exit-code", help="Exit with 1 when the targets differ.")
    ] = False,
) -> None:
    """Compare two targets by meaning: observation indices added, removed or moved, action order, actuators, reward terms and weights, constructor defaults, termination settings and model parameters. Identical targets give an empty diff.

    The two targets are two ids, one id under two kwarg sets (`--kw-a`, `--kw-b`), or an env and a model file. An observation entry is added, removed, moved (old index → new index) or changed (transform, clip bounds, unit); actuators are compared by gear and ctrlrange.
    """  # noqa: E501
    with user_errors():
        from rich.console import Group

        from mjinspect.diff import diff as run_diff
        from mjinspect.introspect.kwargs import parse_kwargs
        from mjinspect.render.diff import diff_markdown, diff_renderables, diff_report

        check_output(output)
        prepare(None, imports, target_a, target_b)
        compared = run_diff(
            target_a, target_b, kwargs_a=parse_kwargs(kw_a or []), kwargs_b=parse_kwargs(kw_b or [])
        )
        report = diff_report(compared)
        emit_as(
            fmt,
            report,
            markdown=lambda: diff_markdown(report),
            rich=lambda console: console.print(Group(*diff_renderables(report))),
            output=output,
        )
    if exit_code and not report.identical:
        raise typer.Exit(1)


def schema(
    name: Annotated[str, typer.Argument(help="describe, diff, run or audit.")] = "describe",
) -> None:
    """Print the JSON Schema of `describe --format json` (or of `diff`, a bench run, `audit`).

    Draft 2020-12 schemas of `describe --format json`, `diff --format json`, a bench run record and `audit --format json`, shipped as `mjinspect/schema/*.schema.json` and generated from the report and record dataclasses.
    """  # noqa: E501
    from mjinspect.schema import SCHEMAS, schema_text

    with user_errors():
        if name not in SCHEMAS:
            raise UserError(f"no schema '{name}'; choose one of: {', '.join(SCHEMAS)}")
        sys.stdout.write(schema_text(name))
