"""``mjinspect audit``: where an env's own documentation disagrees with the live env.

A thin wrapper over `mjinspect.audit.audit`; the report comes from `mjinspect.describe`'s disk
cache, so a second audit of the same env does not describe it again.
"""

from __future__ import annotations

from typing import Annotated

import typer

from mjinspect.cli.common import (
    Format,
    FormatOpt,
    ImportOpt,
    KwOpt,
    OutputOpt,
    check_output,
    emit_as,
    prepare,
    user_errors,
)
from mjinspect.errors import UserError


def audit(
    target: Annotated[str, typer.Argument(help="A registered env id (Ant-v5).")],
    kw: KwOpt = None,
    imports: ImportOpt = None,
    fmt: FormatOpt = Format.rich,
    output: OutputOpt = None,
    exit_code: Annotated[
        bool, typer.Option("--exit-code", help="Exit with 1 when there are findings.")
    ] = False,
    no_cache: Annotated[
        bool, typer.Option("--no-cache", help="Describe the env afresh; keep nothing.")
    ] = False,
) -> None:
    """Where the env's documentation (its class docstring, the text of its documentation page) disagrees with the live env: sizes, rows missing, names, units, unmentioned clipping, component order, action names and units, info keys, argument defaults.

    Claim by claim, the docstring (the text Gymnasium's and Gymnasium-Robotics' documentation pages are generated from) is held against the live env: the observation size and the sizes of its parts, table rows missing (which indices, which fields), a name no element has or another element than the one at that index, position vs velocity, units, a clip (with bounds), sin or cos the docs do not say, force- vs torque-first components, action names, ranges and units (a "torque" that is gear × action), `info` keys promised or never named, argument defaults. Each finding quotes the docs, says the truth and gives the docstring line; a row the parser cannot read is listed as written, never guessed. A class without a docstring (Gymnasium's v4) is held against the newest version of the same name that has one.

    The report comes from `describe`'s cache. An env with no class docstring (dm_control through shimmy, Meta-World) is a one-line error, exit code 2.
    """  # noqa: E501
    with user_errors():
        from mjinspect.audit import AuditStatus
        from mjinspect.audit import audit as run_audit
        from mjinspect.render.audit import audit_renderables, finding_rows, summary
        from mjinspect.render.markdown import render

        check_output(output)
        result = run_audit(target, kwargs=prepare(kw, imports, target), cache=not no_cache)
        if result.status is not AuditStatus.AUDITED:
            raise UserError(f"'{target}' has no documentation to audit: {result.note}")

        def rich(console) -> None:  # noqa: ANN001
            for part in audit_renderables(result):
                console.print(part)

        emit_as(
            fmt,
            result,
            markdown=lambda: render(
                "audit.md.j2", a=result, rows=finding_rows(result), summary=summary(result)
            ),
            rich=rich,
            output=output,
        )
    if exit_code and result.findings:
        raise typer.Exit(1)
