"""The observation's claims: which key of a ``Dict`` observation each table describes, each
table row (index, names, sin/cos, unit, position or velocity, clip bounds, joint type), the indices
no row describes, and the prose (Box size, the listed parts: element counts, component order,
clipping)."""

from __future__ import annotations

import dataclasses
import math
import re
from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from mjinspect.audit import docstring as ds
from mjinspect.audit import history as hist
from mjinspect.audit.check.common import (
    FUNCTIONS,
    JOINT_TYPES,
    OBSERVATION,
    QUATERNION,
    ROTATIONAL,
    Checked,
    Where,
    box_sizes,
    column,
    in_section,
    model_names,
    name_columns,
    num_text,
    span_list,
    span_text,
    spans,
)
from mjinspect.audit.check.components import quaternion_order, row_axis, row_operands
from mjinspect.audit.result import FindingKind, NotJudged, TableSummary, Unparsed
from mjinspect.introspect.report import EnvReport, ObsRow, Transform


def _entity_text(row: ObsRow) -> str:
    field = f"{row.field}" + (f".{row.component}" if row.component else "")
    who = f" of {row.entity_type} {row.entity}" if row.entity else ""
    return f"{field}{who}"


def _table_key(table: ds.Table, keys: Sequence[str]) -> tuple[bool, str | None]:
    """Which key of a Dict observation a table describes: the key whose bullet
    (``* `desired_goal`: …``) opens the prose above it, else the key that prose names last.
    ``(False, None)`` when no key can be told (always ``(True, None)`` for a Box)."""
    if not keys:
        return True, None
    alternatives = "|".join(re.escape(k) for k in keys)
    bullets = re.findall(rf"(?:^|\s)[*-]\s+`({alternatives})`\s*:", table.context)
    if bullets:
        return True, bullets[-1]
    named = [(m.start(), m.group(1)) for m in re.finditer(rf"`({alternatives})`", table.context)]
    return (True, max(named)[1]) if named else (False, None)


@dataclass(frozen=True)
class _Row:
    """One table row held against the observation index it describes."""

    a: Checked
    table: ds.Table
    row: ds.TableRow
    where: Where
    index: int
    truth: ObsRow
    at: dict[str, Any]  # the finding's indices, key and space
    said: Mapping[str, ds.Line] = dataclasses.field(default_factory=dict)  # transform → prose


# what says a transform, in a row, the prose above its table or its section's prose
_SAYS = {
    "dt": re.compile(
        r"/\s*step\b|\b(?:dt|step time|time ?step)\b.*\b(?:multipl\w*|scal\w*|times)\b|"
        r"\b(?:multipl\w*|scal\w*|times)\b.*\b(?:dt|step time|time ?step)\b",
        re.I,
    ),
    "division": re.compile(
        r"\b(?:normali[sz]\w*|divided by|unit vector|over the length)\b|÷", re.I
    ),
    "clip": re.compile(r"\bclip", re.I),
}
_NOUN = {"dt": "scaling by dt", "division": "division", "clip": "clipping in step()"}
_POINT_FIELDS = {"site_xpos", "xpos", "xipos", "geom_xpos"}


def said_transforms(prose: Sequence[ds.Line]) -> dict[str, ds.Line]:
    """The first line of ``prose`` that says each transform (``dt``, ``division``, ``clip``)."""
    out: dict[str, ds.Line] = {}
    for ln in prose:
        for kind, pattern in _SAYS.items():
            if kind not in out and pattern.search(ln.text):
                out[kind] = ln
    return out


def _hidden_transforms(row: ObsRow) -> list[tuple[str, str]]:
    """The transforms of ``row`` a unit alone does not show the reader: a scaling by one step
    (``m/step``), a division by a constant (``unitless (÷ 0.1 m)``, or a difference of two
    points of one body divided by their fixed distance: a unit vector), a clip only ``step()``
    applies; each as (kind, what the env does, with its constant)."""
    out: list[tuple[str, str]] = []
    unit = row.unit
    if "/step" in unit:
        k = f" = {abs(row.scale):g} s" if row.scale else ""
        out.append(("dt", f"multiplied by the step dt{k} ({unit})"))
    elif m := re.fullmatch(r"unitless \(÷ (.+)\)", unit):
        out.append(("division", f"divided by {m.group(1)} (unitless)"))
    elif unit == "unitless":
        weights: list[float] = []
        if row.transform in (Transform.DIFFERENCE, Transform.SCALE) and row.field in _POINT_FIELDS:
            weights = [row.scale] if row.scale else []
        elif row.transform == Transform.LINEAR and all(
            t.field in _POINT_FIELDS for t in row.terms or ()
        ):
            weights = [t.weight for t in row.terms or ()]
        ks = {round(abs(w), 6) for w in weights}
        if len(ks) == 1 and (k := ks.pop()) and not math.isclose(k, 1.0):
            out.append(
                (
                    "division",
                    f"divided by {1 / k:.6g} m, the fixed distance between two points of one "
                    "body (unit-vector components, unitless)",
                )
            )
    if row.step_clip is not None:
        lo, hi = row.step_clip
        out.append(("clip", f"step() clips it to [{num_text(lo)}, {num_text(hi)}]"))
    return out


def _check_obs_row(
    a: Checked,
    names: Mapping[str, str],
    joint_types: Mapping[str, str],
    carriers: Mapping[tuple[str, str], str],
    table: ds.Table,
    row: ds.TableRow,
    index: int,
    truth: ObsRow,
    key: str | None,
    said: Mapping[str, ds.Line],
) -> None:
    if truth.transform == Transform.UNATTRIBUTED:
        a.not_judged.append(
            NotJudged(row.line, row.text, f"index {index} is unattributed: {truth.note or ''}")
        )
        return
    at = {"indices": (index,), "key": key, "space": "observation"}
    r = _Row(a, table, row, Where(row.line, table.section), index, truth, at, said)
    listed = row_operands(a, r.where, row, table.header, truth, names, at)
    function = _row_names(r, names, carriers, listed)
    row_axis(a, r.where, row, truth, at)
    _row_function(r, function)
    _row_unit(r)
    _row_clip(r)
    _row_hidden(r)
    _row_joint_type(r, joint_types)


def _row_names(
    r: _Row,
    names: Mapping[str, str],
    carriers: Mapping[tuple[str, str], str],
    listed: set[int] = frozenset(),
) -> str | None:
    """The row's name cells (but the columns ``listed``, cells naming several elements that
    `row_operands` read): names no element has, or another element's; the function a name
    cell says (``sin(…)``), if any."""
    a, row, truth, index, where, cols = r.a, r.row, r.truth, r.index, r.where, r.table.header
    columns = [i for i in name_columns(cols) if i not in listed]
    name_cells = [ds.parse_name(row.cells[i]) for i in columns]
    function = None
    for i, cell in zip(columns, name_cells, strict=True):
        a.checked += 1
        if cell is None:
            a.unreadable(where, row.cells[i], f"the {cols[i]!r} cell is not a name")
            continue
        function = function or cell.function
    claimed = [c for c in name_cells if c is not None and c.name is not None]
    judged = truth.field is not None and truth.entity_type is not None
    if claimed and not judged:
        a.not_judged.append(
            NotJudged(row.line, row.text, f"obs[{index}] is not read from an element of the model")
        )
    if claimed and judged and truth.entity is not None:
        for cell in claimed:
            for name in (cell.name, cell.paren):
                if name is not None and name not in names:
                    a.find(FindingKind.NAME, where, name, _unknown_name(name, names, truth), **r.at)
        known = {n for c in claimed for n in (c.name, c.paren) if n is not None}
        # a joint's row named by the body it moves (AntMaze's "torso" for the root joint)
        # a sensor's row named by the site (or body, joint) it sits on (AdroitHandHammer's
        # "S_target" for sensor S_nail, a touch sensor on site S_target)
        carrier = carriers.get((truth.entity_type, truth.entity))
        right = truth.entity in known or carrier in known
        if not right and all(c.name in names for c in claimed):
            docs = ", ".join(c.name for c in claimed if c.name)
            a.find(
                FindingKind.ENTITY,
                where,
                docs,
                f"obs[{index}] is {_entity_text(truth)}",
                **r.at,
            )
    return function


def _unknown_name(name: str, names: Mapping[str, str], truth: ObsRow) -> str:
    """The truth of a name no element has: what the index is instead, and the element whose
    name is the documented one without its prefix (Kitchen's ``robot:r_gripper_finger_joint``:
    the model has an actuator ``r_gripper_finger_joint``), so the reader sees both."""
    out = "no element of the model has this name"
    bare = re.split(r"[:/]", name)[-1]
    if bare != name and bare in names:
        out += f" (the model's {names[bare]} {bare} has it without the prefix)"
    return f"{out}; the index is {_entity_text(truth)}"


def _row_function(r: _Row, function: str | None) -> None:
    """A sin or cos the row says (in a name cell or its description) against the index's."""
    row, truth = r.row, r.truth
    description = row.cells[1].lower() if len(row.cells) > 1 else ""
    said = function or (
        "cos" if "cosine" in description else "sin" if re.search(r"\bsine\b", description) else None
    )
    if truth.transform in FUNCTIONS or said is not None:
        r.a.checked += 1
        if truth.transform != said:
            docs = f"{said}(…)" if said else (row.cells[1] or row.text)
            truth_text = (
                f"{truth.transform}({truth.field}) of {truth.entity}"
                if truth.transform in FUNCTIONS
                else f"{truth.transform} of {truth.field}, not a {said}"
            )
            r.a.find(FindingKind.TRANSFORM, r.where, docs, truth_text, **r.at)


def _row_unit(r: _Row) -> None:
    """The row's unit against the index's, and a position said of a velocity (or back)."""
    a, row, truth, where = r.a, r.row, r.truth, r.where
    unit_col = column(r.table.header, "type (unit)", "unit", "unit (type)")
    unit = None
    if unit_col is not None and row.cells[unit_col].strip() not in ("", "-"):
        unit = ds.parse_unit(row.cells[unit_col])
        if unit is None:
            a.unreadable(where, row.cells[unit_col], "the unit cell is not a known unit")
    unit_wrong = False
    if unit is not None and unit.unit is not None and truth.unit not in ("-", ""):
        a.checked += 1
        truth_unit = truth.unit
        if truth_unit != unit.unit:
            unit_wrong = True
            comp = "quaternion" if truth.component in QUATERNION else truth.component
            source = truth.field or truth.entity  # a derived row reads no one field
            what = " ".join(str(x) for x in (source, comp) if x)  # none for a derived row
            said = f"{truth_unit} ({what})" if what else truth_unit
            cite = ""
            if "/step" in truth_unit and (ln := r.said.get("dt")) is not None:
                cite = (
                    f"line {ln.number} of the prose says the values are multiplied by dt: the "
                    "table's unit contradicts it; "
                )
            a.find(FindingKind.UNIT, where, unit.words, f"{cite}{said}", **r.at)
    quantity = unit is not None and unit.kind in ("position", "velocity") and not unit_wrong
    if quantity and unit is not None and truth.field in ("qpos", "qvel"):
        a.checked += 1
        real = "position" if truth.field == "qpos" else "velocity"
        if real != unit.kind:
            a.find(FindingKind.QUANTITY, where, unit.words, f"a {real} ({truth.field})", **r.at)


def _row_clip(r: _Row) -> None:
    """A clipped index whose Min/Max cells are not its bounds, with no clipping said."""
    row, truth, cols = r.row, r.truth, r.table.header
    if truth.transform == Transform.CLIP and truth.clip is not None:
        r.a.checked += 1
        lo_col, hi_col = column(cols, "min"), column(cols, "max")
        lo = ds.parse_number(row.cells[lo_col]) if lo_col is not None else None
        hi = ds.parse_number(row.cells[hi_col]) if hi_col is not None else None
        bounds = (lo, hi) == tuple(truth.clip)
        if not bounds and "clip" not in (row.text + r.table.context).lower():
            docs = f"Min {num_text(lo)}, Max {num_text(hi)}; no clipping said"
            truth_text = f"clipped to [{num_text(truth.clip[0])}, {num_text(truth.clip[1])}]"
            r.a.find(FindingKind.TRANSFORM, r.where, docs, truth_text, **r.at)


def _row_hidden(r: _Row) -> None:
    """A scaling by dt, a division by a constant or a clip only ``step()`` applies that
    neither the row, the prose above its table nor its section's prose says."""
    for kind, truth_text in _hidden_transforms(r.truth):
        r.a.checked += 1
        if _SAYS[kind].search(r.row.text + " " + r.table.context) or kind in r.said:
            continue
        unit_col = column(r.table.header, "type (unit)", "unit", "unit (type)")
        cell = r.row.cells[unit_col].strip() if unit_col is not None else ""
        described = r.row.cells[1] if len(r.row.cells) > 1 else r.row.text
        docs = f"{cell or described}; "
        r.a.find(FindingKind.TRANSFORM, r.where, f"{docs}no {_NOUN[kind]} said", truth_text, **r.at)


def _row_joint_type(r: _Row, joint_types: Mapping[str, str]) -> None:
    """The joint type the row says against the joint's."""
    truth = r.truth
    type_col = column(r.table.header, "joint", "joint type")
    if type_col is not None and truth.entity_type == "joint" and truth.entity in joint_types:
        said_type = r.row.cells[type_col].strip().lower()
        if said_type in JOINT_TYPES:
            r.a.checked += 1
            if joint_types[truth.entity] != said_type:
                r.a.find(
                    FindingKind.JOINT_TYPE,
                    r.where,
                    said_type,
                    f"joint {truth.entity} is a {joint_types[truth.entity]} joint",
                    **r.at,
                )


def check_observation(
    a: Checked,
    report: EnvReport,
    doc: ds.Doc,
    tables: list[ds.Table],
    later: Sequence[hist.VersionNote] = (),
) -> None:
    """The tables' rows, the indices no row describes and the prose's sizes and parts.

    ``later``: the Version History's notes of versions after the audited one; when one of them
    changes what the observation holds, the docstring's sizes (Box, parts, rows past the end,
    indices without a row) are not this version's and are not judged (the note is cited)."""
    obs = report.observation
    if obs is None:
        return
    changed = next((n for n in later if n.observation), None)
    names = model_names(report)
    joint_types = {j.label: j.type for j in report.model.joints if j.named}
    carriers = {("joint", j.label): j.body_label for j in report.model.joints if j.named}
    carriers |= {("sensor", x.label): x.object for x in report.model.sensors if x.named}
    keys = [k.name for k in obs.keys if k.name is not None]
    rows_of: dict[str | None, dict[int, ObsRow]] = defaultdict(dict)
    for r in obs.rows:
        rows_of[r.key][r.index] = r
    size_of = {k.name: k.size for k in obs.keys} if keys else {None: obs.size}
    covered: dict[str | None, set[int]] = defaultdict(set)
    said = said_transforms([ln for ln in doc.prose if in_section(OBSERVATION, ln)])
    described: dict[str | None, list[ds.Table]] = defaultdict(list)
    for table in tables:
        ok, key = _table_key(table, keys)
        parsed = 0
        if not ok:
            a.unparsed.append(
                Unparsed(
                    table.line,
                    table.section,
                    " | ".join(table.header),
                    "cannot tell which key of the Dict observation this table describes",
                )
            )
            a.tables.append(
                TableSummary(
                    table.line, table.section, "observation", table.header, len(table.rows), 0
                )
            )
            continue
        described[key].append(table)
        singles: list[tuple[ds.TableRow, ObsRow]] = []
        for row in table.rows:
            where = Where(row.line, table.section)
            indices = ds.parse_index(row.cells[0])
            if indices is None:
                a.unreadable(where, row.text, f"the Num cell {row.cells[0]!r} is not an index")
                continue
            parsed += 1
            if indices == "excluded":
                continue  # says what the observation leaves out: nothing to hold against a row
            for i in indices:
                if i >= size_of.get(key, 0) and changed is not None:
                    a.not_judged.append(NotJudged(row.line, row.text, hist.cite(changed)))
                    continue
                if i >= size_of.get(key, 0):
                    a.checked += 1
                    a.find(
                        FindingKind.EXTRA_ROWS,
                        where,
                        row.cells[0],
                        f"the observation{_of(key)} has {size_of.get(key, 0)} indices",
                        indices=(i,),
                        key=key,
                        space="observation",
                    )
                    continue
                covered[key].add(i)
                truth = rows_of[key][i]
                _check_obs_row(a, names, joint_types, carriers, table, row, i, truth, key, said)
                if len(indices) == 1 and truth.transform != Transform.UNATTRIBUTED:
                    singles.append((row, truth))
        quaternion_order(a, table, singles, {"key": key})
        for row in table.malformed:
            a.unreadable(
                Where(row.line, table.section),
                row.text,
                f"{len(row.cells)} cells where the header has {len(table.header)}",
            )
        a.tables.append(
            TableSummary(
                table.line,
                table.section,
                "observation",
                table.header,
                len(table.rows) + len(table.malformed),
                parsed,
                key,
            )
        )
    prose = [ln for ln in doc.prose if in_section(OBSERVATION, ln)]
    prosed = _prose_cover(a, doc, prose if not keys else [], described, covered, size_of, obs.rows)
    _missing_rows(a, described, size_of, covered, rows_of, changed, prosed)
    if not keys:
        # a size a later version changed is not this version's: not judged when it differs
        other = [
            c
            for c in ds.box_claims(prose)
            if changed is not None and not c.conditional and c.size != obs.size
        ]
        for claim in other:
            a.not_judged.append(NotJudged(claim.line, claim.words, hist.cite(changed)))
        lines = {c.line for c in other}
        box_sizes(a, [ln for ln in prose if ln.number not in lines], obs.size, "observation")
        _parts(a, prose, report, covered[None], changed)
    else:
        for claim in ds.box_claims(prose):
            a.not_judged.append(
                NotJudged(claim.line, claim.words, "a Box size in a Dict observation's prose")
            )


def _missing_rows(
    a: Checked,
    described: Mapping[str | None, list[ds.Table]],
    size_of: Mapping[str | None, int],
    covered: Mapping[str | None, set[int]],
    rows_of: Mapping[str | None, Mapping[int, ObsRow]],
    changed: hist.VersionNote | None,
    prosed: Mapping[str | None, Mapping[int, int]],
) -> None:
    """The indices neither a row of a key's tables nor its prose (``prosed``: index → the line
    of the part or sentence that documents it, `_prose_cover`) describes; not judged when a
    later version ``changed`` the observation (the tables describe that version's)."""
    for key, key_tables in described.items():
        size = size_of.get(key, 0)
        first = key_tables[0]
        by_prose = prosed.get(key, {})
        missing = set(range(size)) - covered[key] - set(by_prose)
        docs = f"the table describes {len(covered[key])} of {size} indices"
        if by_prose:
            lines = ", ".join(str(n) for n in sorted(set(by_prose.values())))
            docs += f"; the prose (line {lines}) {len(set(by_prose) - covered[key])} more"
        if changed is not None and missing:
            a.not_judged.append(NotJudged(first.line, docs, hist.cite(changed)))
            continue
        a.checked += 1
        for lo, hi in spans(missing):
            fields = list(dict.fromkeys(str(rows_of[key][i].field) for i in range(lo, hi + 1)))
            a.find(
                FindingKind.MISSING_ROWS,
                Where(first.line, first.section),
                docs,
                f"obs[{span_text(lo, hi)}] ({', '.join(fields)}) have no row"
                + (" and the prose names no part they belong to" if by_prose else ""),
                indices=tuple(range(lo, hi + 1)),
                key=key,
                space="observation",
            )


_REMAINING = re.compile(
    r"\bremaining\s+(?:[\d\s*×x+]+=\s*)?(?P<n>\d+)?\s*(?:elements|entries|indices|values)\b",
    re.IGNORECASE,
)
_KEY_BULLET = re.compile(r"^\s*[-*]\s+`[\w-]+`\s*:")


def _prose_cover(
    a: Checked,
    doc: ds.Doc,
    box_prose: list[ds.Line],
    described: Mapping[str | None, list[ds.Table]],
    covered: Mapping[str | None, set[int]],
    size_of: Mapping[str | None, int],
    rows: Sequence[ObsRow],
) -> dict[str | None, dict[int, int]]:
    """The indices the prose documents without a table row, each with the docstring line that
    does: a listed part of a Box observation (``- *cfrc_ext (78 elements):*``, from
    ``box_prose``) documents every index of its field when no table row describes any of them
    (a table that rows some of a field's indices is read as meant to row them all; the part's
    count is `_parts`' claim), and a sentence "The remaining … elements … are …" just below a
    key's table documents the indices after that table's last row. A count that sentence gives
    other than theirs is not judged here (the sentence may speak of other arguments): it is
    listed with the indices' true count."""
    out: dict[str | None, dict[int, int]] = defaultdict(dict)
    for claim in ds.part_claims(box_prose):
        m = re.fullmatch(r"(?:(sin|cos)\((\w+)\)|(\w+))", claim.label)
        if not m:
            continue
        fn, fld = (m.group(1), m.group(2)) if m.group(1) else (None, m.group(3))
        of_part = [
            r.index
            for r in rows
            if r.key is None
            and r.field == fld
            and (r.transform == fn if fn else r.transform not in FUNCTIONS)
        ]
        if not set(of_part) & covered.get(None, set()):  # a table that rows some rows them all
            for i in of_part:
                out[None].setdefault(i, claim.line)
    starts = sorted(t.line for t in doc.tables)
    for key, tables in described.items():
        for table in tables:
            end = table.rows[-1].line if table.rows else table.line
            stop = next((n for n in starts if n > end), None)
            for ln in doc.prose:
                if ln.number <= end or (stop is not None and ln.number >= stop):
                    continue
                if _KEY_BULLET.match(ln.text) or ln.text.lstrip().startswith("#"):
                    break
                m = _REMAINING.search(ln.text)
                if m is None:
                    continue
                last = max((i for i in covered[key]), default=-1)
                rest = range(last + 1, size_of.get(key, 0))
                for i in rest:
                    out[key].setdefault(i, ln.number)
                inside = [r for r in rows if r.key == key and r.index in rest]
                _component_order(a, Where(ln.number, OBSERVATION), ln.text, inside, [ln])
                if m.group("n") and rest and int(m.group("n")) != len(rest):
                    fields = sorted({str(r.field) for r in inside})
                    a.not_judged.append(
                        NotJudged(
                            ln.number,
                            m.group(0),
                            f"its count may be said of other arguments; here {len(rest)} indices "
                            f"follow the table ({key or 'obs'}[{span_text(rest[0], rest[-1])}], "
                            f"{', '.join(fields)})",
                        )
                    )
                break
    return out


def _of(key: str | None) -> str:
    return "" if key is None else f"'s key {key}"


def _parts(
    a: Checked,
    prose: list[ds.Line],
    report: EnvReport,
    covered: set[int],
    changed: hist.VersionNote | None,
) -> None:
    """The bulleted parts: element counts, component order, clipping not in the tables (the
    counts and the untabled indices not judged when a later version ``changed`` the
    observation)."""
    obs = report.observation
    assert obs is not None
    claims = ds.part_claims(prose)
    counted: dict[tuple[str | None, str], list[ds.PartClaim]] = defaultdict(list)
    for claim in claims:
        m = re.fullmatch(r"(?:(sin|cos)\((\w+)\)|(\w+))", claim.label)
        if not m:
            a.unparsed.append(
                Unparsed(claim.line, OBSERVATION, claim.words, "the part is not an MjData field")
            )
            continue
        fn, fld = (m.group(1), m.group(2)) if m.group(1) else (None, m.group(3))
        counted[(fn, fld)].append(claim)
    for (fn, fld), parts in counted.items():
        first = parts[0]
        where = Where(first.line, OBSERVATION)
        rows = [
            r
            for r in obs.rows
            if r.field == fld and (r.transform == fn if fn else r.transform not in FUNCTIONS)
        ]
        said = sum(p.size for p in parts)
        if changed is not None and said != len(rows):
            a.not_judged.append(NotJudged(first.line, first.words, hist.cite(changed)))
        else:
            a.checked += 1
        if changed is None and said != len(rows):
            if obs.unattributed:
                a.not_judged.append(
                    NotJudged(first.line, first.words, f"{obs.unattributed} indices unattributed")
                )
            else:
                label = f"{fn}({fld})" if fn else fld
                truth = f"{len(rows)} indices are {label}" + (
                    f" (obs[{span_list([r.index for r in rows])}])" if rows else ""
                )
                docs = " + ".join(p.words for p in parts)
                a.find(FindingKind.PART_SIZE, where, docs, truth, space="observation")
        text = " ".join(p.text for p in parts)
        _component_order(a, where, text, rows, [ln for ln in prose if ln.number >= first.line])
        untabled = [
            r for r in rows if r.index not in covered and r.transform == Transform.CLIP and r.clip
        ]
        if untabled and changed is not None:
            a.not_judged.append(
                NotJudged(first.line, first.words + " (no clipping said)", hist.cite(changed))
            )
        elif untabled and "clip" not in text.lower():
            a.checked += 1
            for bounds in dict.fromkeys(tuple(r.clip) for r in untabled if r.clip):
                idx = [r.index for r in untabled if r.clip and tuple(r.clip) == bounds]
                a.find(
                    FindingKind.TRANSFORM,
                    where,
                    first.words + " (no clipping said)",
                    f"obs[{span_list(idx)}] are clipped to "
                    f"[{num_text(bounds[0])}, {num_text(bounds[1])}]",
                    indices=tuple(idx),
                    space="observation",
                )


def _component_order(
    a: Checked, where: Where, text: str, rows: Sequence[ObsRow], below: Sequence[ds.Line]
) -> None:
    """ "(external forces - force x, y, z and torque x, y, z)": which comes first, against the
    components of the field's first rows. The finding is filed at the line of ``below`` (the
    prose from the part's bullet on) where the parenthesis opens: it may sit lines under the
    bullet ``where`` names."""
    comps = [r.component or "" for r in rows]
    if not comps or not any(c.startswith(ROTATIONAL) for c in comps):
        return
    m = re.search(r"\(([^()]*?)\s-\s([^()]*)\)", text)
    if not m:
        return
    listing = m.group(2).lower()
    rot = min((i for w in ("torque", "angular") if (i := listing.find(w)) >= 0), default=-1)
    lin = -1
    for mm in re.finditer(r"force|velocity|linear", listing):
        if not listing[: mm.start()].endswith("angular "):
            lin = mm.start()
            break
    if rot < 0 or lin < 0:
        return
    a.checked += 1
    docs_rot_first = rot < lin
    truth_rot_first = comps[0].startswith(ROTATIONAL)
    if docs_rot_first != truth_rot_first:
        block = ", ".join(dict.fromkeys(comps[:6]))
        opening = " ".join(m.group(0).split()[:3])
        at = next((ln for ln in below if opening in " ".join(ln.text.split())), None)
        a.find(
            FindingKind.COMPONENT_ORDER,
            where if at is None else Where(at.number, where.section),
            m.group(0),
            f"each body's {rows[0].field} block is ({block})",
            space="observation",
        )
