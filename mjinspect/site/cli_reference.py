"""The site's command-line reference (``docs/cli.md``): every ``mjinspect`` command with its usage,
help text, arguments and options, rendered through ``templates/site/cli.md.j2`` from what the
command line says of itself.

The command line builds this site (``mjinspect site build``), so the site layer does not import
it: `reference` runs ``python -m mjinspect.cli.reference`` (`mjinspect.cli.reference`, the typer
app read through click, as JSON) in a child process, with this process's ``mjinspect`` first on
its path, once per process. The page is the live app's ``--help``; it cannot drift from it, and
``site build --check`` compares it like every other page.
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

# The module that prints the command tree (run by name: importing it would close a cycle).
REFERENCE_MODULE = "mjinspect.cli.reference"


@functools.cache
def reference() -> tuple[dict[str, Any], ...]:
    """Every command of ``mjinspect`` (see `mjinspect.cli.reference.command_tree`), read from a
    child process running the same ``mjinspect`` as this one.

    Raises:
        RuntimeError: the child failed (its stderr is in the message).
    """
    import mjinspect

    root = str(Path(mjinspect.__file__).resolve().parent.parent)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    env["PYTHONIOENCODING"] = "utf-8"
    done = subprocess.run(
        [sys.executable, "-m", REFERENCE_MODULE],
        capture_output=True,
        env=env,
        check=False,
        timeout=120,
    )
    if done.returncode != 0:
        err = done.stderr.decode("utf-8", "replace").strip()
        raise RuntimeError(f"python -m {REFERENCE_MODULE} failed ({done.returncode}): {err}")
    return tuple(json.loads(done.stdout.decode("utf-8")))


def cli_page(commands: tuple[dict[str, Any], ...] | list[dict[str, Any]] | None = None) -> str:
    """The Markdown of ``docs/cli.md`` for ``commands`` (default `reference`: the installed
    command line)."""
    from mjinspect.render.markdown import render

    return render("site/cli.md.j2", commands=reference() if commands is None else commands)
