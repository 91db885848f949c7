"""The constructor arguments the prose names, and the sizes it says under them.

A docstring names arguments outside its Arguments table: "passing
`exclude_current_positions_from_observation=False`", "the argument `use_contact_forces` is set
to `True`" (`mjinspect.audit.docstring.argument_mentions`). Each one no Arguments table judges is
tried on the live id (`mjinspect.audit.arguments`): a refusal is an ``ARGUMENT_UNKNOWN``
finding quoting every line that names it. A size said under a condition ("In this case, the
observation space will be a `Box(…, (107,), …)`", "shape `(111,)` if … `use_contact_forces`")
is judged against the env built with the arguments of that condition; a condition whose
arguments or values cannot be read, or whose env cannot be built here, is not judged.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from mjinspect.audit import docstring as ds
from mjinspect.audit import history as hist
from mjinspect.audit.arguments import Measure, Probe
from mjinspect.audit.check.common import ACTION, HISTORY, OBSERVATION, Checked, Where, in_section
from mjinspect.audit.result import FindingKind, NotJudged
from mjinspect.introspect.report import EnvReport

OTHER_ARGUMENTS = "said of other constructor arguments"
_KEY_BULLET = re.compile(r"^\s*[-*]\s+`(\w+)`\s*:")


@dataclass(frozen=True)
class _SizeClaim:
    line: int
    size: int
    words: str
    before: str  # the claim's sentence up to the size (where "In this case" would be)
    sentence: str  # the whole sentence, for the arguments it names
    section: str
    key: str | None
    space: str  # observation, action


def _lines(doc: ds.Doc, version: str | None) -> list[ds.Line]:
    """The prose that speaks of the audited version: not the Version History, not a line that
    names only other versions ("on `v4`", "Ant-v3 or earlier")."""
    out = []
    for ln in doc.prose:
        if in_section(HISTORY, ln):
            continue
        named = ds.versions_named(ln.text)
        if named and version not in named:
            continue
        out.append(ln)
    return out


def _values(mentions: Sequence[ds.ArgMention]) -> dict[str, Any]:
    """Per argument, the one value the docstring says for it (an argument said with two
    different values has none)."""
    said: dict[str, list[Any]] = {}
    for m in mentions:
        if m.has_value:
            said.setdefault(m.name, []).append(m.value)
    return {n: vs[0] for n, vs in said.items() if all(v == vs[0] for v in vs)}


def check_prose_arguments(
    a: Checked,
    report: EnvReport,
    doc: ds.Doc,
    *,
    documented: set[str],
    defaults: Mapping[str, Any] | None,
    version: str | None,
    probe: Probe | None,
    measure: Measure | None,
    later: Sequence[hist.VersionNote] = (),
    other: str | None = None,
) -> None:
    """The arguments the prose names that no Arguments table judges (``documented``), and the
    sizes said under conditions on arguments (see the module docstring). ``other``: why the
    docstring's arguments are another version's (its Arguments table documents ``v5`` where a
    ``v4`` is audited): an argument no signature names is then not judged."""
    lines = _lines(doc, version)
    mentions = [m for ln in lines for m in ds.argument_mentions(ln)]
    values = _values(mentions)
    by_name: dict[str, list[ds.ArgMention]] = {}
    for m in mentions:
        by_name.setdefault(m.name, []).append(m)
    refused: dict[str, int] = {}  # argument → the line of its finding
    section_of = {ln.number: ln.section for ln in doc.lines}
    for name, said in by_name.items():
        if name in documented:
            continue  # the Arguments table's row judges it
        first = said[0]
        if defaults is not None and name in defaults:
            a.checked += 1
            continue
        if other is not None:
            a.not_judged.append(NotJudged(first.line, name, other))
            continue
        if probe is None:
            a.not_judged.append(NotJudged(first.line, name, "no live env to try it on"))
            continue
        value = values.get(name)
        acc = probe(name, value)
        if acc.taken is None:
            a.not_judged.append(NotJudged(first.line, name, acc.by))
            continue
        a.checked += 1
        if acc.taken is False:
            refused[name] = first.line
            lines_of = tuple(dict.fromkeys(m.line for m in said))
            a.find(
                FindingKind.ARGUMENT_UNKNOWN,
                Where(first.line, section_of.get(first.line, "")),
                " … ".join(dict.fromkeys(m.words for m in said)),
                f"the constructor refuses it: gymnasium.make({name}={value!r}) raised {acc.error}",
                space="arguments",
                lines=lines_of if len(lines_of) > 1 else (),
            )
    for claim in _size_claims(report, lines):
        _judge_size(a, report, claim, lines, values, refused, measure, later, other)


def _size_claims(report: EnvReport, lines: list[ds.Line]) -> list[_SizeClaim]:
    """The conditional sizes: ``Box(…)`` of a Box observation and of the action, and "shape
    `(n,)`" of a Box observation or of the Dict key whose bullet it is under."""
    obs = report.observation
    keys = [k.name for k in obs.keys if k.name is not None] if obs is not None else []
    out: list[_SizeClaim] = []
    for space, section in (("observation", OBSERVATION), ("action", ACTION)):
        prose = [ln for ln in lines if in_section(section, ln)]
        text = {ln.number: ln.text for ln in prose}
        if space == "action" or not keys:
            for c in ds.box_claims(prose):
                if c.conditional:
                    before = text[c.line][: text[c.line].find(c.words)]
                    sentence = re.split(r"[.!?]\s", before)[-1]
                    whole = text[c.line]
                    out.append(
                        _SizeClaim(c.line, c.size, c.words, sentence, whole, section, None, space)
                    )
        if space == "action":
            continue
        key: str | None = None
        for ln in prose:
            bullet = _KEY_BULLET.match(ln.text)
            if bullet and bullet.group(1) in keys:
                key = bullet.group(1)
            for c in ds.shape_claims([ln]):
                if not c.conditional or (keys and key is None):
                    continue
                before = c.sentence[: c.sentence.find(c.words)]
                out.append(
                    _SizeClaim(c.line, c.size, c.words, before, c.sentence, section, key, space)
                )
    return out


def _condition(
    claim: _SizeClaim, lines: list[ds.Line], values: Mapping[str, Any]
) -> dict[str, Any] | str:
    """The arguments (with values) a size is said under, or why they cannot be told: those
    its sentence names; for "In this case, …", those of the sentence before it."""
    here = ds.Line(claim.line, claim.sentence, claim.section, claim.section)
    said = ds.argument_mentions(here)
    if not said and re.match(r"\s*in this case\b", claim.before, re.I):
        earlier = [ln for ln in lines if ln.number < claim.line and ln.section == claim.section]
        for ln in reversed(earlier[-2:]):
            said = ds.argument_mentions(ln)
            if said:
                break
    if not said:
        return OTHER_ARGUMENTS
    unknown = [m.name for m in said if not m.has_value and m.name not in values]
    if unknown:
        return f"{OTHER_ARGUMENTS} ({', '.join(unknown)}) with no value said"
    return {m.name: (m.value if m.has_value else values[m.name]) for m in said}


def _judge_size(
    a: Checked,
    report: EnvReport,
    claim: _SizeClaim,
    lines: list[ds.Line],
    values: Mapping[str, Any],
    refused: Mapping[str, int],
    measure: Measure | None,
    later: Sequence[hist.VersionNote],
    other: str | None = None,
) -> None:
    """One conditional size against the env built under its condition's arguments (not
    judged when they cannot be read, are refused, or the env cannot be built)."""
    cond = _condition(claim, lines, values)
    if isinstance(cond, str):
        a.not_judged.append(NotJudged(claim.line, claim.words, cond))
        return
    args = ", ".join(f"{n}={v!r}" for n, v in cond.items())
    bad = [n for n in cond if n in refused]
    if bad:
        why = f"said under {args}; the constructor refuses {bad[0]} (line {refused[bad[0]]})"
        a.not_judged.append(NotJudged(claim.line, claim.words, why))
        return
    if measure is None:
        a.not_judged.append(NotJudged(claim.line, claim.words, f"no live env to build ({args})"))
        return
    got = measure({**dict(report.target.kwargs), **cond})
    if claim.space == "action":
        size = got.action
    else:
        size = None if got.observation is None else got.observation.get(claim.key)
    if size is None and got.refused is not None and other is not None:
        a.not_judged.append(NotJudged(claim.line, claim.words, other))
        return
    if size is None:
        why = got.why or f"the env built with {args} has no {claim.key or claim.space}"
        a.not_judged.append(NotJudged(claim.line, claim.words, f"under {args}: {why}"))
        return
    changed = next((n for n in later if n.observation), None)
    if size != claim.size and changed is not None and claim.space == "observation":
        a.not_judged.append(NotJudged(claim.line, claim.words, hist.cite(changed)))
        return
    a.checked += 1
    if size != claim.size:
        of = f"'s key {claim.key}" if claim.key else ""
        obs = claim.space == "observation"
        a.find(
            FindingKind.OBSERVATION_SIZE if obs else FindingKind.ACTION_SIZE,
            Where(claim.line, claim.section),
            claim.words,
            f"under {args} the {claim.space}{of} has {size} entries",
            key=claim.key,
            space=claim.space,
        )
