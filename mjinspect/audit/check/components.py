"""What an observation table row says of one component of a vector, and which elements a row
of differences names, against the layout (`mjinspect.introspect.report.ObsRow`):

- the axis a row names ("in the x direction", "with respect to the x axis", "x-coordinate …",
  "along the x axis") against the Cartesian component the layout gives its index (``x``,
  ``lin_x``, ``ang_x``, or the one component every term of a ``linear`` row shares); an Euler
  angle's axis depends on its convention and is not read;
- the quaternion component a row names ("w-orientation of the torso", "x component of the
  quaternion orientation", "Kettle's x quaternion rotation") against the layout's ``qw`` …
  ``qz``: one claim per block of rows on one joint, whose documented order is held against
  MuJoCo's (w, x, y, z);
- a name cell that lists several elements ("Object,target") against the operands of the
  index's difference (``field[entity] - minus``) or linear combination.

The phrasings are those of the installed families' docstrings (Gymnasium's v5 tasks; Adroit,
Maze, Fetch, Shadow Hand, Kitchen).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

from mjinspect.audit import docstring as ds
from mjinspect.audit.check.common import QUATERNION, Checked, Where, name_columns, span_text
from mjinspect.audit.result import FindingKind, NotJudged
from mjinspect.introspect.report import ObsRow, Transform

_AXIS = re.compile(
    r"\b(?:with respect to|around|about|along) (?:the )?(?P<a>[xyz])[- ]?axis\b"
    r"|\bin the (?P<b>[xyz])[- ]direction\b"
    r"|^(?P<c>[xyz])[- ](?:position|positional|linear|coordinate|value)\b"
    r"|\b(?P<d>[xyz])[- ]coordinate\b",
    re.I,
)
_QUATERNION = re.compile(
    r"\b(?P<c>[wxyz])(?:-orientation\b| component of the quaternion\b| quaternion\b)", re.I
)
_NAME_LIST = re.compile(r"^\s*`?[A-Za-z_][\w:.\-/]*`?(?:\s*,\s*`?[A-Za-z_][\w:.\-/]*`?)+\s*$")


def said_axis(text: str) -> str | None:
    """The one Cartesian axis ``text`` names (x, y or z); None when it names none or two."""
    axes = {next(g for g in m.groups() if g).lower() for m in _AXIS.finditer(text)}
    return axes.pop() if len(axes) == 1 else None


def true_axis(row: ObsRow) -> str | None:
    """The Cartesian axis of ``row``'s index: its component ``x``/``lin_x``/``ang_x``, or the
    one component all terms of a linear row share; None for any other component (a joint's
    angle, an Euler angle, a quaternion's)."""
    comps: set[str | None] = {row.component}
    if row.transform == Transform.LINEAR and row.terms:
        comps = {t.component for t in row.terms}
    if len(comps) != 1:
        return None
    comp = comps.pop() or ""
    m = re.fullmatch(r"(?:lin_|ang_)?([xyz])", comp)
    return m.group(1) if m else None


def row_axis(a: Checked, where: Where, row: ds.TableRow, truth: ObsRow, at: dict) -> None:
    """The axis the row's description names against its index's (`true_axis`)."""
    text = row.cells[1] if len(row.cells) > 1 else row.text
    said, real = said_axis(text), true_axis(truth)
    if said is None or real is None:
        return
    a.checked += 1
    if said != real:
        a.find(
            FindingKind.COMPONENT,
            where,
            text.strip(),
            f"the index is the {real} component ({_what(truth)})",
            **at,
        )


def _what(truth: ObsRow) -> str:
    if truth.transform == Transform.LINEAR and truth.terms:
        parts = [f"{t.weight:+.4g}·{t.field}[{t.entity}]" for t in truth.terms]
        return " ".join(parts).lstrip("+")
    return f"{truth.field}.{truth.component} of {truth.entity}"


def operands(truth: ObsRow) -> set[str] | None:
    """The elements ``truth``'s index is computed from: a difference's two, a linear row's
    terms'; None when it is not a combination of named elements."""
    if truth.transform == Transform.DIFFERENCE and truth.minus is not None:
        names = {truth.entity, truth.minus.entity}
    elif truth.transform == Transform.LINEAR and truth.terms:
        names = {t.entity for t in truth.terms}
    else:
        return None
    return None if None in names else {n for n in names if n is not None}


def name_list(cell: str) -> list[str] | None:
    """The names of a cell that lists several ("Object,target"); None for any other cell."""
    if not _NAME_LIST.match(cell):
        return None
    return [n.strip().strip("`") for n in cell.split(",")]


def row_operands(
    a: Checked,
    where: Where,
    row: ds.TableRow,
    header: Sequence[str],
    truth: ObsRow,
    names: Mapping[str, str],
    at: dict,
) -> set[int]:
    """The name cells listing several elements, against the operands of the index (see the
    module docstring); returns the columns read, which the single-name check skips."""
    read: set[int] = set()
    for col in name_columns(header):
        listed = name_list(row.cells[col])
        if listed is None:
            continue
        read.add(col)
        a.checked += 1
        unknown = [n for n in listed if n not in names]
        if unknown:
            for n in unknown:
                a.find(FindingKind.NAME, where, n, "no element of the model has this name", **at)
            continue
        real = operands(truth)
        if real is None:
            a.not_judged.append(
                NotJudged(
                    row.line,
                    row.cells[col].strip(),
                    f"obs[{truth.index}] is not a difference or sum of named elements",
                )
            )
            continue
        if set(listed) != real:
            extra = sorted(set(listed) - real)
            left = sorted(real - set(listed))
            how = "; ".join(
                x
                for x in (
                    f"{', '.join(extra)} {'is' if len(extra) == 1 else 'are'} not an operand"
                    if extra
                    else "",
                    f"{', '.join(left)} {'is' if len(left) == 1 else 'are'} not named"
                    if left
                    else "",
                )
                if x
            )
            a.find(
                FindingKind.ENTITY,
                where,
                row.cells[col].strip(),
                f"the index is {_combination(truth)}: {how}",
                **at,
            )
    return read


def _combination(truth: ObsRow) -> str:
    if truth.transform == Transform.DIFFERENCE and truth.minus is not None:
        return f"{truth.field}[{truth.entity}] − {truth.minus.field}[{truth.minus.entity}]"
    return _what(truth)


def quaternion_order(
    a: Checked,
    table: ds.Table,
    claims: Sequence[tuple[ds.TableRow, ObsRow]],
    at: dict,
) -> None:
    """The quaternion components a table's rows name (see the module docstring), one claim per
    block of a joint's rows: ``claims`` are the table's single-index rows with their truths."""
    blocks: dict[str | None, list[tuple[ds.TableRow, ObsRow, str]]] = {}
    for row, truth in claims:
        if truth.component not in QUATERNION:
            continue
        text = row.cells[1] if len(row.cells) > 1 else row.text
        said = {m.group("c").lower() for m in _QUATERNION.finditer(text)}
        if len(said) != 1:
            continue
        blocks.setdefault(truth.entity, []).append((row, truth, "q" + said.pop()))
    for entity, block in blocks.items():
        a.checked += 1
        if all(said == truth.component for _, truth, said in block):
            continue
        indices = tuple(truth.index for _, truth, _ in block)
        lo, hi = min(indices), max(indices)
        docs = f"obs[{span_text(lo, hi)}]: " + ", ".join(s[1] for _, _, s in block)
        real = ", ".join(f"obs[{t.index}] is {t.component}" for _, t, _ in block)
        lines = tuple(row.line for row, _, _ in block)
        a.find(
            FindingKind.COMPONENT_ORDER,
            Where(lines[0], table.section),
            docs,
            f"MuJoCo's quaternion of joint {entity} is (w, x, y, z) in qpos: {real}",
            indices=indices,
            key=at.get("key"),
            space="observation",
            lines=lines if len(lines) > 1 else (),
        )
