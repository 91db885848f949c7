"""Holding an env's documentation (`mjinspect.audit.docstring`) against its report, claim by
claim: sizes, table rows (index, name, function, unit, quantity, clip, joint type), the parts
listed in prose (element counts, component order, clipping), action rows (name, range, unit),
``info`` keys and constructor defaults.

Every truth comes from the `EnvReport` (and, for defaults, from the constructor's signature the
caller passes in); a claim whose truth the report does not know is listed as not judged.
"""

from __future__ import annotations

import math
import re
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from mjinspect.audit import docstring as ds
from mjinspect.audit.result import Finding, FindingKind, NotJudged, TableSummary, Unparsed
from mjinspect.introspect.report import ActionRow, EnvReport, ObsRow

OBSERVATION = "Observation Space"
ACTION = "Action Space"
HISTORY = "Version History"
JOINT_TYPES = {"hinge", "slide", "free", "ball"}
_FUNCTIONS = ("sin", "cos")
_QUATERNION = {"qw", "qx", "qy", "qz"}
_ROTATIONAL = ("torque", "ang")  # MuJoCo's spatial vectors: rotation first


@dataclass
class _Audit:
    """What the comparison collects (findings before consecutive ones are merged)."""

    findings: list[Finding] = field(default_factory=list)
    unparsed: list[Unparsed] = field(default_factory=list)
    not_judged: list[NotJudged] = field(default_factory=list)
    tables: list[TableSummary] = field(default_factory=list)
    checked: int = 0

    def find(self, kind: FindingKind, where: Any, docs: str, truth: str, **kw: Any) -> None:
        self.findings.append(Finding(kind, where.section, where.line, docs, truth, **kw))

    def unreadable(self, where: Any, text: str, why: str) -> None:
        self.unparsed.append(Unparsed(where.line, where.section, text, why))


@dataclass(frozen=True)
class _Where:
    line: int
    section: str


def _names(report: EnvReport) -> dict[str, str]:
    """Every named element of the model: name → its kind (joint, body, site …)."""
    m = report.model
    out: dict[str, str] = {}
    groups: list[tuple[str, Iterable[Any]]] = [
        ("tendon", m.tendons),
        ("sensor", m.sensors),
        ("actuator", m.actuators),
        ("geom", (g for b in m.bodies for g in b.geoms)),
        ("site", (s for b in m.bodies for s in b.sites)),
        ("body", m.bodies),
        ("joint", m.joints),
    ]
    for kind, items in groups:  # later kinds win a shared name: a joint before a body
        for item in items:
            if item.named:
                out[item.label] = kind
    return out


def _in(section: str, line: ds.Line | ds.Table) -> bool:
    return line.top == section or line.section == section


def _num(x: float | None) -> str:
    if x is None:
        return "?"
    if math.isinf(x):
        return "Inf" if x > 0 else "-Inf"
    return f"{x:g}"


def _same(a: Any, b: Any) -> bool:
    """Documented and coded values equal (numbers to 1e-9, sequences elementwise)."""
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b or (isinstance(a, bool) and isinstance(b, bool) and a == b)
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return a == b or math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


def _close32(a: float | None, b: float) -> bool:
    """Equal as a float32 action bound is (Box bounds are float32: -0.4 is -0.4000000059…)."""
    if a is None:
        return False
    return a == b or math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-9)


def _column(header: Sequence[str], *names: str) -> int | None:
    low = [h.strip().lower() for h in header]
    for name in names:
        if name in low:
            return low.index(name)
    return None


def _name_columns(header: Sequence[str]) -> list[int]:
    return [i for i, h in enumerate(header) if "name" in h.lower()]


def _kind_of(table: ds.Table) -> str:
    low = [h.strip().lower() for h in table.header]
    if low and low[0] == "num" and "observation" in low:
        return "observation"
    if low and low[0] == "num" and "action" in low:
        return "action"
    if low and low[0] == "parameter" and "default" in low:
        return "arguments"
    return "other"


def _spans(indices: Iterable[int]) -> list[tuple[int, int]]:
    out: list[tuple[int, int]] = []
    for i in sorted(set(indices)):
        if out and i == out[-1][1] + 1:
            out[-1] = (out[-1][0], i)
        else:
            out.append((i, i))
    return out


def span_text(lo: int, hi: int) -> str:
    return str(lo) if lo == hi else f"{lo}–{hi}"


def _entity_text(row: ObsRow) -> str:
    field = f"{row.field}" + (f".{row.component}" if row.component else "")
    who = f" of {row.entity_type} {row.entity}" if row.entity else ""
    return f"{field}{who}"


# --------------------------------------------------------------------------- observation


def _row_key(table: ds.Table, keys: Sequence[str]) -> tuple[bool, str | None]:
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


def _check_obs_row(
    a: _Audit,
    names: Mapping[str, str],
    joint_types: Mapping[str, str],
    joint_bodies: Mapping[str, str],
    table: ds.Table,
    row: ds.TableRow,
    index: int,
    truth: ObsRow,
    key: str | None,
) -> None:
    cols = table.header
    where = _Where(row.line, table.section)
    at = {"indices": (index,), "key": key, "space": "observation"}
    if truth.transform == "unattributed":
        a.not_judged.append(
            NotJudged(row.line, row.text, f"index {index} is unattributed: {truth.note or ''}")
        )
        return
    name_cells = [ds.parse_name(row.cells[i]) for i in _name_columns(cols)]
    function = None
    for i, cell in zip(_name_columns(cols), name_cells, strict=True):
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
                    a.find(
                        FindingKind.NAME,
                        where,
                        name,
                        "no element of the model has this name",
                        **at,
                    )
        known = {n for c in claimed for n in (c.name, c.paren) if n is not None}
        # a joint's row named by the body it moves (AntMaze's "torso" for the root joint)
        carrier = joint_bodies.get(truth.entity) if truth.entity_type == "joint" else None
        right = truth.entity in known or carrier in known
        if not right and all(c.name in names for c in claimed):
            docs = ", ".join(c.name for c in claimed if c.name)
            a.find(
                FindingKind.ENTITY,
                where,
                docs,
                f"obs[{index}] is {_entity_text(truth)}",
                **at,
            )
    description = row.cells[1].lower() if len(row.cells) > 1 else ""
    said = function or (
        "cos" if "cosine" in description else "sin" if re.search(r"\bsine\b", description) else None
    )
    if truth.transform in _FUNCTIONS or said is not None:
        a.checked += 1
        if truth.transform != said:
            docs = f"{said}(…)" if said else (row.cells[1] or row.text)
            truth_text = (
                f"{truth.transform}({truth.field}) of {truth.entity}"
                if truth.transform in _FUNCTIONS
                else f"{truth.transform} of {truth.field}, not a {said}"
            )
            a.find(FindingKind.TRANSFORM, where, docs, truth_text, **at)
    unit_col = _column(cols, "type (unit)", "unit", "unit (type)")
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
            comp = "quaternion" if truth.component in _QUATERNION else truth.component
            what = f"{truth.field} {comp}" if comp else truth.field
            a.find(FindingKind.UNIT, where, unit.words, f"{truth_unit} ({what})", **at)
    quantity = unit is not None and unit.kind in ("position", "velocity") and not unit_wrong
    if quantity and unit is not None and truth.field in ("qpos", "qvel"):
        a.checked += 1
        real = "position" if truth.field == "qpos" else "velocity"
        if real != unit.kind:
            a.find(FindingKind.QUANTITY, where, unit.words, f"a {real} ({truth.field})", **at)
    if truth.transform == "clip" and truth.clip is not None:
        a.checked += 1
        lo_col, hi_col = _column(cols, "min"), _column(cols, "max")
        lo = ds.parse_number(row.cells[lo_col]) if lo_col is not None else None
        hi = ds.parse_number(row.cells[hi_col]) if hi_col is not None else None
        bounds = (lo, hi) == tuple(truth.clip)
        if not bounds and "clip" not in (row.text + table.context).lower():
            docs = f"Min {_num(lo)}, Max {_num(hi)}; no clipping said"
            truth_text = f"clipped to [{_num(truth.clip[0])}, {_num(truth.clip[1])}]"
            a.find(FindingKind.TRANSFORM, where, docs, truth_text, **at)
    type_col = _column(cols, "joint", "joint type")
    if type_col is not None and truth.entity_type == "joint" and truth.entity in joint_types:
        said_type = row.cells[type_col].strip().lower()
        if said_type in JOINT_TYPES:
            a.checked += 1
            if joint_types[truth.entity] != said_type:
                a.find(
                    FindingKind.JOINT_TYPE,
                    where,
                    said_type,
                    f"joint {truth.entity} is a {joint_types[truth.entity]} joint",
                    **at,
                )


def _observation(a: _Audit, report: EnvReport, doc: ds.Doc, tables: list[ds.Table]) -> None:
    obs = report.observation
    if obs is None:
        return
    names = _names(report)
    joint_types = {j.label: j.type for j in report.model.joints if j.named}
    joint_bodies = {j.label: j.body_label for j in report.model.joints if j.named}
    keys = [k.name for k in obs.keys if k.name is not None]
    rows_of: dict[str | None, dict[int, ObsRow]] = defaultdict(dict)
    for r in obs.rows:
        rows_of[r.key][r.index] = r
    size_of = {k.name: k.size for k in obs.keys} if keys else {None: obs.size}
    covered: dict[str | None, set[int]] = defaultdict(set)
    described: dict[str | None, list[ds.Table]] = defaultdict(list)
    for table in tables:
        ok, key = _row_key(table, keys)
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
        for row in table.rows:
            where = _Where(row.line, table.section)
            indices = ds.parse_index(row.cells[0])
            if indices is None:
                a.unreadable(where, row.text, f"the Num cell {row.cells[0]!r} is not an index")
                continue
            parsed += 1
            if indices == "excluded":
                continue  # says what the observation leaves out: nothing to hold against a row
            for i in indices:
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
                _check_obs_row(a, names, joint_types, joint_bodies, table, row, i, truth, key)
        for row in table.malformed:
            a.unreadable(
                _Where(row.line, table.section),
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
    for key, key_tables in described.items():
        size = size_of.get(key, 0)
        first = key_tables[0]
        a.checked += 1
        for lo, hi in _spans(set(range(size)) - covered[key]):
            fields = list(dict.fromkeys(str(rows_of[key][i].field) for i in range(lo, hi + 1)))
            a.find(
                FindingKind.MISSING_ROWS,
                _Where(first.line, first.section),
                f"the table describes {len(covered[key])} of {size} indices",
                f"obs[{span_text(lo, hi)}] ({', '.join(fields)}) have no row",
                indices=tuple(range(lo, hi + 1)),
                key=key,
                space="observation",
            )
    prose = [ln for ln in doc.prose if _in(OBSERVATION, ln)]
    if not keys:
        _box_sizes(a, prose, obs.size, "observation")
        _parts(a, prose, report, covered[None])
    else:
        for claim in ds.box_claims(prose):
            a.not_judged.append(
                NotJudged(claim.line, claim.words, "a Box size in a Dict observation's prose")
            )


def _of(key: str | None) -> str:
    return "" if key is None else f"'s key {key}"


def _box_sizes(a: _Audit, prose: list[ds.Line], size: int, space: str) -> None:
    for claim in ds.box_claims(prose):
        if claim.conditional:
            a.not_judged.append(
                NotJudged(claim.line, claim.words, "said of other constructor arguments")
            )
            continue
        a.checked += 1
        if claim.size != size:
            kind = (
                FindingKind.OBSERVATION_SIZE
                if space == "observation"
                else (FindingKind.ACTION_SIZE)
            )
            a.find(
                kind,
                _Where(claim.line, OBSERVATION if space == "observation" else ACTION),
                claim.words,
                f"the {space} has {size} entries",
                space=space,
            )


def _parts(a: _Audit, prose: list[ds.Line], report: EnvReport, covered: set[int]) -> None:
    """The bulleted parts: element counts, component order, clipping not in the tables."""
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
        where = _Where(first.line, OBSERVATION)
        rows = [
            r
            for r in obs.rows
            if r.field == fld and (r.transform == fn if fn else r.transform not in _FUNCTIONS)
        ]
        said = sum(p.size for p in parts)
        a.checked += 1
        if said != len(rows):
            if obs.unattributed:
                a.not_judged.append(
                    NotJudged(first.line, first.words, f"{obs.unattributed} indices unattributed")
                )
            else:
                label = f"{fn}({fld})" if fn else fld
                truth = f"{len(rows)} indices are {label}" + (
                    f" (obs[{_span_list([r.index for r in rows])}])" if rows else ""
                )
                docs = " + ".join(p.words for p in parts)
                a.find(FindingKind.PART_SIZE, where, docs, truth, space="observation")
        text = " ".join(p.text for p in parts)
        _component_order(a, where, text, rows)
        untabled = [r for r in rows if r.index not in covered and r.transform == "clip" and r.clip]
        if untabled and "clip" not in text.lower():
            a.checked += 1
            for bounds in dict.fromkeys(tuple(r.clip) for r in untabled if r.clip):
                idx = [r.index for r in untabled if r.clip and tuple(r.clip) == bounds]
                a.find(
                    FindingKind.TRANSFORM,
                    where,
                    first.words + " (no clipping said)",
                    f"obs[{_span_list(idx)}] are clipped to [{_num(bounds[0])}, {_num(bounds[1])}]",
                    indices=tuple(idx),
                    space="observation",
                )


def _span_list(indices: Sequence[int]) -> str:
    return ", ".join(span_text(lo, hi) for lo, hi in _spans(indices))


def _component_order(a: _Audit, where: _Where, text: str, rows: Sequence[ObsRow]) -> None:
    """ "(external forces - force x, y, z and torque x, y, z)": which comes first, against the
    components of the field's first rows."""
    comps = [r.component or "" for r in rows]
    if not comps or not any(c.startswith(_ROTATIONAL) for c in comps):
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
    truth_rot_first = comps[0].startswith(_ROTATIONAL)
    if docs_rot_first != truth_rot_first:
        block = ", ".join(dict.fromkeys(comps[:6]))
        a.find(
            FindingKind.COMPONENT_ORDER,
            where,
            m.group(0),
            f"each body's {rows[0].field} block is ({block})",
            space="observation",
        )


# --------------------------------------------------------------------------- action


def _action(a: _Audit, report: EnvReport, doc: ds.Doc, tables: list[ds.Table]) -> None:
    act = report.action
    if act is None:
        return
    names = _names(report)
    joint_types = {j.label: j.type for j in report.model.joints if j.named}
    actuators = {x.ctrl_adr: x for x in report.model.actuators}
    rows = {r.index: r for r in act.rows}
    prose = [ln for ln in doc.prose if _in(ACTION, ln)]
    _box_sizes(a, prose, act.size, "action")
    for claim in ds.box_claims(prose):
        lows = {r.low for r in act.rows}
        highs = {r.high for r in act.rows}
        if claim.conditional or len(lows) != 1 or len(highs) != 1:
            continue
        a.checked += 1
        if not (_close32(claim.low, lows.pop()) and _close32(claim.high, highs.pop())):
            a.find(
                FindingKind.ACTION_RANGE,
                _Where(claim.line, ACTION),
                claim.words,
                f"the action space is Box({_num(act.rows[0].low)}, {_num(act.rows[0].high)})",
                space="action",
            )
    for table in tables:
        parsed = 0
        cols = table.header
        for row in table.rows:
            where = _Where(row.line, table.section)
            indices = ds.parse_index(row.cells[0])
            if indices is None or indices == "excluded":
                a.unreadable(where, row.text, f"the Num cell {row.cells[0]!r} is not an index")
                continue
            parsed += 1
            for i in indices:
                if i not in rows:
                    a.checked += 1
                    a.find(
                        FindingKind.EXTRA_ROWS,
                        where,
                        row.cells[0],
                        f"the action has {act.size} entries",
                        indices=(i,),
                        space="action",
                    )
                    continue
                _check_action_row(a, names, joint_types, actuators, cols, row, where, rows[i])
        a.tables.append(
            TableSummary(table.line, table.section, "action", table.header, len(table.rows), parsed)
        )


def _check_action_row(
    a: _Audit,
    names: Mapping[str, str],
    joint_types: Mapping[str, str],
    actuators: Mapping[int, Any],
    cols: Sequence[str],
    row: ds.TableRow,
    where: _Where,
    truth: ActionRow,
) -> None:
    at = {"indices": (truth.index,), "space": "action"}
    accepted = {truth.target, truth.actuator if truth.actuator_named else None}
    for e in truth.effects:
        accepted |= {e.entity, e.target, e.base.entity if e.base else None}
    accepted.discard(None)
    for col in _name_columns(cols):
        cell = ds.parse_name(row.cells[col])
        a.checked += 1
        if cell is None:
            a.unreadable(where, row.cells[col], f"the {cols[col]!r} cell is not a name")
            continue
        if cell.name is None:
            continue
        for name in (cell.name, cell.paren):
            if name is not None and name not in names:
                truth_text = "no element of the model has this name" + (
                    f"; action {truth.index} drives {truth.target_type} {truth.target}"
                    if truth.target
                    else ""
                )
                a.find(FindingKind.NAME, where, name, truth_text, **at)
        if (
            accepted
            and cell.name in names
            and cell.name not in accepted
            and cell.paren not in accepted
        ):
            what = f"{truth.target_type} {truth.target}" if truth.target else ", ".join(accepted)
            a.find(
                FindingKind.ENTITY, where, cell.name, f"action {truth.index} drives {what}", **at
            )
    lo_col = _column(cols, "control min", "action min", "min")
    hi_col = _column(cols, "control max", "action max", "max")
    if lo_col is not None and hi_col is not None:
        lo, hi = ds.parse_number(row.cells[lo_col]), ds.parse_number(row.cells[hi_col])
        if lo is None or hi is None:
            a.unreadable(where, f"{row.cells[lo_col]} | {row.cells[hi_col]}", "not numbers")
        else:
            a.checked += 1
            if not (_close32(lo, truth.low) and _close32(hi, truth.high)):
                a.find(
                    FindingKind.ACTION_RANGE,
                    where,
                    f"[{_num(lo)}, {_num(hi)}]",
                    f"action {truth.index} is in [{_num(truth.low)}, {_num(truth.high)}]",
                    **at,
                )
    unit_col = _column(cols, "type (unit)", "unit")
    if unit_col is not None and row.cells[unit_col].strip() not in ("", "-"):
        unit = ds.parse_unit(row.cells[unit_col])
        if unit is None:
            a.unreadable(where, row.cells[unit_col], "the unit cell is not a known unit")
        elif unit.kind in ("torque", "force"):
            _action_unit(a, where, unit, truth, actuators.get(truth.index), at)
    type_col = _column(cols, "joint", "joint type")
    if type_col is not None and truth.target_type == "joint" and truth.target in joint_types:
        said = row.cells[type_col].strip().lower()
        if said in JOINT_TYPES:
            a.checked += 1
            if said != joint_types[truth.target]:
                a.find(
                    FindingKind.JOINT_TYPE,
                    where,
                    said,
                    f"joint {truth.target} is a {joint_types[truth.target]} joint",
                    **at,
                )


def _action_unit(
    a: _Audit, where: _Where, unit: ds.UnitCell, truth: ActionRow, actuator: Any, at: dict
) -> None:
    """A "torque (N m)" action: what the env turns it into."""
    if truth.mapping != "ctrl" or actuator is None:
        return
    a.checked += 1
    if actuator.gaintype != "fixed" or actuator.biastype != "none" or actuator.dyntype != "none":
        a.find(
            FindingKind.ACTION_UNIT,
            where,
            unit.words,
            f"the action is the control of a {actuator.gaintype}-gain actuator with "
            f"{actuator.biastype} bias and {actuator.dyntype} dynamics: the force depends on "
            "the state",
            **at,
        )
        return
    k = actuator.gear[0] * actuator.gain
    force_unit = actuator.force_unit
    if _same(k, 1.0) and (unit.unit is None or unit.unit == force_unit):
        return
    a.find(
        FindingKind.ACTION_UNIT,
        where,
        unit.words,
        f"the action is a control in [{_num(truth.low)}, {_num(truth.high)}]; the "
        f"{unit.kind} is {k:g} × action {force_unit} (gear {actuator.gear[0]:g}"
        + (f", gain {actuator.gain:g}" if not _same(actuator.gain, 1.0) else "")
        + ")",
        **at,
    )


# --------------------------------------------------------------------------- info, arguments


def _info(a: _Audit, report: EnvReport, doc: ds.Doc, raw: str) -> None:
    prose = [ln for ln in doc.prose if not _in(HISTORY, ln)]
    claims = ds.info_claims(prose)
    keys = report.reward.info_keys if report.reward is not None else ()
    if not keys:
        for c in claims:
            a.not_judged.append(NotJudged(c.line, c.key, "the report has no info keys"))
        return
    for c in claims:
        a.checked += 1
        if c.key not in keys:
            a.find(
                FindingKind.INFO_MISSING,
                _Where(c.line, next(ln.section for ln in prose if ln.number == c.line)),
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
                _Where(first.number, first.section),
                "(not named anywhere in the docstring)",
                f"info also has {', '.join(silent)}",
                space="info",
            )


def _arguments(
    a: _Audit,
    tables: list[ds.Table],
    defaults: Mapping[str, Any] | None,
    version: str | None,
    given: Mapping[str, Any],
) -> None:
    for table in tables:
        name_col = 0
        default_col = _column(table.header, "default")
        assert default_col is not None
        documented: set[str] = set()
        parsed = 0
        for row in table.rows:
            where = _Where(row.line, table.section)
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
            a.checked += 1
            if name not in defaults:
                a.find(
                    FindingKind.ARGUMENT_UNKNOWN,
                    where,
                    row.cells[name_col],
                    f"the constructor takes no argument {name!r}",
                    space="arguments",
                )
                continue
            ok, value = ds.parse_default(row.cells[default_col])
            if not ok:
                a.unreadable(where, row.cells[default_col], f"the default of {name} is no literal")
                continue
            if name in given:
                a.not_judged.append(NotJudged(row.line, name, "given as a kwarg in the report"))
                continue
            if not _same(value, defaults[name]):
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
        if defaults is not None:
            a.checked += 1
            silent = [n for n in defaults if n not in documented]
            if silent:
                a.find(
                    FindingKind.ARGUMENT_UNDOCUMENTED,
                    _Where(table.line, table.section),
                    "(not in the table)",
                    f"the constructor also takes {', '.join(silent)}",
                    space="arguments",
                )


# --------------------------------------------------------------------------- the whole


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


def compare(
    report: EnvReport,
    doc: ds.Doc,
    raw: str,
    *,
    defaults: Mapping[str, Any] | None,
    version: str | None,
) -> _Audit:
    """Every claim of ``doc`` (read from the docstring ``raw``) against ``report``.

    Args:
        report: the env's report.
        doc: the docstring, read (`mjinspect.audit.docstring.read_doc`).
        raw: the docstring's text, to look names up in.
        defaults: the constructor's arguments and their defaults (as ``gym.make`` passes
            them); None when unknown (their claims are then not judged).
        version: the audited id's version (``v4``), for rows marked "(`v4` only)".
    """
    a = _Audit()
    by_kind: dict[str, list[ds.Table]] = defaultdict(list)
    obs = report.observation
    boxed = obs is not None and not any(k.name for k in obs.keys)
    for table in doc.tables:
        kind = _kind_of(table)
        later = kind == "observation" and bool(by_kind["observation"])
        if boxed and later and "observation" not in table.context.lower():
            kind = "other"  # Reacher's table of reacher.xml's joints, below the real one
        by_kind[kind].append(table)
        if kind == "other":
            a.tables.append(
                TableSummary(table.line, table.section, "other", table.header, len(table.rows), 0)
            )
    _observation(a, report, doc, by_kind["observation"])
    _action(a, report, doc, by_kind["action"])
    _info(a, report, doc, raw)
    _arguments(a, by_kind["arguments"], defaults, version, report.target.kwargs)
    a.findings = _merge(a.findings)
    a.tables.sort(key=lambda t: t.line)
    return a
