"""Reading an env's documentation: the class docstring Gymnasium's and Gymnasium-Robotics'
documentation pages are generated from.

Those docstrings are Markdown (MyST): ``## Section`` headings, pipe tables (``| Num | … |``) and
prose. This module splits one into sections, tables and sentences, each with its line in the
docstring (1-based lines of ``cls.__doc__``), and reads what a table cell claims (an index, a
name, a unit, a default value). It judges nothing: `mjinspect.audit.check` holds the claims
against a report. A cell it cannot read is returned as unreadable, never guessed.
"""

from __future__ import annotations

import ast
import math
import re
from dataclasses import dataclass
from typing import Any

_HEADING = re.compile(r"^\s*(#{1,6})\s+(.*?)\s*#*\s*$")
_SEPARATOR = re.compile(r"^:?-{3,}:?$")


def is_heading(text: str) -> bool:
    """Whether a docstring line is a Markdown heading (``## Rewards``): where a section starts,
    which the readers of a section's paragraphs skip."""
    return _HEADING.match(text) is not None


@dataclass(frozen=True)
class Line:
    """One line of the docstring, dedented, with its 1-based line number and section."""

    number: int
    text: str
    section: str  # the innermost heading above it ("" before the first)
    top: str  # the ``##`` heading above it (Observation Space, Arguments …)


@dataclass(frozen=True)
class TableRow:
    line: int
    cells: tuple[str, ...]
    text: str  # the row as written


@dataclass(frozen=True)
class Table:
    """A pipe table: its header cells, its rows and the prose just above it (``context``)."""

    line: int  # of the header row
    section: str
    top: str
    header: tuple[str, ...]
    rows: tuple[TableRow, ...]
    context: str  # the prose between the previous table or heading and this table
    malformed: tuple[TableRow, ...] = ()  # rows whose cell count is not the header's


@dataclass(frozen=True)
class Doc:
    """A docstring read into lines and tables."""

    lines: tuple[Line, ...]
    tables: tuple[Table, ...]

    def text_of(self, top: str) -> list[Line]:
        """The prose lines (not table rows, not code) under the ``##`` section ``top``."""
        return [ln for ln in self.prose if ln.top == top]

    @property
    def prose(self) -> list[Line]:
        return [ln for ln in self.lines if not ln.text.lstrip().startswith("|")]


def split_cells(row: str) -> tuple[str, ...]:
    """The cells of a pipe-table row; ``\\|`` is a literal bar."""
    text = row.strip()
    if text.startswith("|"):
        text = text[1:]
    if text.endswith("|") and not text.endswith("\\|"):
        text = text[:-1]
    cells, current, i = [], [], 0
    while i < len(text):
        if text[i] == "\\" and i + 1 < len(text) and text[i + 1] == "|":
            current.append("|")
            i += 2
            continue
        if text[i] == "|":
            cells.append("".join(current).strip())
            current = []
        else:
            current.append(text[i])
        i += 1
    cells.append("".join(current).strip())
    return tuple(cells)


def _is_separator(cells: tuple[str, ...]) -> bool:
    return bool(cells) and all(_SEPARATOR.match(c.replace(" ", "")) for c in cells)


def read_doc(doc: str) -> Doc:
    """Split a docstring into lines (with their sections) and pipe tables."""
    raw = doc.expandtabs().splitlines()
    indents = [len(s) - len(s.lstrip()) for s in raw if s.strip()]
    cut = min(indents[1:] or indents or [0]) if len(indents) > 1 else (indents or [0])[0]
    lines: list[Line] = []
    section = top = ""
    fenced = False
    for number, text in enumerate(raw, start=1):
        body = text[cut:] if text[:cut].strip() == "" else text.lstrip()
        if body.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if fenced:
            continue
        heading = _HEADING.match(body)
        if heading:
            section = heading.group(2).strip()
            if len(heading.group(1)) <= 2:
                top = section
            lines.append(Line(number, body, section, top))
            continue
        lines.append(Line(number, body, section, top))
    tables = []
    i = 0
    context: list[str] = []
    while i < len(lines):
        ln = lines[i]
        stripped = ln.text.strip()
        if _HEADING.match(ln.text):
            context = []
            i += 1
            continue
        if not stripped.startswith("|"):
            if stripped:
                context.append(stripped)
            i += 1
            continue
        block = []
        while i < len(lines) and lines[i].text.strip().startswith("|"):
            block.append(lines[i])
            i += 1
        header = split_cells(block[0].text)
        body_rows = block[1:]
        if body_rows and _is_separator(split_cells(body_rows[0].text)):
            body_rows = body_rows[1:]
        rows, malformed = [], []
        for b in body_rows:
            cells = split_cells(b.text)
            row = TableRow(b.number, cells, b.text.strip())
            (rows if len(cells) == len(header) else malformed).append(row)
        tables.append(
            Table(
                block[0].number,
                block[0].section,
                block[0].top,
                header,
                tuple(rows),
                " ".join(context),
                tuple(malformed),
            )
        )
        context = []
    return Doc(tuple(lines), tuple(tables))


# --------------------------------------------------------------------------- cells


_NUM = re.compile(r"^(\d+)$")
_RANGE = re.compile(r"^(\d+)\s*(?:-|–|to|\.\.|:)\s*(\d+)$")
_NO_NAME = {"", "-", "—", "na", "n/a", "none"}
_IDENT = r"[A-Za-z_][\w:.\-/]*"
_NAME = re.compile(
    rf"^(?:(?P<fn>sin|cos)\(\s*(?P<fname>{_IDENT})\s*\)|(?P<name>{_IDENT}))"
    rf"(?:\s*\((?P<paren>[^()]*)\))?$"
)
_UNIT_CELL = re.compile(r"^(?P<kind>[A-Za-z][A-Za-z \-]*?)\s*\((?P<unit>[^()]+)\)$")
UNITS = {
    "m": "m",
    "rad": "rad",
    "m/s": "m/s",
    "rad/s": "rad/s",
    "n": "N",
    "n m": "N·m",
    "nm": "N·m",
    "n·m": "N·m",
    "n*m": "N·m",
    "kg": "kg",
    "unitless": "unitless",
    "dimensionless": "unitless",
}
KINDS = {
    "position": "position",
    "coordinate": "position",
    "angle": "position",
    "velocity": "velocity",
    "angular velocity": "velocity",
    "linear velocity": "velocity",
    "force": "force",
    "torque": "torque",
    "unitless": None,
}


def parse_index(cell: str) -> tuple[int, ...] | str | None:
    """A ``Num`` cell: its indices, ``"excluded"``, or None when it is not readable."""
    text = cell.strip().strip("`*").strip()
    if text.lower() == "excluded":
        return "excluded"
    if m := _NUM.match(text):
        return (int(m.group(1)),)
    if (m := _RANGE.match(text)) and int(m.group(1)) <= int(m.group(2)):
        return tuple(range(int(m.group(1)), int(m.group(2)) + 1))
    return None


@dataclass(frozen=True)
class NameCell:
    """What a name cell says: a name, an optional parenthesised second name (a body, a joint)
    and a function applied (``cos(joint0)``)."""

    name: str | None
    paren: str | None  # a second identifier in parentheses; None if absent or prose
    function: str | None  # sin, cos


def parse_name(cell: str) -> NameCell | None:
    """A name cell; ``NameCell(None, None, None)`` when it names nothing (NA, -), None when it
    is not readable."""
    text = cell.replace("`", "").replace("*", "").strip()
    if text.lower() in _NO_NAME:
        return NameCell(None, None, None)
    m = _NAME.match(text)
    if not m:
        return None
    paren = (m.group("paren") or "").strip() or None
    if paren is not None and not re.fullmatch(_IDENT, paren):
        paren = None  # prose in parentheses, "(in right_thigh)": not a name
    if m.group("fn"):
        return NameCell(m.group("fname"), paren, m.group("fn"))
    return NameCell(m.group("name"), paren, None)


@dataclass(frozen=True)
class UnitCell:
    kind: str | None  # position, velocity, force, torque; None: not said
    unit: str | None  # normalised: m, rad, m/s, rad/s, N, N·m, unitless
    words: str


def parse_unit(cell: str) -> UnitCell | None:
    """A ``Type (Unit)`` or ``Unit`` cell, or None when it is not readable."""
    text = " ".join(cell.replace("`", "").split())
    low = text.lower()
    if low in UNITS:
        return UnitCell(None, UNITS[low], text)
    m = _UNIT_CELL.match(text)
    if m:
        kind = m.group("kind").strip().lower()
        unit = m.group("unit").strip().lower()
        if kind in KINDS and unit in UNITS:
            return UnitCell(KINDS[kind], UNITS[unit], text)
    if low in KINDS:
        return UnitCell(KINDS[low], None, text)
    return None


def parse_number(cell: str) -> float | None:
    """A Min/Max cell: a number or ±inf; None when it is not one."""
    text = cell.replace("`", "").replace("$", "").strip().lower().replace("∞", "inf")
    text = re.sub(r"\s*\((?:m|rad|n|n m)\)$", "", text)
    try:
        return float(text)
    except ValueError:
        return None


def _evaluate(node: ast.AST) -> Any:
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, (ast.Tuple, ast.List)):
        values = [_evaluate(e) for e in node.elts]
        return tuple(values) if isinstance(node, ast.Tuple) else values
    if isinstance(node, ast.Dict):
        return {_evaluate(k): _evaluate(v) for k, v in zip(node.keys, node.values, strict=True)}
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = _evaluate(node.operand)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return -value if isinstance(node.op, ast.USub) else value
    if (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id == "float"
        and len(node.args) == 1
        and not node.keywords
    ):
        value = _evaluate(node.args[0])
        if isinstance(value, str) and value.strip().lower() in ("inf", "-inf", "nan", "+inf"):
            return float(value)
    if (
        isinstance(node, ast.Attribute)
        and node.attr == "inf"
        and isinstance(node.value, ast.Name)
        and node.value.id in ("np", "numpy", "math")
    ):
        return math.inf
    raise ValueError(f"not a literal: {ast.dump(node)}")


def parse_default(cell: str) -> tuple[bool, Any]:
    """A ``Default`` cell's value: the first backquoted Python literal (``float("inf")`` and
    ``np.inf`` allowed). Returns ``(True, value)`` or ``(False, None)`` when it is not one."""
    m = re.search(r"`([^`]+)`", cell)
    text = m.group(1) if m else cell.strip()
    try:
        return True, _evaluate(ast.parse(text.strip(), mode="eval").body)
    except (SyntaxError, ValueError, TypeError, RecursionError):
        return False, None


_ARG_NAME = re.compile(r"^`(?P<name>[A-Za-z_]\w*)`(?P<rest>.*)$")
_ONLY = re.compile(r"\(`?(v\d+)`?\s+only\)")


def parse_argument(cell: str) -> tuple[str, tuple[str, ...]] | None:
    """A ``Parameter`` cell: the name and the versions it is marked for (``(`v4` only)``)."""
    text = cell.strip()
    m = _ARG_NAME.match(text) or re.match(r"^(?P<name>[A-Za-z_]\w*)(?P<rest>.*)$", text)
    if not m:
        return None
    rest = m.group("rest").strip()
    only = tuple(_ONLY.findall(rest))
    if rest and not only:
        return None
    return m.group("name"), only


# --------------------------------------------------------------------------- prose claims

_BOX = re.compile(r"`?Box\((?P<args>[^`]*?)\((?P<shape>\d+(?:\s*,\s*\d+)*),?\)(?P<tail>[^`]*?)\)`?")
_CONDITIONAL = re.compile(r"\b(in this case|if|when|unless|otherwise)\b", re.I)
_PART = re.compile(r"^\s*[-*]\s+\*(?P<label>[^*]+?)\s+\((?P<n>\d+)\s+elements?[^)]*\)\s*:?\*")
_INFO_KEY = re.compile(r"""info\[\s*["'](\w+)["']\s*\]""")
_QUOTED_KEY = re.compile(r"""`["'](\w+)["']`""")


@dataclass(frozen=True)
class BoxClaim:
    line: int
    size: int
    low: float | None
    high: float | None
    words: str
    conditional: bool


def box_claims(lines: list[Line]) -> list[BoxClaim]:
    """Every ``Box(low, high, (n,), dtype)`` the lines name, and whether its sentence is
    conditional ("In this case …", "if …")."""
    out = []
    for ln in lines:
        for m in _BOX.finditer(ln.text):
            shape = [int(s) for s in m.group("shape").split(",")]
            if len(shape) != 1:
                continue
            bounds = [b.strip() for b in m.group("args").split(",") if b.strip()]
            low = parse_number(bounds[0]) if len(bounds) >= 1 else None
            high = parse_number(bounds[1]) if len(bounds) >= 2 else None
            sentence = ln.text[: m.start()]
            sentence = re.split(r"[.!?]\s", sentence)[-1]
            out.append(
                BoxClaim(
                    ln.number,
                    shape[0],
                    low,
                    high,
                    m.group(0).strip("`"),
                    bool(_CONDITIONAL.search(sentence)),
                )
            )
    return out


@dataclass(frozen=True)
class PartClaim:
    """A bullet ``- *qpos (13 elements by default):* …`` and the text that follows it."""

    line: int
    label: str  # qpos, cos(qpos), cfrc_ext …
    size: int
    words: str
    text: str  # the bullet with its continuation lines


def part_claims(lines: list[Line]) -> list[PartClaim]:
    """The parts a bulleted list names, each with its element count and its whole text."""
    found: list[tuple[Line, re.Match[str], list[str]]] = []
    open_part = False
    for ln in lines:
        m = _PART.match(ln.text)
        if m:
            found.append((ln, m, [ln.text.strip()]))
            open_part = True
        elif open_part and ln.text.strip() and not ln.text.lstrip().startswith(("-", "*", "#")):
            found[-1][2].append(ln.text.strip())
        else:
            open_part = False
    return [
        PartClaim(
            ln.number,
            m.group("label").strip(),
            int(m.group("n")),
            m.group(0).strip(),
            " ".join(text),
        )
        for ln, m, text in found
    ]


@dataclass(frozen=True)
class InfoClaim:
    line: int
    key: str
    words: str


def info_claims(lines: list[Line]) -> list[InfoClaim]:
    """Keys the prose says ``info`` holds: ``info["key"]``, or a quoted key in a sentence about
    `` `info` ``."""
    out = []
    for ln in lines:
        keys = _INFO_KEY.findall(ln.text)
        if "`info`" in ln.text or "info[" in ln.text:
            keys += _QUOTED_KEY.findall(ln.text)
        for key in dict.fromkeys(keys):
            out.append(InfoClaim(ln.number, key, ln.text.strip()))
    return out


# --------------------------------------------------------------------------- arguments in prose

_ARG = r"(?P<name>[a-z_][a-z0-9]*_\w*|[a-z]+_?[a-z0-9]*)"
# `name=value`, `name == value`, `name is True`
_ARG_VALUE = re.compile(rf"`{_ARG}\s*(?:==|=|\s+is\s+)\s*(?P<value>[^`]+?)\s*`")
# the `name` argument(s) … (set to `value`); argument `name` (is set to `value`)
_ARG_WORD = re.compile(
    rf"`{_ARG}`\s+(?:argument|parameter|kwarg)s?\b"
    rf"|\b(?:argument|parameter|kwarg)\s+`{_ARG.replace('name', 'name2')}`"
)
_SET_TO = re.compile(r"^(?:\s+argument)?\s+(?:is\s+)?set\s+to\s+`(?P<value>[^`]+)`")
_NAMED_SET_TO = re.compile(rf"`{_ARG}`\s+is\s+set\s+to\s+`(?P<value>[^`]+)`")
# what makes a `name=value` an argument of the constructor, not a constant of the prose
_ARG_CONTEXT = re.compile(
    r"\b(?:argument|parameter|passing|pass|construct\w*|initiali[sz]\w*|if|when|unless|"
    r"regardless|set to)\b",
    re.I,
)
_VERSION_WORD = re.compile(r"\bv(\d+)\b")
_SHAPE = re.compile(r"shape(?:\s+will\s+be|\s+of|\s+is)?\s+`\(\s*(?P<n>\d+)\s*,?\s*\)`")


@dataclass(frozen=True)
class ArgMention:
    """A constructor argument the prose names: ``name``, the value it says (``has_value``) and
    the line it is on."""

    line: int
    name: str
    has_value: bool
    value: Any
    words: str  # the line, stripped


def _literal(text: str) -> tuple[bool, Any]:
    ok, value = parse_default(f"`{text}`")
    return (ok, value) if ok else (False, None)


def argument_mentions(line: Line) -> list[ArgMention]:
    """The constructor arguments one prose line names (`` `name=value` ``, "the `name`
    argument", "argument `name` is set to `True`"), each with the value it says, if any. A
    ``name=value`` counts only in a sentence about arguments or a condition ("passing …",
    "if …"), and only when ``value`` is a Python literal (never ``dt = 0.002 s``); a line about
    ``reset()`` (its ``options``) names none."""
    text = line.text
    if "reset(" in text:
        return []
    out: dict[str, ArgMention] = {}
    words = text.strip()

    def add(name: str, has: bool, value: Any) -> None:
        if name not in out or (has and not out[name].has_value):
            out[name] = ArgMention(line.number, name, has, value, words)

    if _ARG_CONTEXT.search(text):
        for m in _ARG_VALUE.finditer(text):
            ok, value = _literal(m.group("value"))
            if ok:
                add(m.group("name"), True, value)
    for m in _NAMED_SET_TO.finditer(text):
        ok, value = _literal(m.group("value"))
        add(m.group("name"), ok, value)
    for m in _ARG_WORD.finditer(text):
        name = m.group("name") or m.group("name2")
        after = _SET_TO.match(text[m.end() :])
        ok, value = _literal(after.group("value")) if after else (False, None)
        add(name, ok, value)
    return list(out.values())


def versions_named(text: str) -> set[str]:
    """The versions a line names (``v4``, "Ant-v3")."""
    return {f"v{n}" for n in _VERSION_WORD.findall(text)}


@dataclass(frozen=True)
class ShapeClaim:
    """A size said in prose as "shape `(111,)`", with the sentence it is in."""

    line: int
    size: int
    words: str
    sentence: str
    conditional: bool


def shape_claims(lines: list[Line]) -> list[ShapeClaim]:
    """Every "shape `(n,)`" the lines name, with its whole sentence (a condition may follow
    the size: "shape `(111,)` if … `use_contact_forces` …") and whether that is conditional."""
    out = []
    for ln in lines:
        for m in _SHAPE.finditer(ln.text):
            start = max((b.end() for b in re.finditer(r"[.!?]\s", ln.text[: m.start()])), default=0)
            end = re.search(r"[.!?](?:\s|$)", ln.text[m.end() :])
            stop = m.end() + end.start() if end else len(ln.text)
            sentence = ln.text[start:stop]
            out.append(
                ShapeClaim(
                    ln.number,
                    int(m.group("n")),
                    m.group(0),
                    sentence.strip(),
                    bool(_CONDITIONAL.search(sentence)),
                )
            )
    return out
