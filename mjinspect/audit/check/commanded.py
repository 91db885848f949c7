"""What an action's bounds command: an action table's bound columns ("Angle Min/Max", "Position
Min/Max", "Velocity Min/Max", cells such as "-0.3 (m)") and its position/velocity unit cell, held
against the action's mapping to ``ctrl`` and the actuator's force law.

An action index that writes one control affinely (``ctrl = offset + scale·a``, the report's
``ctrl``/``affine`` mapping) commands, at its bounds, the controls ``offset + scale·low`` …
``offset + scale·high``, clamped to the actuator's ctrlrange when MuJoCo clamps it. What that
control means follows from the actuator's law (`mjinspect.introspect.laws`), never from the
env's name:

- a fixed gain ``kp`` with an affine bias ``b0 + b1·length + b2·velocity``, ``b1 < 0``: a
  position servo; at rest ``length = (b0 + kp·ctrl)/(−b1)`` (= ctrl for a true servo,
  ``b1 = −kp``), and the joint's position is ``length / gear``, within the joint's range when it is
  limited;
- ``b1 = 0``, ``b2 < 0``: a velocity servo, at rest ``velocity = (b0 + kp·ctrl)/(−b2) / gear``;
- anything else (a motor, a tendon or site transmission, a mixed or state-dependent mapping):
  the column's claim is listed as not judged, with why.

A documented bound agrees when it equals, to the digits the docstring gives, either the commanded
value or that value limited by the joint's range (the position the joint can hold).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from mjinspect.audit import docstring as ds
from mjinspect.audit.check.common import Checked, Where, num_text, same_value
from mjinspect.audit.result import FindingKind, NotJudged
from mjinspect.introspect.laws import ActuatorLaw
from mjinspect.introspect.report import ActionRow, Actuator, Joint

# a header "<quantity> Min" with its "<quantity> Max"; control/action bounds are the space's
_BOUND = re.compile(r"^(?P<q>[a-z][a-z ]*?)\s+(?P<end>min|max)(?:imum)?$")
_SPACE_BOUNDS = {"control", "action", ""}
_CELL = re.compile(
    r"^\s*(?P<num>[-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?)\s*(?:\((?P<unit>[^()]+)\))?\s*$"
)

Laws = Mapping[int, ActuatorLaw] | str  # the laws by ctrl index, or why they are unknown


@dataclass(frozen=True)
class BoundColumns:
    """A pair of bound columns: their indices and the quantity the header names."""

    low: int
    high: int
    quantity: str | None  # position, velocity, force, torque (ds.KINDS); None: not said


@dataclass(frozen=True)
class Commanded:
    """What an action's bounds command through its mapping and its actuator."""

    kind: str  # position, velocity
    low: float  # at the action's low bound (sorted: low ≤ high)
    high: float
    reach: tuple[float, float] | None  # limited by the joint's range, when it differs
    unit: str  # the joint's unit (m, rad) or its rate (m/s, rad/s)
    how: str  # the mapping and law, worded: "action −1…1 → ctrl 0.25·a → …"
    joint_range: tuple[float, float] | None = None  # a limited joint's, for a position


def bound_columns(header: Sequence[str]) -> list[BoundColumns]:
    """The header's bound-column pairs other than the action space's own (Control/Action)."""
    found: dict[str, dict[str, int]] = {}
    for i, h in enumerate(header):
        m = _BOUND.match(" ".join(h.strip().lower().split()))
        if m and m.group("q") not in _SPACE_BOUNDS:
            found.setdefault(m.group("q"), {})[m.group("end")] = i
    out = []
    for q, ends in found.items():
        if "min" in ends and "max" in ends:
            kind = ds.KINDS.get(q, ds.KINDS.get(q.split()[-1]))
            out.append(BoundColumns(ends["min"], ends["max"], kind))
    return out


def _cell(text: str) -> tuple[float, int, str | None] | None:
    """A bound cell: its number, the decimals written and its unit ("-0.3 (m)"), or None."""
    m = _CELL.match(text.replace("`", "").replace("$", "").lower())
    if not m:
        return None
    num = m.group("num")
    decimals = len(num.split(".")[1]) if "." in num else 0
    unit = m.group("unit")
    return float(num), decimals, ds.UNITS.get(unit.strip()) if unit else None


def _agrees(value: float, decimals: int, truth: float) -> bool:
    """The documented ``value`` is ``truth`` to the digits it gives (an integer to 0.005)."""
    tol = 0.5 * 10.0 ** (-decimals) if decimals else 0.005
    return abs(value - truth) <= tol + 1e-9 * max(1.0, abs(truth))


def _n(x: float) -> str:
    """A computed bound for the text: float noise (1e-17 for 0) dropped, 6 digits kept."""
    return num_text(0.0 if abs(x) < 1e-12 else float(f"{x:.6g}"))


def _affine(scale: float, offset: float, var: str) -> str:
    s = "" if same_value(scale, 1.0) else f"{scale:g}·"
    if same_value(offset, 0.0):
        return f"{s}{var}"
    return f"{s}{var} {'+' if offset > 0 else '−'} {abs(offset):g}"


def commanded(
    truth: ActionRow, actuators: Mapping[int, Actuator], joints: Mapping[str, Joint], laws: Laws
) -> Commanded | str:
    """What action ``truth``'s bounds command (`Commanded`), or why it is not known."""
    i = truth.index
    effects = truth.effects
    if truth.mapping not in ("ctrl", "affine") or len(effects) != 1:
        return f"action {i}'s mapping is {truth.mapping!r}, not one affine control"
    e = effects[0]
    if e.field != "ctrl" or e.base is not None or e.offset_varies or e.shared_with:
        return f"action {i} is not one affine control of its own (it moves {e.field}[{e.element}])"
    act = actuators.get(e.element)
    if act is None or act.ctrl_num != 1:
        return f"ctrl[{e.element}] is not the single control of an actuator"
    joint = joints.get(act.target) if act.trntype == "joint" else None
    if joint is None or joint.type not in ("hinge", "slide"):
        return f"actuator {act.label} drives {act.trntype} {act.target}, not a hinge or slide joint"
    if isinstance(laws, str):
        return laws
    law = laws.get(act.ctrl_adr)
    if law is None:
        return f"the force law of actuator {act.label} was not read"
    c = sorted((e.offset + e.scale * truth.low, e.offset + e.scale * truth.high))
    ctrl_text = f"ctrl = {_affine(e.scale, e.offset, 'a')}"
    for bounds, why in (
        (e.clip, "clipped by the env"),
        (act.ctrlrange if law.clamped else None, f"clamped to {act.label}'s ctrlrange"),
    ):
        if bounds is not None and (c[0] < bounds[0] or c[1] > bounds[1]):
            c = [min(max(c[0], bounds[0]), bounds[1]), max(min(c[1], bounds[1]), bounds[0])]
            ctrl_text += f", {why}"
    kp, (b0, b1, b2) = law.gainprm[0], law.biasprm
    gear = act.gear[0]
    fixed = law.gaintype == "fixed" and law.dyntype == "none" and kp > 0 and gear != 0
    if not fixed or law.biastype != "affine":
        return (
            f"actuator {act.label} has {law.gaintype} gain, {law.biastype} bias and "
            f"{law.dyntype} dynamics: its control is not a position or velocity target"
        )
    if b1 < 0 and b2 <= 0:
        kind, k, unit, var = "position", -b1, joint.unit, "qpos"
    elif b1 == 0 and b2 < 0:
        kind, k, unit, var = "velocity", -b2, f"{joint.unit}/s", "qvel"
    else:
        return (
            f"actuator {act.label}'s bias {law.biasprm} is neither a position nor a velocity "
            "servo's"
        )
    lo, hi = sorted((b0 + kp * x) / k / gear for x in c)
    exact = same_value(kp, k) and same_value(b0, 0.0) and same_value(gear, 1.0)
    law_text = (
        f"target of the {kind} servo {act.label} on {joint.type} {joint.label}"
        if exact
        else f"{act.label}, force {kp:g}·ctrl − {k:g}·{var}"
        + (f" {'+' if b0 > 0 else '−'} {abs(b0):g}" if b0 else "")
        + f" on {joint.type} {joint.label}"
        + (f" (gear {gear:g})" if not same_value(gear, 1.0) else "")
        + f": at rest {var} = {_affine(kp / k / gear, b0 / k / gear, 'ctrl')}"
    )
    reach = None
    if kind == "position" and joint.limited and joint.range is not None:
        r = (max(lo, joint.range[0]), min(hi, joint.range[1]))
        if r[0] <= r[1] and not (same_value(r[0], lo) and same_value(r[1], hi)):
            reach = r
    how = (
        f"action {num_text(truth.low)}…{num_text(truth.high)} → {ctrl_text} "
        f"({_n(c[0])}…{_n(c[1])}) → {law_text}: {_n(lo)}…{_n(hi)} {unit}"
    )
    if reach is not None:
        how += f", limited by the joint's range to {_n(reach[0])}…{_n(reach[1])} {unit}"
    joint_range = joint.range if kind == "position" and joint.limited else None
    return Commanded(kind, lo, hi, reach, unit, how, joint_range)


def check_bounds(
    a: Checked,
    cols: Sequence[str],
    row: ds.TableRow,
    where: Where,
    truth: ActionRow,
    what: Commanded | str,
) -> None:
    """Each bound-column pair of the row against what the action's bounds command."""
    at: dict[str, Any] = {"indices": (truth.index,), "space": "action"}
    for pair in bound_columns(cols):
        lo_text, hi_text = row.cells[pair.low], row.cells[pair.high]
        docs = f"{cols[pair.low]} {lo_text}, {cols[pair.high]} {hi_text}"
        lo, hi = _cell(lo_text), _cell(hi_text)
        if lo is None or hi is None:
            a.unreadable(where, f"{lo_text} | {hi_text}", "the bound cells are not numbers")
            continue
        if isinstance(what, str):
            a.not_judged.append(NotJudged(row.line, docs, what))
            continue
        cell_units = {u for u in (lo[2], hi[2]) if u is not None}
        said = pair.quantity or ("position" if cell_units & {"m", "rad"} else None)
        if said != what.kind:
            a.not_judged.append(
                NotJudged(row.line, docs, f"the columns do not say a {what.kind}; {what.how}")
            )
            continue
        a.checked += 1
        ranges = [(what.low, what.high)] + ([what.reach] if what.reach else [])
        fits = any(_agrees(lo[0], lo[1], r[0]) and _agrees(hi[0], hi[1], r[1]) for r in ranges)
        if not fits:
            how = what.how
            jr = what.joint_range
            if jr is not None and _agrees(lo[0], lo[1], jr[0]) and _agrees(hi[0], hi[1], jr[1]):
                how += (
                    f"; {_n(jr[0])}…{_n(jr[1])} {what.unit} is the joint's range, which the "
                    "action does not command"
                )
            a.find(FindingKind.ACTION_TARGET_RANGE, where, docs, how, **at)
        elif cell_units and cell_units != {what.unit}:
            a.find(
                FindingKind.ACTION_UNIT,
                where,
                docs,
                f"the {what.kind} is in {what.unit}; {what.how}",
                **at,
            )


def check_servo_unit(
    a: Checked, where: Where, unit: ds.UnitCell, truth: ActionRow, what: Commanded | str
) -> None:
    """A position or velocity unit cell ("angle (rad)", "rad/s") against what the action
    commands."""
    kind = unit.kind or {"m": "position", "rad": "position", "m/s": "velocity"}.get(
        unit.unit or "", "velocity" if unit.unit == "rad/s" else None
    )
    if kind not in ("position", "velocity"):
        return
    if isinstance(what, str):
        a.not_judged.append(NotJudged(where.line, unit.words, what))
        return
    a.checked += 1
    if kind != what.kind or (unit.unit is not None and unit.unit != what.unit):
        a.find(
            FindingKind.ACTION_UNIT,
            where,
            unit.words,
            f"the action commands a {what.kind} in {what.unit}: {what.how}",
            indices=(truth.index,),
            space="action",
        )
