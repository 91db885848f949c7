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
        group = next((ln for ln in prose if _about_info(ln.text) and _TERMS.search(ln.text)), None)
        terms = _reward_terms(report)
        covered = [k for k in silent if k in terms] if group is not None else []
        others = [k for k in silent if k not in covered]
        if silent:
            first = next(ln for ln in prose if "`info`" in ln.text or "info[" in ln.text)
            named = ", which no line names" if covered else ""
            parts = [f"info also has {', '.join(others)}{named}"] if others else []
            if group is not None and covered:
                one = len(covered) == 1
                what, key = (
                    ("is a reward term", "this key") if one else ("are reward terms", "these keys")
                )
                parts.append(
                    f"{', '.join(covered)} {what}: line {group.number} says info holds the "
                    f"reward terms ({group.text.strip()!r}) but no line names {key}"
                )
            truth = "; ".join(parts)
            a.find(
                FindingKind.INFO_UNDOCUMENTED,
                Where(first.number, first.section),
                "(not named anywhere in the docstring)",
                truth,
                space="info",
            )


# a sentence about info that names its reward terms as a group: "`info` contains the individual
# reward terms" (Gymnasium's v5), "`info` will also contain the individual reward terms"
# (MaMuJoCo), "`info` also contains the reward" (InvertedPendulum-v5)
_TERMS = re.compile(
    r"\breward\s+(?:terms?|components?)\b|\bcontains?\s+the\s+reward\b", re.IGNORECASE
)


def _about_info(text: str) -> bool:
    return "`info`" in text or bool(re.search(r"\binfo\b", text))


def _reward_terms(report: EnvReport) -> set[str]:
    """The info keys that are reward terms: those the reward sums, those named like a reward
    term (the sum check's candidates: Ant-v4's duplicate ``forward_reward``), and the ones the
    report's reward terms name. An alias that is not named like a term (``x_velocity``, equal to
    ``reward_forward`` only while its weight is 1) is not one."""
    reward = report.reward
    if reward is None:
        return set()
    check = reward.sum_check
    return set(check.terms) | set(check.candidates) | {t.key for t in reward.terms}


def check_arguments(
    a: Checked,
    tables: list[ds.Table],
    defaults: Mapping[str, Any] | None,
    version: str | None,
    given: Mapping[str, Any],
    probe: Probe | None = None,
    later: Sequence[hist.VersionNote] = (),
    other: Mapping[int, str] | None = None,
    doc: ds.Doc | None = None,
) -> None:
    """Each arguments table's rows against the constructor's ``defaults``. A row a later
    version's note explains (``later``) is not judged, citing the note; so is every other row of
    a table that ``other`` (by its line) says documents another version than ``version``. The
    arguments no row names are filed with their defaults and where else ``doc`` names them."""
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
                    _undocumented_truth(silent, defaults, doc),
                    space="arguments",
                )


def _undocumented_truth(
    names: Sequence[str], defaults: Mapping[str, Any], doc: ds.Doc | None
) -> str:
    """What the Arguments table leaves out: each argument with its default, and the sections
    (with lines) of ``doc`` whose prose names it anyway (the Version History's "Added
    `frame_skip` argument"), so the finding says exactly what is and is not documented."""
    said = []
    for name in names:
        notes = [f"default {_short(defaults[name])}"]
        where = _named_at(doc, name) if doc is not None else {}
        if where:
            notes.append(
                "named only in "
                + " and ".join(
                    f"the {sec}, line{'s' if len(ns) > 1 else ''} {', '.join(map(str, ns))}"
                    for sec, ns in where.items()
                )
            )
        said.append(f"{name} ({'; '.join(notes)})")
    listed = ", ".join(said[:-1]) + " or " + said[-1] if len(said) > 1 else said[0]
    return f"the Arguments table does not list {listed}"


def _named_at(doc: ds.Doc, name: str) -> dict[str, list[int]]:
    """The ``##`` sections whose prose names ``name`` (as a word), each with its lines."""
    out: dict[str, list[int]] = {}
    for ln in doc.prose:
        if re.search(rf"(?<![\w.]){re.escape(name)}(?!\w)", ln.text):
            out.setdefault(ln.top or "docstring's opening", []).append(ln.number)
    return out


def _short(value: Any, width: int = 40) -> str:
    text = repr(value)
    return text if len(text) <= width else text[: width - 1] + "…"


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
