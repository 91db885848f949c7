"""Every command has help text, every option says what it does, the README names each command, and
the site's command-line page (site/docs/cli.md) shows them all, from the app itself."""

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


# --------------------------------------------------------------------------- the site's CLI page

SITE_PAGE = Path(__file__).resolve().parents[2] / "site" / "docs" / "cli.md"


def test_every_command_of_the_app_is_on_the_cli_page():
    from mjinspect.cli.reference import command_tree
    from mjinspect.site.cli_reference import cli_page

    page = cli_page(command_tree())
    for path, cmd in COMMANDS:
        assert f"\n## {path} {{ #{path.replace(' ', '-')} }}\n" in page, path
        for param in cmd.params:
            if param.name != "help" and not param.hidden:
                assert f"`{param.opts[0]}" in page, f"{path} {param.opts[0]}"


def test_a_help_text_change_shows_up_on_the_cli_page(monkeypatch):
    from mjinspect.cli import commands
    from mjinspect.cli.reference import command_tree
    from mjinspect.site.cli_reference import cli_page

    before = cli_page(command_tree())
    new = "Describe a task, said differently.\n\nA second paragraph with `code` and a | pipe."
    monkeypatch.setattr(commands.describe, "__doc__", new)
    after = cli_page(command_tree())
    assert "Describe a task, said differently." in after
    assert "A second paragraph with `code` and a \\| pipe." in after
    assert "said differently" not in before
    # the summary in the root command's table changes with it
    assert (
        "| [mjinspect describe](#mjinspect-describe) | Describe a task, said differently. |"
        in after
    )


def test_the_cli_page_is_the_apps_help_from_a_child_process():
    """The site reads the command tree in a child process (`python -m mjinspect.cli.reference`):
    it is what the app says in this one, and the committed page is its rendering."""
    from mjinspect.cli.reference import command_tree
    from mjinspect.site.cli_reference import cli_page, reference

    assert list(reference()) == command_tree()
    assert SITE_PAGE.read_text(encoding="utf-8") == cli_page(command_tree()), (
        "site/docs/cli.md is stale: rebuild the site (`mjinspect site build`)"
    )


def test_the_cli_page_escapes_what_it_shows():
    from mjinspect.site.cli_reference import cli_page

    evil = {
        "path": "mjinspect evil",
        "usage": "mjinspect evil [OPTIONS] <script>",
        "help": ["<script>alert(1)</script> *bold* and `a|b`", "one ` backtick"],
        "arguments": [],
        "options": [
            {
                "names": "--x",
                "value": "<a|b>",
                "help": "[link](javascript:alert(1))",
                "default": "d",
                "notes": ["x>=1"],
            }
        ],
        "commands": [],
    }
    page = cli_page([evil])
    assert "`mjinspect evil [OPTIONS] <script>`" in page  # in a code span, shown as text
    assert "<script>" not in page.replace("`mjinspect evil [OPTIONS] <script>`", "")
    assert "&lt;script&gt;alert(1)&lt;/script&gt; \\*bold\\* and `a|b`" in page
    assert "\none \\` backtick\n" in page  # an odd backtick opens no code span
    assert "| `--x` | &lt;a\\|b&gt;, x&gt;=1 | `d` | \\[link\\](javascript:alert(1)) |" in page
