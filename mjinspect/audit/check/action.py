"""The action's claims: the Box size and range said in prose, and each table row's names,
control range, unit (torque or force: what the env turns the action into) and joint type."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from mjinspect.audit import docstring as ds
from mjinspect.audit.check.commanded import (
    Commanded,
    Laws,
    bound_columns,
    check_bounds,
    check_servo_unit,
    commanded,
)
from mjinspect.audit.check.common import (
    ACTION,
    JOINT_TYPES,
    Checked,
    Where,
    box_sizes,
    close32,
    column,
    in_section,
    model_names,
    name_columns,
    num_text,
    same_value,
)
from mjinspect.audit.result import FindingKind, TableSummary
from mjinspect.introspect.report import ActionRow, EnvReport


def check_action(
    a: Checked,
    report: EnvReport,
    doc: ds.Doc,
    tables: list[ds.Table],
    laws: Callable[[], Laws] | None = None,
) -> None:
    """The action's claims: prose Box sizes and ranges, and every table row (see the module
    docstring); ``laws`` reads the actuators' force laws of the live env, called only when a
    table has a bound column or a position/velocity unit to judge (None: unknown)."""
    act = report.action
    if act is None:
        return
    names = model_names(report)
    joint_types = {j.label: j.type for j in report.model.joints if j.named}
    joints = {j.label: j for j in report.model.joints}
    actuators = {x.ctrl_adr: x for x in report.model.actuators}
    read: list[Laws] = []

    def meaning(row: ActionRow) -> Commanded | str:
        if not read:
            read.append(laws() if laws is not None else "the actuators' force laws were not read")
        return commanded(row, actuators, joints, read[0])

    rows = {r.index: r for r in act.rows}
    prose = [ln for ln in doc.prose if in_section(ACTION, ln)]
    box_sizes(a, prose, act.size, "action")
    for claim in ds.box_claims(prose):
        lows = {r.low for r in act.rows}
        highs = {r.high for r in act.rows}
        if claim.conditional or len(lows) != 1 or len(highs) != 1:
            continue
        a.checked += 1
        if not (close32(claim.low, lows.pop()) and close32(claim.high, highs.pop())):
            a.find(
                FindingKind.ACTION_RANGE,
                Where(claim.line, ACTION),
                claim.words,
                f"the action space is Box({num_text(act.rows[0].low)}, "
                f"{num_text(act.rows[0].high)})",
                space="action",
            )
    for table in tables:
        parsed = 0
        cols = table.header
        for row in table.rows:
            where = Where(row.line, table.section)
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
                _check_commanded(a, cols, row, where, rows[i], meaning)
        a.tables.append(
            TableSummary(table.line, table.section, "action", table.header, len(table.rows), parsed)
        )


def _check_action_row(
    a: Checked,
    names: Mapping[str, str],
    joint_types: Mapping[str, str],
    actuators: Mapping[int, Any],
    cols: Sequence[str],
    row: ds.TableRow,
    where: Where,
    truth: ActionRow,
) -> None:
    at = {"indices": (truth.index,), "space": "action"}
    accepted = {truth.target, truth.actuator if truth.actuator_named else None}
    for e in truth.effects:
        accepted |= {e.entity, e.target, e.base.entity if e.base else None}
    accepted.discard(None)
    for col in name_columns(cols):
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
    lo_col = column(cols, "control min", "action min", "min")
    hi_col = column(cols, "control max", "action max", "max")
    if lo_col is not None and hi_col is not None:
        lo, hi = ds.parse_number(row.cells[lo_col]), ds.parse_number(row.cells[hi_col])
        if lo is None or hi is None:
            a.unreadable(where, f"{row.cells[lo_col]} | {row.cells[hi_col]}", "not numbers")
        else:
            a.checked += 1
            if not (close32(lo, truth.low) and close32(hi, truth.high)):
                a.find(
                    FindingKind.ACTION_RANGE,
                    where,
                    f"[{num_text(lo)}, {num_text(hi)}]",
                    f"action {truth.index} is in [{num_text(truth.low)}, {num_text(truth.high)}]",
                    **at,
                )
    unit_col = column(cols, "type (unit)", "unit")
    if unit_col is not None and row.cells[unit_col].strip() not in ("", "-"):
        unit = ds.parse_unit(row.cells[unit_col])
        if unit is None:
            a.unreadable(where, row.cells[unit_col], "the unit cell is not a known unit")
        elif unit.kind in ("torque", "force"):
            _action_unit(a, where, unit, truth, actuators.get(truth.index), at)
    type_col = column(cols, "joint", "joint type")
    if type_col is not None and truth.target_type != "joint":
        _mocap_joint_type(a, names, cols, row, where, truth, type_col)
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


def _mocap_joint_type(
    a: Checked,
    names: Mapping[str, str],
    cols: Sequence[str],
    row: ds.TableRow,
    where: Where,
    truth: ActionRow,
    type_col: int,
) -> None:
    """A joint type said of a row whose name cell is the mocap body the action moves (Fetch's
    "robot0:mocap | hinge"): a mocap body has no joint, the action sets its position."""
    said = row.cells[type_col].strip().lower()
    if said not in JOINT_TYPES:
        return
    moved = {
        e.entity: e
        for e in truth.effects
        if e.entity_type == "body" and e.field.startswith("mocap")
    }
    cells = [ds.parse_name(row.cells[c]) for c in name_columns(cols)]
    body = next((c.name for c in cells if c is not None and c.name in moved), None)
    if body is None or names.get(body) != "body":
        return
    a.checked += 1
    e = moved[body]
    base = f", from the {e.base.field} of {e.base.entity}" if e.base is not None else ""
    a.find(
        FindingKind.JOINT_TYPE,
        where,
        said,
        f"{body} is a mocap body, not a joint: action {truth.index} moves its {e.field} "
        f"{e.component or ''} by {num_text(e.scale)} × action {e.unit} per step{base}".replace(
            "  ", " "
        ),
        indices=(truth.index,),
        space="action",
    )


def _check_commanded(
    a: Checked,
    cols: Sequence[str],
    row: ds.TableRow,
    where: Where,
    truth: ActionRow,
    meaning: Callable[[ActionRow], Commanded | str],
) -> None:
    """The row's bound columns and position/velocity unit against what its action commands
    (`mjinspect.audit.check.commanded`); the laws are read only when the row has one."""
    unit_col = column(cols, "type (unit)", "unit")
    unit = ds.parse_unit(row.cells[unit_col]) if unit_col is not None else None
    servo_unit = unit is not None and (
        unit.kind in ("position", "velocity")
        or (unit.kind is None and unit.unit in ("m", "rad", "m/s", "rad/s"))
    )
    if not bound_columns(cols) and not servo_unit:
        return
    what = meaning(truth)
    check_bounds(a, cols, row, where, truth, what)
    if servo_unit and unit is not None:
        check_servo_unit(a, where, unit, truth, what)


def _action_unit(
    a: Checked, where: Where, unit: ds.UnitCell, truth: ActionRow, actuator: Any, at: dict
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
    if same_value(k, 1.0) and (unit.unit is None or unit.unit == force_unit):
        return
    a.find(
        FindingKind.ACTION_UNIT,
        where,
        unit.words,
        f"the action is a control in [{num_text(truth.low)}, {num_text(truth.high)}]; the "
        f"{unit.kind} is {k:g} × action {force_unit} (gear {actuator.gear[0]:g}"
        + (f", gain {actuator.gain:g}" if not same_value(actuator.gain, 1.0) else "")
        + ")",
        **at,
    )
