"""Every command has help text, every option says what it does, and the README names each command."""

from __future__ import annotations

from pathlib import Path

import typer

from mjinspect.cli import app

README = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")


def _commands() -> list[tuple[str, object]]:
    root = typer.main.get_command(app)
    out = []

    # typer vendors click (typer._click), so commands are recognised by what they have
    def walk(cmd: object, path: str) -> None:
        out.append((path, cmd))
        if hasattr(cmd, "commands"):
            for name, sub in cmd.commands.items():
                walk(sub, f"{path} {name}")

    walk(root, "mjinspect")
    return out


COMMANDS = _commands()


def test_the_command_tree_is_what_ships():
    names = {path for path, _ in COMMANDS}
    for expected in (
        "mjinspect list",
        "mjinspect describe",
        "mjinspect obs",
        "mjinspect diff",
        "mjinspect schema",
        "mjinspect bench",
        "mjinspect bench report",
        "mjinspect bench status",
        "mjinspect site build",
        "mjinspect site serve",
    ):
        assert expected in names


def test_every_command_and_option_has_help_text():
    for path, cmd in COMMANDS:
        assert (cmd.help or "").strip(), f"{path} has no help text"
        for param in cmd.params:
            if param.param_type_name == "option" and param.name != "help":
                assert (param.help or "").strip(), f"{path} {param.opts[0]} has no help text"


def test_the_readme_mentions_every_command():
    for path, _ in COMMANDS:
        if path != "mjinspect":
            assert f"`{path}" in README, f"README.md never mentions `{path}`"
