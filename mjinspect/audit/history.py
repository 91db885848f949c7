"""A docstring's ``## Version History``, read into what each version changed, so that an older
version audited against a newer version's docstring is judged for *that* version.

Gymnasium's docstrings list ``* vN:`` bullets, each with ``- …`` notes (or one sentence after
the colon). A note's kind is its first verb as those docstrings write it: *Added*, *Removed*,
*Restored*, *Excluded*, *Renamed*, *Replaced*, *Fixed*, *Changed* …; the names it speaks of are
its backquoted identifiers and ``info["key"]`` keys. This module reads; `mjinspect.audit.check`
decides which claims a later version's notes leave unjudged.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from mjinspect.audit import docstring as ds

HISTORY = "Version History"
# "* v5:", "- v4: …", "- v2 & v1: …" (the newest of them)
_VERSION = re.compile(
    r"^\s*[-*]\s+`?v(?P<n>\d+)`?(?:\s*(?:&|,|and)\s*`?v\d+`?)*\s*:\s*(?P<rest>.*)$"
)
_NOTE = re.compile(r"^\s*[-*]\s+(?P<text>.+)$")
_KINDS = (
    "added",
    "removed",
    "restored",
    "excluded",
    "renamed",
    "replaced",
    "fixed",
    "changed",
    "updated",
    "moved",
)
_PRESENT = {"add": "added", "remove": "removed", "restore": "restored", "fix": "fixed"}
_INFO = re.compile(r"""info\[\s*["'](\w+)["']\s*\]""")
_TICKED = re.compile(r"`([A-Za-z_]\w*)(?:=[^`]*)?`")
# a note that changes what the observation holds: it adds or leaves out elements ("from the
# observation space"), or an argument that includes them (include_cfrc_ext_in_observation)
_OBSERVATION = re.compile(
    r"\b(?:from|in|to|into)\s+the\s+(?:default\s+)?observation(?:\s+space)?\b|include_\w+_in_observation"
)


@dataclass(frozen=True)
class VersionNote:
    """One note of the history: the version it is under, its line, its kind and names."""

    version: int
    line: int
    kind: str  # added, removed, restored, excluded, renamed, … ; "other"
    text: str
    names: tuple[str, ...]  # backquoted identifiers (arguments, fields, attributes)
    info_keys: tuple[str, ...]  # info["key"] it names
    observation: bool  # it changes what the observation holds


@dataclass(frozen=True)
class History:
    """The notes of a docstring's Version History, and the version the docstring documents
    (the newest listed)."""

    notes: tuple[VersionNote, ...]

    @property
    def documents(self) -> int | None:
        return max((n.version for n in self.notes), default=None)

    def after(self, version: str | None) -> list[VersionNote]:
        """The notes of versions newer than ``version`` ("v4"): what the docstring says that
        version did not have yet. Empty when the version is unknown or the newest."""
        number = version_number(version)
        if number is None:
            return []
        return [n for n in self.notes if n.version > number]


def version_number(version: str | None) -> int | None:
    m = re.fullmatch(r"v(\d+)", version or "")
    return int(m.group(1)) if m else None


# the same kinds written after their object or in other words, as Gymnasium-Robotics' histories
# do: "info['success'] key added", "inherits all features from it such as the `xml_file`
# argument", "Ant bug fix: …"
_LATE_KINDS = (
    ("added", re.compile(r"\b(?:added|introduced|inherits)\b", re.I)),
    ("removed", re.compile(r"\bremoved\b", re.I)),
    ("fixed", re.compile(r"\bbug\s+fix(?:ed)?\b", re.I)),
)
_SENTENCE = re.compile(r"(?<!e\.g)(?<!i\.e)(?<=[a-z0-9)\]`])\.\s+(?=[A-Za-z])")


def _kind(text: str) -> str:
    first = re.sub(r"^[^A-Za-z]+", "", text).split(" ", 1)[0].lower().rstrip(":,")
    first = _PRESENT.get(first, first)
    if first in _KINDS:
        return first
    return next((kind for kind, said in _LATE_KINDS if said.search(text)), "other")


def _note(version: int, line: int, text: str) -> VersionNote:
    return VersionNote(
        version,
        line,
        _kind(text),
        text,
        tuple(dict.fromkeys(_TICKED.findall(text))),
        tuple(dict.fromkeys(_INFO.findall(text))),
        bool(_OBSERVATION.search(text)),
    )


def read_history(doc: ds.Doc) -> History:
    """The notes under the ``Version History`` heading of ``doc``."""
    notes: list[VersionNote] = []
    version: int | None = None
    for ln in doc.lines:
        if ln.top != HISTORY and ln.section != HISTORY:
            continue
        if m := _VERSION.match(ln.text):
            version = int(m.group("n"))
            # a version's notes on its own line: one note per sentence
            for sentence in _SENTENCE.split(m.group("rest").strip()):
                if sentence.strip():
                    notes.append(_note(version, ln.number, sentence.strip()))
            continue
        if version is None:
            continue
        if m := _NOTE.match(ln.text):
            notes.append(_note(version, ln.number, m.group("text").strip()))
        elif ln.text.strip() and notes and notes[-1].version == version:
            last = notes[-1]  # a note's continuation line
            notes[-1] = _note(version, last.line, f"{last.text} {ln.text.strip()}")
    return History(tuple(notes))


def cite(note: VersionNote) -> str:
    """How a finding left unjudged cites the note that explains it."""
    text = note.text if len(note.text) <= 160 else note.text[:157] + "…"
    return f"the Version History (line {note.line}, v{note.version}) says: {text}"


def naming(notes: list[VersionNote], name: str, kinds: tuple[str, ...]) -> VersionNote | None:
    """The note of one of ``kinds`` that names ``name`` (backquoted or as an info key), the one
    naming it nearest its verb when several do ("Restored the `xml_file` argument" before
    "Added support for … models using the `xml_file` argument")."""
    found = [n for n in notes if n.kind in kinds and (name in n.names or name in n.info_keys)]
    return min(found, key=lambda n: n.text.find(name), default=None)
