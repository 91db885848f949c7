"""The audit of an env's documentation as display rows (shared by the rich table, the Markdown
template and the site's pages) and as rich renderables.

The rows are plain dicts of strings, so the templates hold no logic beyond loops.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from typing import Any

from rich.console import RenderableType
from rich.table import Table
from rich.text import Text

from mjinspect.audit.result import AuditReport, AuditStatus, Finding, FindingKind

KIND_TITLES = {
    FindingKind.OBSERVATION_SIZE: "observation size",
    FindingKind.PART_SIZE: "size of a part",
    FindingKind.MISSING_ROWS: "rows missing from the table",
    FindingKind.EXTRA_ROWS: "rows past the end",
    FindingKind.NAME: "name that does not exist",
    FindingKind.ENTITY: "another element",
    FindingKind.QUANTITY: "position vs velocity",
    FindingKind.UNIT: "unit",
    FindingKind.TRANSFORM: "transform not said (clip, sin, cos, × dt, ÷ a length)",
    FindingKind.COMPONENT_ORDER: "component order",
    FindingKind.COMPONENT: "component (axis)",
    FindingKind.JOINT_TYPE: "joint type",
    FindingKind.ACTION_SIZE: "action size",
    FindingKind.ACTION_RANGE: "action range",
    FindingKind.ACTION_UNIT: "action unit (gear × action, servo target)",
    FindingKind.ACTION_TARGET_RANGE: "what the action bounds command (servo target)",
    FindingKind.INFO_MISSING: "info key promised, missing",
    FindingKind.INFO_UNDOCUMENTED: "info keys not documented",
    FindingKind.ARGUMENT_DEFAULT: "argument default",
    FindingKind.ARGUMENT_UNKNOWN: "argument the constructor does not take",
    FindingKind.ARGUMENT_UNDOCUMENTED: "arguments not documented",
    FindingKind.REWARD_FORMULA: "reward formula (terms summed)",
    FindingKind.REWARD_SIGN: "sign of a reward term",
    FindingKind.REWARD_WEIGHT: "reward term's weight",
    FindingKind.REWARD_VALUE: "reward value",
    FindingKind.REWARD_FORM: "how a reward term depends on a quantity (norm, squares)",
    FindingKind.TIMESTEP: "frame_skip, timestep, dt or control frequency",
    FindingKind.GOAL_REWARD: "goal reward (values, threshold, form)",
    FindingKind.GOAL_VALUE: "goal value",
    FindingKind.EPISODE_STEPS: "episode step limit",
    FindingKind.TERMINATION: "termination",
    FindingKind.GOAL_THRESHOLD: "goal distance threshold",
    FindingKind.RESET_RANGE: "reset distribution",
    FindingKind.ENV_ID: "env id not registered, or another variant",
    FindingKind.STARTING_STATE: "starting state (where an element or the goal is after reset)",
}


def _spans(indices: Sequence[int]) -> str:
    out: list[list[int]] = []
    for i in indices:
        if out and i == out[-1][1] + 1:
            out[-1][1] = i
        else:
            out.append([i, i])
    return ", ".join(str(a) if a == b else f"{a}–{b}" for a, b in out)


def index_text(f: Finding) -> str:
    """``obs[27–104]`` (78 rows), ``action[1]``, ``desired_goal[0]``, or "" for a finding of no
    index: the rows the finding's claim covers."""
    if not f.indices:
        return ""
    name = f.key or ("action" if f.space == "action" else "obs")
    count = f" ({len(f.indices)} rows)" if len(f.indices) > 1 else ""
    return f"{name}[{_spans(f.indices)}]{count}"


def _where(f: Finding) -> str:
    """``line 61 (Observation Space)``, or ``lines 61, 75, 90 (…)`` for a claim over many rows."""
    lines = f.lines or (f.line,)
    head = f"line {lines[0]}" if len(lines) == 1 else "lines " + ", ".join(map(str, lines))
    return head + (f" ({f.section})" if f.section else "")


def finding_rows(a: AuditReport) -> list[dict[str, Any]]:
    """One display row per finding: kind title, where, indices, the docs' words, the truth."""
    return [
        {
            "kind": KIND_TITLES[f.kind],
            "line": f.line,
            "section": f.section,
            "where": _where(f),
            "index": index_text(f),
            "docs": f.docs,
            "truth": f.truth,
        }
        for f in a.findings
    ]


def kind_counts(a: AuditReport) -> list[tuple[str, int]]:
    """Findings per kind, in the kinds' order."""
    counts = Counter(f.kind for f in a.findings)
    return [(KIND_TITLES[k], counts[k]) for k in FindingKind if counts[k]]


def summary(a: AuditReport) -> str:
    """One sentence: what was read, what was found."""
    if a.status is AuditStatus.NO_DOCSTRING:
        return f"Not audited: {a.note}."
    if a.status is AuditStatus.NO_CLAIMS:
        return f"Not audited: {a.note}."
    found = len(a.findings)
    tables = sum(1 for t in a.tables if t.kind != "other")
    head = f"{found} finding{'s' if found != 1 else ''}" if found else "The documentation agrees"
    return (
        f"{head}: {a.claims_checked} claims of {tables} tables and the prose of "
        f"{a.documented_by} checked against the env; {len(a.unparsed)} rows or cells not "
        f"read, {len(a.not_judged)} claims not judged (the truth unknown)."
    )


def audit_renderables(a: AuditReport) -> list[RenderableType]:
    """The audit for a terminal: a summary line, the findings table, what was not read."""
    title = a.target + "".join(f" {k}={v}" for k, v in a.kwargs.items())
    out: list[RenderableType] = [Text(f"{title}: where the documentation differs", style="bold")]
    if a.note and a.status is AuditStatus.AUDITED:
        out.append(Text(f"Note: {a.note}."))
    out.append(Text(summary(a)))
    if a.findings:
        table = Table(header_style="bold cyan", show_lines=False)
        for col in ("kind", "where", "rows", "the documentation says", "the env has"):
            table.add_column(col, overflow="fold")
        for r in finding_rows(a):
            table.add_row(r["kind"], r["where"], r["index"], r["docs"], r["truth"])
        out.append(table)
    if a.unparsed:
        table = Table(title="Not read (shown, not guessed)", title_justify="left")
        for col in ("line", "text", "why"):
            table.add_column(col, overflow="fold")
        for u in a.unparsed:
            table.add_row(str(u.line), u.text, u.why)
        out.append(table)
    return out


# --------------------------------------------------------------------------- the site


def task_view(stored: Any | None, why_missing: str | None = None) -> dict[str, Any]:
    """What a task page's "Where the documentation differs" section shows, from a stored audit
    (`mjinspect.audit.stored.StoredAudit`) or, when there is none, why."""
    if stored is None:
        return {"status": "missing", "why": why_missing or "no audit is stored for this task"}
    a = stored.audit
    return {
        "status": str(a.status),
        "summary": summary(a),
        "note": a.note,
        "documented_by": a.documented_by,
        "rows": finding_rows(a),
        "unparsed": list(a.unparsed),
        "report_sha256": stored.report_sha256,
        "versions": stored.versions,
    }


def overview_view(tasks: Sequence[tuple[Any, Any | None]]) -> dict[str, Any]:
    """The documentation-audit overview page: ``tasks`` are (task, stored audit or None) pairs
    (`mjinspect.site.tasks.Task`), in page order."""
    audited, not_audited = [], []
    per_kind: dict[FindingKind, list[int]] = {k: [0, 0] for k in FindingKind}
    distinct: set[tuple[Any, ...]] = set()  # one claim of one docstring, on however many tasks
    for task, stored in tasks:
        if stored is None or stored.audit.status is not AuditStatus.AUDITED:
            why = "no audit is stored" if stored is None else stored.audit.note
            not_audited.append({"task": task, "why": why})
            continue
        a = stored.audit
        counts = Counter(f.kind for f in a.findings)
        distinct.update((a.documented_by, f.kind, f.docs, f.truth) for f in a.findings)
        for kind, n in counts.items():
            per_kind[kind][0] += n
            per_kind[kind][1] += 1
        audited.append(
            {
                "task": task,
                "documented_by": a.documented_by,
                "other_version": a.note is not None,
                "claims": a.claims_checked,
                "findings": len(a.findings),
                "unparsed": len(a.unparsed),
                "not_judged": len(a.not_judged),
                "kinds": [(KIND_TITLES[k], counts[k]) for k in FindingKind if counts[k]],
            }
        )
    return {
        "audited": audited,
        "not_audited": not_audited,
        "kinds": [
            {"kind": KIND_TITLES[k], "findings": n, "tasks": t}
            for k, (n, t) in per_kind.items()
            if n
        ],
        "findings": sum(r["findings"] for r in audited),
        "distinct": len(distinct),
        "agree": sum(1 for r in audited if not r["findings"]),
    }
