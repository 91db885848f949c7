"""Numbers an env's docstring states in prose outside its tables and its reward section: the
episode's step limit, whether and when it terminates, the reset distribution of the state, and
argument defaults written in a sentence.

The phrasings are those of the installed families' docstrings (Gymnasium's v5 MuJoCo tasks;
Gymnasium-Robotics' Adroit, Maze, Fetch, Shadow Hand and Kitchen):

- steps: "The default duration of an episode is 1000 timesteps", "`max_episode_steps` which by
  default is set to 200 timesteps", "… the `max_episode_steps` argument … The default value is
  50", "truncated at 50 steps", "the episode length is greater than 1000";
- never: "The Half Cheetah never terminates", "The episode is never `terminated` since …";
- condition: any other sentence of an episode-end section that says when it terminates
  ("terminated when the Euclidean distance to the goal is less or equal to 0.5"; a distance
  threshold is read as ``threshold``);
- reset: "The initial position state is $[0, 1.25, …] + \\mathcal{U}_{[-reset\\_noise\\_scale
  \\times I_{6}, reset\\_noise\\_scale \\times I_{6}]}$", "… velocity state is
  $\\mathcal{N}(0_{14}, reset\\_noise\\_scale^2 \\times I_{14})$", or a number in place of the
  argument; a sentence said "of the Pusher arm" covers part of the state (``part``);
- default: "the `healthy_z_range` argument (default is $[0.2, 1.0]$)", "(default: 0.5)", "by
  default True", "`terminate_when_unhealthy is True` (the default)".

Each claim keeps the docstring line its number stands on and whether its sentence is said of
another setting ("If `continuing_task` is True …": ``conditional`` names the setting). This module
reads; `mjinspect.audit.check.prose` judges.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

from mjinspect.audit import docstring as ds

# the sections whose prose is read (a heading containing one of these, lower case); the reward
# section is another reader's
SECTIONS = ("starting state", "episode end", "termination", "truncation", "arguments", "reset")
STEPS = "max_episode_steps"


@dataclass(frozen=True)
class ProseClaim:
    """One number (or fact) a sentence states.

    ``kind``: ``steps`` (``value`` the step limit), ``never`` (the episode never terminates),
    ``condition`` (when it terminates; ``value`` a distance threshold when one is stated, with
    ``inclusive`` for "less or equal"), ``reset`` (``field`` qpos/qvel, ``dist`` uniform/normal,
    ``value`` the half-width or standard deviation, or None when it is ``name``'s value,
    ``size`` the stated element count, ``part`` the part of the state it is said of) or
    ``default`` (``name``'s default is ``value``).
    """

    kind: str
    line: int
    section: str
    words: str
    value: Any = None
    name: str | None = None
    conditional: str | None = None  # the setting the sentence is said of ("" when unnamed)
    field: str | None = None
    dist: str | None = None
    size: int | None = None
    part: str | None = None
    inclusive: bool | None = None
    names: tuple[str, ...] = ()  # a condition's: backquoted names in it, then before it


@dataclass(frozen=True)
class Sentence:
    """One sentence of a prose paragraph the audit reads, with the docstring line each of its
    characters stands on (`line_at`)."""

    text: str
    starts: tuple[tuple[int, int], ...]  # (offset in text, docstring line) of each line
    section: str
    previous: str  # the sentence before it in its paragraph
    before: str = ""  # its paragraph's text before it

    def line_at(self, offset: int) -> int:
        line = self.starts[0][1]
        for at, number in self.starts:
            if at <= offset:
                line = number
        return line


def _read_section(line: ds.Line) -> bool:
    names = f"{line.top} / {line.section}".lower()
    return any(s in names for s in SECTIONS) and "reward" not in line.section.lower()


def _paragraphs(doc: ds.Doc) -> list[list[ds.Line]]:
    out: list[list[ds.Line]] = []
    current: list[ds.Line] = []
    last = None
    for ln in doc.prose:
        text = ln.text.strip()
        bullet = re.match(r"^([-*]|\d+\.)\s*", text)
        if (
            not text
            or not _read_section(ln)
            or text.startswith("#")
            or bullet
            or (last is not None and ln.number != last + 1)
        ):
            if current:
                out.append(current)
            current = []
        if text and _read_section(ln) and not text.startswith("#"):
            current.append(ln)
        last = ln.number
    if current:
        out.append(current)
    return out


_SPLIT = re.compile(r"(?<=[.!?])\s+(?=[A-Z`*$])")


def sentences(doc: ds.Doc) -> list[Sentence]:
    """Every sentence of the paragraphs of the sections read (`SECTIONS`, not a reward
    section's), in docstring order: each knows its lines, its section, the sentence before it
    and its paragraph's text before it — what `read_prose` and
    `mjinspect.audit.placement.read_placements` read claims from."""
    out: list[Sentence] = []
    for para in _paragraphs(doc):
        text, starts = "", []
        for ln in para:
            if text:
                text += " "
            starts.append((len(text), ln.number))
            text += ln.text.strip()
        previous = ""
        at = 0
        for piece in _SPLIT.split(text):
            offset = text.index(piece, at)
            at = offset + len(piece)
            inner = tuple((o - offset, n) for o, n in starts if o < offset + len(piece))
            out.append(Sentence(piece, inner, para[0].section, previous, text[:offset]))
            previous = piece
    return out


_TICK = re.compile(r"`([A-Za-z_]\w*)(?:\s*(?:=|is)\s*[^`]*)?`")
_COND = re.compile(r"^(?:if|in this case|when|unless|otherwise)\b|\b(?:if|unless)\s+`", re.I)


def _conditional(s: Sentence, subject: str | None = None) -> str | None:
    """The setting ``s`` is said of: a sentence beginning "If …"/"In this case …", or with an
    "if `…`" clause; None when it holds under the defaults."""
    text = s.text.strip()
    m = _COND.search(text)
    if not m:
        return None
    if text.lower().startswith("in this case"):
        names = _TICK.findall(s.previous)
    else:
        names = _TICK.findall(text[m.start() :])
    names = [n for n in names if n != subject and n not in ("terminated", "truncated")]
    return names[0] if names else ""


_STEPS_RE = (
    re.compile(r"default duration of an episode is (\d+)\s*(?:time)?steps", re.I),
    re.compile(r"max_episode_steps`?\s+which by default is set to (\d+)", re.I),
    re.compile(r"truncated (?:at|after) (\d+)\s*(?:time)?steps", re.I),
    re.compile(r"episode length is greater than (\d+)", re.I),
)
_NEVER = re.compile(r"\bnever\s+`?terminat(?:es|ed|e)\b`?", re.I)
_TERMINATES = re.compile(r"\bterminat(?:es|ed|e)\b|\bterminated`", re.I)
_THRESHOLD = re.compile(
    r"terminated when the (?:Euclidean )?distanc\w* to the (?:goal|target) is "
    r"(?P<op>less or equal to|less than or equal to|less than|lower than)\s*`?(?P<v>\d+(?:\.\d+)?)",
    re.I,
)
_DEFAULT = re.compile(
    r"\((?:the )?default(?: is| to|:)?\s*(?P<v>[^()]*?(?:\([^()]*\)[^()]*?)*)\)"
    r"|\bdefault value is\s+(?P<v2>[^\s,;]+)"
    r"|\bby default\s+(?P<v3>True|False)\b",
    re.I,
)
_SUBJECT = {"position": "qpos", "velocity": "qvel"}
_RESET = re.compile(
    r"initial (?P<what>position|velocity) state(?: of (?:the )?(?P<part>[\w ]+?))? is\s*"
    r"\$(?P<math>[^$]+)\$"
)
_TIMES = r"(?:\\times|\s+imes)"  # "\times" a non-raw docstring turned into a tab and "imes"
_SCALE = r"(?P<s>reset\\?_noise\\?_scale|\d+(?:\.\d+)?)"
_UNIFORM = re.compile(
    r"\\mathcal\{U\}_\{\[\s*-\s*" + _SCALE + r"\s*" + _TIMES + r"\s*[I1]_\{?(?P<n>\d+)\}?\s*,"
)
_NORMAL = re.compile(
    r"\\mathcal\{N\}\(\s*0_\{?(?P<n>\d+)\}?\s*,\s*" + _SCALE + r"\^2\s*" + _TIMES + r"\s*I_"
)


def _value(text: str) -> tuple[bool, Any]:
    """A default as written in prose: a literal, ``$[0.7, +\\infty]$``, True/False."""
    t = text.strip().strip("$`").strip()
    t = t.replace("\\infty", "inf").replace("+inf", "inf").replace("\\", "")
    t = re.sub(r"(?<![\w.])inf\b", "1e999", t)
    if not t:
        return False, None
    ok, value = ds.parse_default(t)
    if ok and isinstance(value, list):
        value = [math.inf if v == 1e999 else v for v in value]
    return ok, value


def read_prose(doc: ds.Doc) -> list[ProseClaim]:
    """Every claim of the sections read (`SECTIONS`), in docstring order."""
    out: list[ProseClaim] = []
    for s in sentences(doc):
        out.extend(_claims_of(s))
    out.sort(key=lambda c: c.line)
    return out


def _claims_of(s: Sentence) -> list[ProseClaim]:
    text = s.text
    out: list[ProseClaim] = []
    said = set()
    for rx in _STEPS_RE:
        for m in rx.finditer(text):
            out.append(_claim(s, "steps", m.start(1), value=int(m.group(1)), name=STEPS))
            said.add(m.start(1))
    for m in _DEFAULT.finditer(text):
        raw = m.group("v") if m.group("v") is not None else (m.group("v2") or m.group("v3"))
        at = m.start()
        if any(at <= x <= m.end() + 40 for x in said):
            continue
        names = _TICK.findall(text[:at]) or _TICK.findall(s.previous)
        if not names:
            continue
        name = names[-1]
        if raw is None or not raw.strip():  # "`terminate_when_unhealthy is True` (the default)"
            held = re.search(rf"`{name}\s*(?:is|=)\s*(True|False)`", text[:at])
            if not held:
                continue
            raw = held.group(1)
        ok, value = _value(raw.rstrip("."))
        if not ok:
            continue
        kind = "steps" if name == STEPS else "default"
        if kind == "steps" and not isinstance(value, int):
            continue
        cond = _conditional(s, name)
        out.append(_claim(s, kind, m.start(), value=value, name=name, conditional=cond))
    for m in _RESET.finditer(text):
        out.extend(_resets(s, m))
    if _NEVER.search(text):
        m = _NEVER.search(text)
        out.append(_claim(s, "never", m.start(), conditional=_conditional(s)))
    elif _TERMINATES.search(text) and _episode_end(s) and not out:
        m = _THRESHOLD.search(text)
        value = float(m.group("v")) if m else None
        inclusive = None if m is None else "equal" in m.group("op").lower()
        at = m.start("v") if m else 0
        names = tuple(dict.fromkeys(_TICK.findall(text) + _TICK.findall(s.before)[::-1]))
        cond = _conditional(s)
        out.append(
            _claim(
                s, "condition", at, value=value, conditional=cond, inclusive=inclusive, names=names
            )
        )
    return out


def _episode_end(s: Sentence) -> bool:
    return any(w in s.section.lower() for w in ("episode", "termination", "truncation"))


def _resets(s: Sentence, m: re.Match[str]) -> list[ProseClaim]:
    field = _SUBJECT[m.group("what")]
    part = m.group("part")
    math_text = m.group("math")
    out = []
    for dist, rx in (("uniform", _UNIFORM), ("normal", _NORMAL)):
        for d in rx.finditer(math_text):
            scale = d.group("s")
            named = "noise" in scale
            out.append(
                _claim(
                    s,
                    "reset",
                    m.start(),
                    value=None if named else float(scale),
                    name="reset_noise_scale" if named else None,
                    field=field,
                    dist=dist,
                    size=int(d.group("n")),
                    part=part.strip() if part else None,
                )
            )
    if not out:  # a distribution this reader does not know ($0_{6}$, a sphere …)
        out.append(_claim(s, "reset", m.start(), field=field, part=part))
    return out


def _claim(s: Sentence, kind: str, offset: int, **kw: Any) -> ProseClaim:
    words = s.text if len(s.text) <= 240 else s.text[:237] + "…"
    return ProseClaim(kind, s.line_at(offset), s.section, words, **kw)
