"""The claims about what an env hands its user besides its spaces: the ``info`` keys, and the
constructor's arguments and their defaults."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

from mjinspect.audit import docstring as ds
from mjinspect.audit import history as hist
from mjinspect.audit.arguments import Probe
from mjinspect.audit.check.common import HISTORY, Checked, Where, column, in_section, same_value
from mjinspect.audit.result import FindingKind, NotJudged, TableSummary
from mjinspect.introspect.report import EnvReport


def check_info(
    a: Checked,
    report: EnvReport,
    doc: ds.Doc,
    raw: str,
    later: Sequence[hist.VersionNote] = (),
) -> None:
    prose = [ln for ln in doc.prose if not in_section(HISTORY, ln)]
    claims = ds.info_claims(prose)
    keys = report.reward.info_keys if report.reward is not None else ()
    if not keys:
        for c in claims:
            a.not_judged.append(NotJudged(c.line, c.key, "the report has no info keys"))
        return
    for c in claims:
        note = hist.naming(list(later), c.key, ("added", "renamed", "replaced", "restored"))
        if c.key not in keys and note is not None:
            a.not_judged.append(NotJudged(c.line, c.key, hist.cite(note)))
            continue
        a.checked += 1
        if c.key not in keys:
            a.find(
                FindingKind.INFO_MISSING,
                Where(c.line, next(ln.section for ln in prose if ln.number == c.line)),
                c.words,
                f"info has no key {c.key!r}; its keys: {', '.join(keys)}",
                space="info",
            )
    if any("`info`" in ln.text or "info[" in ln.text for ln in prose):
        a.checked += 1
        silent = [k for k in keys if not re.search(rf"\b{re.escape(k)}\b", raw)]
        if silent:
            first = next(ln for ln in prose if "`info`" in ln.text or "info[" in ln.text)
            a.find(
                FindingKind.INFO_UNDOCUMENTED,
                Where(first.number, first.section),
                "(not named anywhere in the docstring)",
                f"info also has {', '.join(silent)}",
                space="info",
            )


def check_arguments(
    a: Checked,
    tables: list[ds.Table],
    defaults: Mapping[str, Any] | None,
    version: str | None,
    given: Mapping[str, Any],
    probe: Probe | None = None,
    later: Sequence[hist.VersionNote] = (),
    other: Mapping[int, str] | None = None,
) -> None:
    """Each arguments table's rows against the constructor's ``defaults``. A row a later
    version's note explains (``later``) is not judged, citing the note; so is every other row of
    a table that ``other`` (by its line) says documents another version than ``version``."""
    for table in tables:
        name_col = 0
        default_col = column(table.header, "default")
        assert default_col is not None
        documented: set[str] = set()
        parsed = 0
        for row in table.rows:
            where = Where(row.line, table.section)
            arg = ds.parse_argument(row.cells[name_col])
            if arg is None:
                a.unreadable(where, row.text, f"the Parameter cell {row.cells[name_col]!r}")
                continue
            parsed += 1
            name, only = arg
            documented.add(name)
            if only and version not in only:
                continue
            if defaults is None:
                a.not_judged.append(NotJudged(row.line, name, "the constructor is not known"))
                continue
            note = hist.naming(list(later), name, ("added", "restored"))
            if name not in defaults and note is not None:
                a.not_judged.append(NotJudged(row.line, name, hist.cite(note)))
                continue
            if other and table.line in other:
                a.not_judged.append(NotJudged(row.line, name, other[table.line]))
                continue
            if name not in defaults:
                _not_in_signature(a, where, row, name, default_col, probe, given)
                continue
            a.checked += 1
            ok, value = ds.parse_default(row.cells[default_col])
            if not ok:
                a.unreadable(where, row.cells[default_col], f"the default of {name} is no literal")
                continue
            if name in given:
                a.not_judged.append(NotJudged(row.line, name, "given as a kwarg in the report"))
                continue
            if not same_value(value, defaults[name]):
                a.find(
                    FindingKind.ARGUMENT_DEFAULT,
                    where,
                    f"{name} = {row.cells[default_col]}",
                    f"the default is {defaults[name]!r}",
                    space="arguments",
                )
        a.tables.append(
            TableSummary(
                table.line, table.section, "arguments", table.header, len(table.rows), parsed
            )
        )
        if defaults is not None and not (other and table.line in other):
            a.checked += 1
            silent = [n for n in defaults if n not in documented]
            if silent:
                a.find(
                    FindingKind.ARGUMENT_UNDOCUMENTED,
                    Where(table.line, table.section),
                    "(not in the table)",
                    f"the constructor also takes {', '.join(silent)}",
                    space="arguments",
                )


def _not_in_signature(
    a: Checked,
    where: Where,
    row: ds.TableRow,
    name: str,
    default_col: int,
    probe: Probe | None,
    given: Mapping[str, Any],
) -> None:
    """A documented argument no task ``__init__`` names: taken by ``gymnasium.make`` or the
    constructor's ``**kwargs``, or refused (a real ``TypeError``), as `probe` finds by trying."""
    if probe is None:
        a.checked += 1
        a.find(
            FindingKind.ARGUMENT_UNKNOWN,
            where,
            row.cells[0],
            f"the constructor takes no argument {name!r}",
            space="arguments",
        )
        return
    ok, value = ds.parse_default(row.cells[default_col])
    if not ok:
        why = f"not in the constructor's signatures, and its default {row.cells[default_col]!r}"
        a.not_judged.append(NotJudged(row.line, name, why + " is no literal to try it with"))
        return
    acc = probe(name, value)
    if acc.taken is None:
        a.not_judged.append(NotJudged(row.line, name, acc.by))
        return
    a.checked += 1
    if acc.taken is False:
        a.find(
            FindingKind.ARGUMENT_UNKNOWN,
            where,
            row.cells[0],
            f"the constructor refuses it: gymnasium.make({name}={value!r}) raised {acc.error}",
            space="arguments",
        )
        return
    if not acc.has_default:
        why = f"taken by {acc.by}; its default is in no signature"
        a.not_judged.append(NotJudged(row.line, f"{name} = {row.cells[default_col]}", why))
        return
    if name in given:
        a.not_judged.append(NotJudged(row.line, name, "given as a kwarg in the report"))
        return
    a.checked += 1
    if not same_value(value, acc.default):
        a.find(
            FindingKind.ARGUMENT_DEFAULT,
            where,
            f"{name} = {row.cells[default_col]}",
            f"taken by {acc.by}; the registration's default is {acc.default!r}",
            space="arguments",
        )
