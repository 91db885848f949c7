"""The env ids a docstring names: in its ``gym.make('…')`` examples (code blocks included) and in
its prose ("* `AntMaze_BigMaze-v5`", "the id is the default of the environment,
`HandReach-v2`"), each with its docstring line, and what the sentence says the id makes.

What an id is said to make is read with a vocabulary learned from the registry, never typed in:
every string value the installed families' registered specs give to one argument (``reward_type``:
``sparse``/``dense``) is a word for that argument's value when it is written in backquotes or
asterisks before a word of the argument's name ("the `sparse` reward variant … `gym.make('…')`",
"for `dense` reward the id must be modified to … and initialized as follows:" and the code block
after it). Only sentences that speak of making an env (an "id", "initialized", "make(") are read
for it. This module reads; `mjinspect.audit.check.ids` judges against the registry.
"""

from __future__ import annotations

import re
from collections import defaultdict
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from mjinspect.audit import docstring as ds

HISTORY = "Version History"

# an id as Gymnasium spells one, not inside a path or URL ("Gymnasium/MuJoCoAnt-v5/")
_ID = re.compile(r"(?<![\w/.\-])([A-Z][A-Za-z0-9_]*-v\d+)(?![\w/\-])")
_MAKE = re.compile(r"make\(\s*['\"]([A-Z][A-Za-z0-9_]*-v\d+)['\"]")
_SPLIT = re.compile(r"(?<=[.!?])\s+(?=[A-Z`*$])")
_MAKING = re.compile(r"\bid\b|initiali[sz]|make\(", re.I)
_BULLET = re.compile(r"^([-*]|\d+\.)\s+")


@dataclass(frozen=True)
class IdClaim:
    """One env id the docstring names, where, and what its sentence says it makes."""

    id: str
    line: int
    section: str
    words: str  # the sentence, or the code line, it stands in
    code: bool  # in a code block's gym.make call
    history: bool  # under the Version History heading
    said: tuple[str, Any] | None = None  # (argument, value) the sentence says the id makes


def vocabulary(specs: Mapping[str, Mapping[str, Any]]) -> dict[str, str]:
    """Each string value registered specs give to exactly one argument, with that argument
    (``{'sparse': 'reward_type', 'dense': 'reward_type', …}``), from ``specs`` (id → kwargs);
    arguments with a single value are left out (they name no variant)."""
    values: dict[str, set[str]] = defaultdict(set)
    for kwargs in specs.values():
        for name, value in kwargs.items():
            if isinstance(value, str) and not isinstance(value, bool):
                values[name].add(value)
    owners: dict[str, set[str]] = defaultdict(set)
    for name, vals in values.items():
        if len(vals) > 1:
            for v in vals:
                owners[v].add(name)
    return {v: next(iter(ns)) for v, ns in owners.items() if len(ns) == 1}


def _variant_re(words: Mapping[str, str]) -> re.Pattern[str] | None:
    if not words:
        return None
    alts = "|".join(sorted((re.escape(w) for w in words), key=len, reverse=True))
    return re.compile(rf"[`*](?P<v>{alts})[`*]\s+(?P<after>(?:\w+\s+){{0,2}}\w+)")


def _mentions(text: str, words: Mapping[str, str], rx: re.Pattern[str] | None) -> list:
    """(offset, argument, value) of each variant word said of its argument in ``text``."""
    if rx is None:
        return []
    out = []
    for m in rx.finditer(text):
        name = words[m.group("v")]
        parts = set(name.lower().split("_"))
        if parts & set(m.group("after").lower().split()):
            out.append((m.start(), name, m.group("v")))
    return out


def _said_at(mentions: list, offset: int) -> tuple[str, Any] | None:
    before = [m for m in mentions if m[0] < offset]
    return (before[-1][1], before[-1][2]) if before else None


@dataclass
class _Para:
    lines: list[tuple[int, str]]
    section: str
    top: str


def _blocks(raw: str, doc: ds.Doc) -> Iterable[tuple[str, _Para]]:
    """The docstring's prose paragraphs and code blocks, in order, with their lines."""
    by_number = {ln.number: ln for ln in doc.lines}
    section = top = ""
    fenced = False
    current: _Para | None = None
    for number, text in enumerate(raw.expandtabs().splitlines(), start=1):
        stripped = text.strip()
        if number in by_number:
            section, top = by_number[number].section, by_number[number].top
        if stripped.startswith("```"):
            if current is not None:
                yield ("code" if fenced else "prose"), current
            current = None
            fenced = not fenced
            if fenced:
                current = _Para([], section, top)
            continue
        if fenced:
            assert current is not None
            current.lines.append((number, stripped))
            continue
        new = not stripped or stripped.startswith(("#", "|")) or _BULLET.match(stripped)
        if new and current is not None:
            yield "prose", current
            current = None
        if stripped and not stripped.startswith(("#", "|")):
            if current is None:
                current = _Para([], section, top)
            current.lines.append((number, stripped))
    if current is not None:
        yield ("code" if fenced else "prose"), current


def read_ids(raw: str, doc: ds.Doc, words: Mapping[str, str]) -> list[IdClaim]:
    """Every env id ``raw`` (read as ``doc``) names, in docstring order, with what its sentence
    says it makes in the variant vocabulary ``words`` (`vocabulary`)."""
    rx = _variant_re(words)
    out: list[IdClaim] = []
    intro: tuple[str, Any] | None = None  # what the sentence before a code block says it makes
    for kind, para in _blocks(raw, doc):
        history = HISTORY in (para.section, para.top)
        if kind == "code":
            for number, text in para.lines:
                for m in _MAKE.finditer(text):
                    claim = IdClaim(m.group(1), number, para.section, text, True, history, intro)
                    out.append(claim)
            intro = None
            continue
        text, starts = "", []
        for number, line in para.lines:
            starts.append((len(text) + (1 if text else 0), number))
            text = f"{text} {line}" if text else line
        last = ""
        at = 0
        for piece in _SPLIT.split(text):
            offset = text.index(piece, at)
            at = offset + len(piece)
            making = bool(_MAKING.search(piece))
            mentions = _mentions(piece, words, rx) if making else []
            for m in _ID.finditer(piece):
                line = max(n for o, n in starts if o <= offset + m.start())
                said = _said_at(mentions, m.start())
                words_ = piece if len(piece) <= 240 else piece[:237] + "…"
                out.append(IdClaim(m.group(1), line, para.section, words_, False, history, said))
            last = piece
        ends = last.rstrip().endswith(":") and bool(_MAKING.search(last))
        intro = _said_at(_mentions(last, words, rx), len(last)) if ends else None
    return out
