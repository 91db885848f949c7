"""What every ``mjinspect`` command shares: the one error helper, the output-format switch, the
console and the options several commands take.

A user mistake (`UserError`) and an env whose observation mjinspect cannot lay out
(`LayoutError`: no physics, no observer, camera images) end in one line on stderr and exit code 2.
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
from typing import Annotated, Any

import typer
from rich.console import Console

from mjinspect.errors import LayoutError, UserError


class Format(StrEnum):
    """The output formats of the inspecting commands."""

    rich = "rich"
    markdown = "markdown"
    json = "json"


def fail(message: str, code: int = 2) -> typer.Exit:
    """Print ``error: message`` on stderr and return the `typer.Exit` to raise with ``code``."""
    print(f"error: {message}", file=sys.stderr)
    return typer.Exit(code)


@contextlib.contextmanager
def user_errors() -> Iterator[None]:
    """Turn library errors into one line and an exit code (warnings are silenced inside)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    except UserError as exc:
        raise fail(str(exc), 2) from None
    except LayoutError as exc:
        raise fail(
            f"cannot lay out the observation: {exc}; `--model-only` still describes the model",
            2,
        ) from None


def check_output(path: Path | None, *, option: str = "--output") -> None:
    """Refuse an output file that cannot be written, before any work is done."""
    if path is None:
        return
    parent = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise UserError(f"{option} '{path}' is a directory; give a file path")
    if not parent.is_dir():
        raise UserError(f"{option} '{path}': directory '{parent}' does not exist; create it first")
    if not os.access(parent, os.W_OK):
        raise UserError(f"{option} '{path}': directory '{parent}' is not writable; choose another")


def emit(text: str, output: Path | None) -> None:
    """Write text to stdout, or atomically to ``output``."""
    if output is None:
        sys.stdout.write(text)
    else:
        from mjinspect.atomic import atomic_write_text

        atomic_write_text(output, text)


def console() -> Console:
    """A console for stdout: the terminal's width, or 160 columns when piped to a file."""
    return Console(highlight=False, width=None if sys.stdout.isatty() else 160)


def emit_as(
    fmt: Format,
    value: Any,
    *,
    markdown: Callable[[], str],
    rich: Callable[[Console], None],
    output: Path | None = None,
) -> None:
    """The one output-format switch: JSON of ``value``, Markdown text, or a rich drawing.

    Args:
        fmt: the format asked for.
        value: what ``--format json`` prints (a report dataclass, or a list of them).
        markdown: makes the Markdown text.
        rich: draws on a console (the terminal, or a 160-column recording for ``output``).
        output: a file to write instead of stdout.
    """
    if fmt is Format.json:
        from mjinspect.introspect.report import to_jsonable

        emit(json.dumps(to_jsonable(value), indent=2, ensure_ascii=False) + "\n", output)
    elif fmt is Format.markdown:
        emit(markdown(), output)
    elif output is None:
        rich(console())
    else:
        recording = Console(file=io.StringIO(), record=True, width=160, highlight=False)
        rich(recording)
        emit(recording.export_text(), output)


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


def import_registering(*targets: str) -> None:
    """Import the installed package that registers each env id of ``targets`` not registered
    yet (``gymnasium_robotics`` for ``FetchPush-v4``, by the id prefixes of ``families.toml``),
    as the API and ``bench`` do, and say so in one line on stderr."""
    from mjinspect.introspect.targets import import_claiming_package

    for target in targets:
        module = import_claiming_package(target)
        if module is not None:
            print(f"mjinspect: imported {module}, which registers {target}", file=sys.stderr)


def prepare(kw: list[str] | None, imports: list[str] | None, *targets: str) -> dict[str, Any]:
    """Import the ``--import`` modules and the installed packages that register ``targets``
    (`import_registering`), then parse the ``--kw`` values."""
    from mjinspect.introspect.kwargs import parse_kwargs
    from mjinspect.introspect.targets import import_modules

    import_modules(imports or [])
    import_registering(*targets)
    return parse_kwargs(kw or [])
