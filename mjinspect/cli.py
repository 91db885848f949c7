"""The ``mjinspect`` command line: thin typer wrappers over the library.

Every user mistake ends in one line on stderr and exit code 2 (``UserError``); a layout that fails
its own verification ends in one line and exit code 1.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import sys
import warnings
from collections.abc import Callable, Iterator
from enum import StrEnum
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
from rich.console import Console

from mjinspect import __version__
from mjinspect.errors import LayoutError, UserError

app = typer.Typer(
    name="mjinspect",
    help="Describe MuJoCo tasks exactly, from the live model and env: body tree, joints, "
    "actuators, observation/action/reward layouts (verified), rollout statistics.",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode="rich",
    pretty_exceptions_enable=False,
)

T = TypeVar("T")


class Format(StrEnum):
    rich = "rich"
    markdown = "markdown"
    json = "json"


def _fail(message: str, code: int = 2) -> typer.Exit:
    print(f"error: {message}", file=sys.stderr)
    return typer.Exit(code)


@contextlib.contextmanager
def user_errors() -> Iterator[None]:
    """Turn library errors into one line and an exit code."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    except UserError as exc:
        raise _fail(str(exc), 2) from None
    except LayoutError as exc:
        raise _fail(f"observation layout failed verification: {exc}", 1) from None


def _check_output(path: Path | None) -> None:
    if path is None:
        return
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise UserError(f"--output '{path}' is a directory; give a file path")
    if not parent.is_dir():
        raise UserError(f"--output '{path}': directory '{parent}' does not exist; create it first")
    if not os.access(parent, os.W_OK):
        raise UserError(f"--output '{path}': directory '{parent}' is not writable; choose another")


def _emit(text: str, output: Path | None) -> None:
    if output is None:
        sys.stdout.write(text)
    else:
        from mjinspect.atomic import atomic_write_text

        atomic_write_text(output, text)


def _console() -> Console:
    """A console for stdout: the terminal's width, or 160 columns when piped to a file."""
    return Console(highlight=False, width=None if sys.stdout.isatty() else 160)


def _rich_text(draw: Callable[[Console], None], output: Path | None) -> None:
    if output is None:
        draw(_console())
        return
    console = Console(file=io.StringIO(), record=True, width=160, highlight=False)
    draw(console)
    _emit(console.export_text(), output)


KwOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--kw", help="Env constructor kwarg as name=value (a Python literal); repeatable."
    ),
]
ImportOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--import",
        help="Import this module first (one that registers your own MujocoEnv); repeatable.",
    ),
]
FormatOpt = Annotated[Format, typer.Option("--format", "-f", help="rich, markdown or json.")]
OutputOpt = Annotated[
    Path | None, typer.Option("--output", "-o", help="Write to this file (atomically).")
]
TargetArg = Annotated[
    str, typer.Argument(help="A registered Gymnasium MuJoCo env id (Ant-v5) or an MJCF/URDF file.")
]


def _prepare(kw: list[str] | None, imports: list[str] | None) -> dict[str, Any]:
    from mjinspect.targets import import_modules, parse_kwargs

    import_modules(imports or [])
    return parse_kwargs(kw or [])


def version_callback(value: bool) -> None:
    if value:
        print(f"mjinspect {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=version_callback, is_eager=True, help="Show version."),
    ] = False,
) -> None:
    """Describe MuJoCo tasks exactly, from the live model and env."""


@app.command("list")
def list_envs(
    fmt: FormatOpt = Format.rich,
    imports: ImportOpt = None,
) -> None:
    """Every registered MuJoCo env id: sizes, dt, time limit; ids that do not build, and why."""
    with user_errors():
        from mjinspect.catalog import env_catalog
        from mjinspect.report import to_jsonable

        _prepare(None, imports)
        rows = env_catalog()
        if fmt is Format.json:
            _emit(json.dumps(to_jsonable(rows), indent=2, ensure_ascii=False) + "\n", None)
            return
        if fmt is Format.markdown:
            from mjinspect.render.markdown import render

            _emit(render("list.md.j2", rows=rows), None)
            return
        from mjinspect.render.terminal import catalog_table

        _console().print(catalog_table(rows))


@app.command()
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
) -> None:
    """Describe a task: body tree, joints, actuators, tendons, sensors, options and, for an env, the verified observation layout, action layout, reward terms and rollout statistics."""  # noqa: E501
    with user_errors():
        from mjinspect.describe import SECTIONS
        from mjinspect.describe import describe as run_describe

        _check_output(output)
        kwargs = _prepare(kw, imports)
        report = run_describe(
            target,
            kwargs,
            steps=steps,
            seed=seed,
            sections=("model",) if model_only else SECTIONS,
            compile_timeout=compile_timeout,
        )
        if fmt is Format.json:
            from mjinspect.render.jsonout import describe_json

            _emit(describe_json(report), output)
        elif fmt is Format.markdown:
            from mjinspect.render.markdown import describe_markdown

            _emit(describe_markdown(report), output)
        else:
            from mjinspect.render.terminal import render

            _rich_text(lambda console: render(report, console, source=source), output)


@app.command()
def obs(
    target: TargetArg,
    index: Annotated[
        list[int] | None, typer.Argument(help="Observation indices to explain; none: all.")
    ] = None,
    kw: KwOpt = None,
    imports: ImportOpt = None,
    fmt: FormatOpt = Format.rich,
    steps: Annotated[
        int, typer.Option(min=1, help="Random steps for the dead-index check.")
    ] = 1_000,
    seed: Annotated[int, typer.Option(help="Seed of that rollout.")] = 0,
) -> None:
    """Explain observation indices in one line each, e.g. obs[27] = clip(cfrc_ext[1].torque_x, -1, 1) — body torso, N·m."""  # noqa: E501
    with user_errors():
        from mjinspect.observation import observation_report
        from mjinspect.render.explain import explain
        from mjinspect.report import to_jsonable
        from mjinspect.stats import rollout_stats
        from mjinspect.targets import load

        kwargs = _prepare(kw, imports)
        loaded = load(target, kwargs)
        if loaded.env is None:
            raise UserError(
                f"'{target}' is a model file: it has no observation; give a registered env id"
            )
        try:
            stats = rollout_stats(loaded.env, steps=steps, seed=seed)
            report = observation_report(loaded.env, stats=stats, seed=seed)
        finally:
            loaded.close()
        rows = list(report.rows)
        if index:
            bad = [i for i in index if not 0 <= i < report.size]
            if bad:
                raise UserError(
                    f"observation index {bad[0]} is out of range: '{target}' has indices "
                    f"0..{report.size - 1}"
                )
            rows = [report.rows[i] for i in index]
        if fmt is Format.json:
            _emit(json.dumps(to_jsonable(rows), indent=2, ensure_ascii=False) + "\n", None)
        elif fmt is Format.markdown or index:
            _emit("".join(explain(r) + "\n" for r in rows), None)
        else:
            from mjinspect.render.terminal import obs_table

            _console().print(obs_table(rows, title=f"{target}: observation layout ({report.size})"))


@app.command()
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
    """Compare two targets by meaning: observation indices added, removed or moved, action order, actuators, reward terms and weights, constructor defaults, termination settings and model parameters. Identical targets give an empty diff."""  # noqa: E501
    with user_errors():
        from mjinspect.diff import diff as run_diff
        from mjinspect.targets import parse_kwargs

        _check_output(output)
        _prepare(None, imports)
        report = run_diff(
            target_a, target_b, kwargs_a=parse_kwargs(kw_a or []), kwargs_b=parse_kwargs(kw_b or [])
        )
        if fmt is Format.json:
            from mjinspect.report import to_jsonable

            _emit(json.dumps(to_jsonable(report), indent=2, ensure_ascii=False) + "\n", output)
        elif fmt is Format.markdown:
            from mjinspect.render.markdown import render

            _emit(render("diff.md.j2", d=report), output)
        else:
            from rich.console import Group

            from mjinspect.render.terminal import diff_renderables

            _rich_text(lambda console: console.print(Group(*diff_renderables(report))), output)
    if exit_code and not report.identical:
        raise typer.Exit(1)


@app.command()
def schema(
    name: Annotated[str, typer.Argument(help="describe or diff.")] = "describe",
) -> None:
    """Print the JSON Schema of `describe --format json` (or of `diff`)."""
    from mjinspect.schema import SCHEMAS, schema_text

    with user_errors():
        if name not in SCHEMAS:
            raise UserError(f"no schema '{name}'; choose one of: {', '.join(SCHEMAS)}")
        sys.stdout.write(schema_text(name))


def _mount_subapps() -> None:
    from mjinspect.cli_bench import app as bench_app
    from mjinspect.cli_site import app as site_app

    app.add_typer(bench_app, name="bench")
    app.add_typer(site_app, name="site")


_mount_subapps()


def main() -> None:
    app()
