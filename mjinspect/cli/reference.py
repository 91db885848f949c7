"""The command line described as data: every command of the ``mjinspect`` app with its usage,
help text, arguments and options (their help, value, default and limits), read from the typer app
through click (``typer.main.get_command``, a `typer.Context` per command, each parameter's
``get_help_record``): what ``--help`` prints, as JSON.

``python -m mjinspect.cli.reference`` prints it. The site's command-line page
(`mjinspect.site.cli_reference`) reads it from that child process: the site is built by this
command line, so the site layer never imports it.
"""

from __future__ import annotations

import json
import re
import sys
from typing import Any

import typer
from rich.text import Text

# click appends what it knows beyond the help text as "  [default: x; x>=1; required]"
_EXTRA = re.compile(r"^(?P<help>.*?)\s*\[(?P<extra>[^\[\]]*)\]$", re.S)


def command_tree(app: typer.Typer | None = None, name: str = "mjinspect") -> list[dict[str, Any]]:
    """Every command of ``app`` (default the ``mjinspect`` app), depth first in the order
    ``--help`` lists them, as JSON-able dicts: ``path``, ``usage``, ``help`` (paragraphs, markup
    resolved), ``arguments`` and ``options`` (``names``, ``value``, ``help``, ``default``,
    ``notes``; ``--help`` itself left out) and ``commands`` (a group's subcommands: ``name``,
    ``path``, ``summary``)."""
    if app is None:
        from mjinspect.cli import app
    root = typer.main.get_command(app)
    out: list[dict[str, Any]] = []
    _walk(root, typer.Context(root, info_name=name), out)
    return out


def _walk(cmd: Any, ctx: typer.Context, out: list[dict[str, Any]]) -> None:
    rich = getattr(cmd, "rich_markup_mode", None) == "rich"
    params = [p for p in cmd.get_params(ctx) if p.name != "help"]
    entry: dict[str, Any] = {
        "path": ctx.command_path,
        "usage": " ".join([ctx.command_path, *cmd.collect_usage_pieces(ctx)]),
        "help": _paragraphs(cmd.help or "", rich=rich),
        "arguments": _params(params, "argument", ctx, rich),
        "options": _params(params, "option", ctx, rich),
        "commands": [],
    }
    out.append(entry)
    subs = []
    for sub_name in cmd.list_commands(ctx) if hasattr(cmd, "list_commands") else ():
        sub = cmd.get_command(ctx, sub_name)
        if sub is None or sub.hidden:
            continue
        sub_ctx = typer.Context(sub, info_name=sub_name, parent=ctx)
        help_ = _paragraphs(sub.help or "", rich=getattr(sub, "rich_markup_mode", None) == "rich")
        entry["commands"].append(
            {"name": sub_name, "path": sub_ctx.command_path, "summary": (help_ or [""])[0]}
        )
        subs.append((sub, sub_ctx))
    for sub, sub_ctx in subs:
        _walk(sub, sub_ctx, out)


def _params(params: list[Any], kind: str, ctx: typer.Context, rich: bool) -> list[dict[str, Any]]:
    out = [_param(p, ctx, rich) for p in params if p.param_type_name == kind]
    return [p for p in out if p is not None]


def _param(param: Any, ctx: typer.Context, rich: bool) -> dict[str, Any] | None:
    record = param.get_help_record(ctx)
    if record is None:  # hidden
        return None
    decl, full = record
    value = ""
    if not getattr(param, "is_flag", False) and not getattr(param, "count", False):
        shown = getattr(param, "display_type_rich", None)
        value = str((shown(ctx) if shown is not None else param.make_metavar(ctx)) or "")
    names = decl.replace(f" {value}", "") if value else decl
    own = param.help or ""
    extra = ""
    if full != own:
        m = _EXTRA.match(full)
        if m is not None:
            extra = m.group("extra")
    notes = [e.strip() for e in extra.split(";") if e.strip()]
    default = next((n.partition(":")[2].strip() for n in notes if n.startswith("default:")), None)
    return {
        "names": names,
        "value": value,
        "help": " ".join(_paragraphs(own, rich=rich)),
        "default": default,
        "notes": [n for n in notes if not n.startswith("default:")],
    }


def _paragraphs(text: str, *, rich: bool) -> list[str]:
    """Help text as ``--help`` shows it: dedented, cut at a ``\\f`` line, one string per
    paragraph with its line breaks joined, rich markup resolved to the text it shows."""
    import inspect

    text = inspect.cleandoc(text).partition("\f")[0]
    out = []
    for para in text.split("\n\n"):
        para = " ".join(line.strip() for line in para.strip().splitlines())
        if rich:
            para = Text.from_markup(para).plain
        if para:
            out.append(para)
    return out


def main() -> None:
    """Print `command_tree` of the ``mjinspect`` app as JSON on stdout."""
    sys.stdout.write(json.dumps(command_tree(), indent=1, ensure_ascii=False) + "\n")


if __name__ == "__main__":
    main()
