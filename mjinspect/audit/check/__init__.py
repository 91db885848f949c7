"""Holding an env's documentation (`mjinspect.audit.docstring`) against its report, claim by
claim (`check_claims`): sizes, table rows (index, name, function, unit, quantity, clip, joint
type), the parts listed in prose (element counts, component order, clipping:
`mjinspect.audit.check.observation`), action rows (name, range, unit:
`mjinspect.audit.check.action`), ``info`` keys and constructor defaults
(`mjinspect.audit.check.interface`), the reward section's terms, formula, timing and goal reward
(`mjinspect.audit.check.reward`).

Every truth comes from the `EnvReport` (and, for defaults, from the constructor's signature the
caller passes in); a claim whose truth the report does not know is listed as not judged.
"""

from __future__ import annotations

import os
import re
from collections import defaultdict
from collections.abc import Callable, Mapping
from typing import Any

from mjinspect.audit import docstring as ds
from mjinspect.audit.arguments import Measure, Probe
from mjinspect.audit.check.action import check_action
from mjinspect.audit.check.commanded import Laws
from mjinspect.audit.check.common import Checked, span_list
from mjinspect.audit.check.conditions import check_prose_arguments
from mjinspect.audit.check.goals import check_goals, is_goal_table
from mjinspect.audit.check.ids import check_ids
from mjinspect.audit.check.interface import check_arguments, check_info
from mjinspect.audit.check.observation import check_observation
from mjinspect.audit.check.placement import check_placements
from mjinspect.audit.check.prose import check_prose
from mjinspect.audit.check.reward import check_reward
from mjinspect.audit.check.timing import check_timing
from mjinspect.audit.history import read_history
from mjinspect.audit.ids import read_ids, vocabulary
from mjinspect.audit.placement import read_placements
from mjinspect.audit.prose import read_prose
from mjinspect.audit.result import Finding, FindingPart, TableSummary
from mjinspect.introspect.probes.resets import ResetProbe, StateProbe
from mjinspect.introspect.probes.variant import Variants
from mjinspect.introspect.report import EnvReport

__all__ = ["Checked", "check_claims"]


def _kind_of(table: ds.Table) -> str:
    low = [h.strip().lower() for h in table.header]
    if low and low[0] == "num" and "observation" in low:
        return "observation"
    if low and low[0] == "num" and "action" in low:
        return "action"
    if low and low[0] == "parameter" and "default" in low:
        return "arguments"
    return "other"


def _merge(findings: list[Finding]) -> list[Finding]:
    """Findings of consecutive indices with the same kind, words and truth become one (other
    findings may lie between them)."""
    out: list[Finding] = []
    last: dict[tuple[Any, ...], int] = {}  # signature → its latest finding in ``out``
    for f in findings:
        sig = (f.kind, f.docs, f.truth, f.key, f.space)
        at = last.get(sig)
        prev = out[at] if at is not None else None
        if prev is not None and f.indices and prev.indices and f.indices[0] == prev.indices[-1] + 1:
            out[at] = Finding(
                prev.kind,
                prev.section,
                prev.line,
                prev.docs,
                prev.truth,
                prev.indices + f.indices,
                prev.key,
                prev.space,
            )
            continue
        last[sig] = len(out)
        out.append(f)
    return out


def _claims(findings: list[Finding]) -> list[Finding]:
    """One finding per wrong claim: row findings of the same kind, section, words and key (the
    same cell text said wrongly in many rows) become one finding over all their rows, at the
    first one's place; their truths, when they differ, are kept per part."""
    groups: dict[tuple[Any, ...], list[Finding]] = {}
    order: list[tuple[Any, ...] | int] = []
    for n, f in enumerate(findings):
        if not f.indices:
            order.append(n)
            continue
        sig = (f.kind, f.section, f.docs, f.key, f.space)
        if sig not in groups:
            groups[sig] = []
            order.append(sig)
        groups[sig].append(f)
    out: list[Finding] = []
    for item in order:
        if isinstance(item, int):
            out.append(findings[item])
            continue
        group = groups[item]
        if len(group) == 1:
            out.append(group[0])
            continue
        out.append(_joined(group))
    return out


def _joined(group: list[Finding]) -> Finding:
    first = group[0]
    by_truth: dict[str, list[Finding]] = {}
    for f in group:
        by_truth.setdefault(f.truth, []).append(f)
    parts = tuple(
        FindingPart(t, tuple(sorted({i for f in fs for i in f.indices})), min(f.line for f in fs))
        for t, fs in by_truth.items()
    )
    if len(parts) == 1:
        truth = parts[0].truth
        parts = ()
    else:
        name = first.key or ("action" if first.space == "action" else "obs")
        shared = os.path.commonprefix([p.truth for p in parts])
        shared = shared[: shared.rfind("; ") + 2] if "; " in shared else ""
        truth = shared + "; ".join(
            f"{p.truth[len(shared) :]} ({name}[{span_list(p.indices)}])" for p in parts
        )
    lines = tuple(sorted({f.line for f in group}))
    return Finding(
        first.kind,
        first.section,
        min(lines),
        first.docs,
        truth,
        tuple(sorted({i for f in group for i in f.indices})),
        first.key,
        first.space,
        parts,
        lines if len(lines) > 1 else (),
    )


_MAKE_VERSION = re.compile(r"make\(\s*['\"][^'\"]*?-(v\d+)['\"]")


def _of_another_version(doc: ds.Doc, raw: str, table: ds.Table, version: str | None) -> str | None:
    """Why an arguments ``table`` is not judged against ``version``: the ``gym.make('…-v5', …)``
    examples above it in its section name versions, and not ``version`` (Gymnasium's v5
    docstrings, which its v4 envs share); None when it documents ``version`` or says nothing."""
    if version is None:
        return None
    start = min((ln.number for ln in doc.lines if ln.top == table.top), default=table.line)
    lines = raw.splitlines()  # code blocks included: the example is one
    above = [(n, lines[n - 1]) for n in range(start, min(table.line, len(lines) + 1))]
    named = {v for _, text in above for v in _MAKE_VERSION.findall(text)}
    if not named or version in named:
        return None
    where = next(n for n, text in above if _MAKE_VERSION.search(text))
    return (
        f"the table documents {', '.join(sorted(named))} (gym.make at line {where}), not {version}"
    )


def check_claims(
    report: EnvReport,
    doc: ds.Doc,
    raw: str,
    *,
    defaults: Mapping[str, Any] | None,
    version: str | None,
    probe: Probe | None = None,
    resets: ResetProbe | None = None,
    laws: Callable[[], Laws] | None = None,
    measure: Measure | None = None,
    specs: Mapping[str, Mapping[str, Any]] | None = None,
    states: StateProbe | None = None,
    variants: Variants | None = None,
) -> Checked:
    """Every claim of ``doc`` (read from the docstring ``raw``) against ``report``.

    Args:
        report: the env's report.
        doc: the docstring, read (`mjinspect.audit.docstring.read_doc`).
        raw: the docstring's text, to look names up in.
        defaults: the constructor's arguments and their defaults (as ``gym.make`` passes
            them); None when unknown (their claims are then not judged).
        probe: tries an argument no signature names on the live id
            (`mjinspect.audit.arguments`); None: such an argument is filed as unknown.
        version: the audited id's version (``v4``), for rows marked "(`v4` only)" and for the
            Version History's notes of later versions (`mjinspect.audit.history`): a claim a
            later version's note explains is not judged against this one.
        resets: measures the env's reset distribution
            (`mjinspect.introspect.probes.resets`); None: the prose's reset claims are not
            judged.
        laws: reads the live env's actuator force laws (`mjinspect.introspect.laws`), for what
            an action table's bound columns and servo units claim; None: those are not judged.
        measure: builds the env under the arguments a condition of the prose names and reads
            its spaces' sizes (`mjinspect.audit.arguments.make_measure`); None: such sizes are
            not judged.
        specs: the registry (every registered id → its spec's kwargs), for the env ids the
            docstring names (`mjinspect.audit.check.ids`); None: ids are not read.
        states: measures where every element and the goal are after seeded resets
            (`mjinspect.introspect.probes.resets.make_state_probe`), for the starting-state
            placements (`mjinspect.audit.placement`); None: those are not judged.
        variants: builds the env of another reward variant
            (`mjinspect.introspect.probes.variant`), for the reward claims said of it; None:
            those are not judged.
    """
    a = Checked()
    by_kind: dict[str, list[ds.Table]] = defaultdict(list)
    obs = report.observation
    boxed = obs is not None and not any(k.name for k in obs.keys)
    for table in doc.tables:
        kind = _kind_of(table)
        later = kind == "observation" and bool(by_kind["observation"])
        if boxed and later and "observation" not in table.context.lower():
            kind = "other"  # Reacher's table of reacher.xml's joints, below the real one
        if kind == "other" and is_goal_table(table, report):
            kind = "goals"  # Kitchen's goal value per task
        by_kind[kind].append(table)
        if kind == "other":
            a.tables.append(
                TableSummary(table.line, table.section, "other", table.header, len(table.rows), 0)
            )
    history = read_history(doc)
    later = history.after(version)  # what the docstring says came after `version`
    check_observation(a, report, doc, by_kind["observation"], later)
    check_goals(a, report, by_kind["goals"])
    check_action(a, report, doc, by_kind["action"], laws)
    check_info(a, report, doc, raw, later)
    check_reward(a, report, doc, defaults=defaults, version=version, later=later, variants=variants)
    check_timing(a, report, doc)
    tables = by_kind["arguments"]
    other = {t.line: why for t in tables if (why := _of_another_version(doc, raw, t, version))}
    check_arguments(
        a,
        tables,
        defaults,
        version,
        report.target.kwargs,
        later=later,
        probe=probe,
        other=other,
        doc=doc,
    )
    tabled = {
        arg[0]
        for t in tables
        for row in t.rows
        if (arg := ds.parse_argument(row.cells[0])) is not None
    }
    check_prose(
        a,
        report,
        read_prose(doc),
        defaults=defaults,
        tabled=tabled,
        later=later,
        resets=resets,
        measure=measure,
    )
    check_prose_arguments(
        a,
        report,
        doc,
        documented=tabled,
        defaults=defaults,
        version=version,
        probe=probe,
        measure=measure,
        later=later,
        other=next(iter(other.values()), None),
    )
    if specs is not None:
        claims = read_ids(raw, doc, vocabulary(specs))
        check_ids(a, claims, specs, documents=history.documents, later=later)
    check_placements(a, report, doc, read_placements(doc), states)
    a.findings = _claims(_merge(a.findings))
    a.tables.sort(key=lambda t: t.line)
    return a
