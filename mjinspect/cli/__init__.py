"""The ``mjinspect`` command line: a typer app of thin wrappers over the library.

`commands` holds ``list``, ``describe``, ``obs``, ``diff`` and ``schema``, `audit` the command
of that name; `bench` and `site` are
sub-apps; `common` has the error helper and the output-format switch they share.
"""

from __future__ import annotations

from typing import Annotated

import typer

from mjinspect import __version__
from mjinspect.cli import commands
from mjinspect.cli.audit import audit as audit_command
from mjinspect.cli.bench import app as bench_app
from mjinspect.cli.site import app as site_app

app = typer.Typer(
    name="mjinspect",
    help="Describe MuJoCo tasks exactly, from the live model and env: body tree, joints, "
    "actuators, observation/action/reward layouts (verified), rollout statistics.\n\n"
    "A mistake in what a command is given (an unknown id, with the package and `--import` it "
    "needs when a known package registers it; a v2/v3 id; an env that does not build on the "
    "installed MuJoCo; a non-MuJoCo env; an id that needs a kwarg; an unknown or badly typed "
    "kwarg; a missing file; malformed MJCF; an unwritable `--output` or `--results`; an "
    "algorithm setting whose table would not fit in memory) prints one line naming the problem "
    "and what to do, and exits with code 2.",
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode="rich",
    pretty_exceptions_enable=False,
)


def version_callback(value: bool) -> None:
    """``--version``: print the version and stop."""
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


app.command("list")(commands.list_envs)
app.command()(commands.describe)
app.command()(commands.obs)
app.command()(commands.diff)
app.command()(commands.schema)
app.command("audit")(audit_command)
app.add_typer(bench_app, name="bench")
app.add_typer(site_app, name="site")


def main() -> None:
    """The console-script entry point."""
    app()
