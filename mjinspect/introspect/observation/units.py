"""The unit of every observation row, computed from what it reads and how, and the one form of a
difference, whose operands are named in the order of its value: `finalize`.

Fits (`fit`, `derived`) say *what* an index reads; this module says what unit the value has and
puts differences in one canonical form, in one place, for every row kind. `finalize` runs where a
layout is finished (`probe.derive`, `verify.observation_report`), so the report's rows, their
column names (`mjinspect.columns`), explain lines, Markdown and ``diff`` all read the same rows.

**Units.** ``u`` is the unit of the quantity a row reads: the catalogue's unit of its ``MjData``
element (`fields.Semantics`), or of the quantity MuJoCo derives (`derived.unit`: a velocity m/s
or rad/s, Euler angles rad, a quaternion unitless, a relative position or a distance m). Then:

- identity, clip, offset: ``u`` (a clip and an offset do not change what is counted);
- sin, cos, log1p, arcsinh, indicator: ``unitless``;
- a difference: ``u`` when both operands have unit ``u``, else ``-``;
- a scale ``k`` (scale, affine, a scaled difference or derived quantity; the sign of ``k`` is
  the name's and the formula's business, not the unit's), with ``|k| ≠ 1``:

  - ``|k|`` is one step of the env (`step_durations`: ``env.unwrapped.dt`` checked to be a whole
    number of the model's ``timestep``s, or the step measured by stepping the env) and ``u`` a
    rate: per step, the displacement over one step (``m/s`` → ``m/step``, ``rad/s`` →
    ``rad/step``, ``m/s²`` → ``m/s/step``); a quantity that is no rate times a step: ``u·s``;
  - the value is the difference of two points rigidly attached to one body (no joint and no
    mocap between them), or one's position relative to the other, and ``|k| = 1/L`` with ``L``
    their fixed distance in the model: ``unitless`` (a component of the unit vector from one to
    the other: Adroit's pen orientation);
  - ``u`` unitless: ``unitless``; ``u`` unknown (``-``): ``-``;
  - otherwise the quantity divided by a constant of its own kind, ``1/|k|``, which is a ratio:
    ``unitless (÷ 0.1 m)`` for a length times 10.

- a linear combination: a pair of opposite terms on two rigidly attached points weighted
  ``±1/L`` is ``unitless`` as above, every other term by the scale rule; the row has their
  common unit, or, where they differ, the common unit of the quantities (a weighted sum), else
  ``-``;
- the previous step's value of an index: that index's unit;
- an env attribute, a constant, an unattributed index: ``-`` (nothing says what they count).

No derivation is the angle of a quaternion yet; an angle derived would be ``rad`` (as Euler
angles are).

**Differences follow the sign.** A difference ``s·(a − b)`` fitted with ``s < 0`` is
``|s|·(b − a)``: its operands are swapped and its scale made positive, so that the row, its name
(``vel.object0-robot0:grip.lin_x``) and every text read in the order of the value. The same holds
for a derived difference (``derivation`` − ``derivation_minus``) and for a linear row of two
opposite terms (the positive one first). The swap is exact in floating point, and the layout is
verified after it.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Collection, Sequence

import gymnasium
import mujoco
import numpy as np

from mjinspect.introspect.numbers import shortest_decimal
from mjinspect.introspect.observation.derived import component_name
from mjinspect.introspect.observation.derived import unit as quantity_unit
from mjinspect.introspect.observation.fields import Field, Semantics, catalogue
from mjinspect.introspect.report import Derivation, DerivationKind, Minus, ObsRow, Term, Transform

__all__ = [
    "Geometry",
    "canonical",
    "finalize",
    "per_step",
    "row_unit",
    "scaled_unit",
    "step_durations",
]

_RTOL = 1e-7  # a scale equal to a step or to 1/L: the fits' own precision (`derived._RTOL`)
_UNITLESS = "unitless"
_UNKNOWN = "-"
_CHANGES_NOTHING = (Transform.IDENTITY, Transform.CLIP, Transform.OFFSET)
_TO_NUMBER = (
    Transform.SIN,
    Transform.COS,
    Transform.LOG1P,
    Transform.ARCSINH,
    Transform.INDICATOR,
)
_KEEP = (Transform.ATTRIBUTE, Transform.CONSTANT, Transform.UNATTRIBUTED)
# MjData fields holding one point per entity, and the entity kind.
_POINTS = {"xpos": "body", "xipos": "body", "site_xpos": "site", "geom_xpos": "geom"}
_RATE = re.compile(r"^(?P<quantity>.+)/s(?P<squared>²?)$")
_SOURCE = re.compile(r"(.*)\[(\d+)\]")


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= _RTOL * max(abs(a), abs(b))


def _text(value: float) -> str:
    """``value`` as a short decimal: ``0.1``, ``25``."""
    short = format(value, "g")
    return short if float(short) == value else repr(value)


# --------------------------------------------------------------------------- steps


def step_durations(
    env: gymnasium.Env, model: mujoco.MjModel, measured: float | None = None
) -> tuple[float, ...]:
    """The durations, in seconds, of one step of ``env``: what a rate times one step is per.

    Args:
        env: the env.
        model: its compiled model.
        measured: the step measured by stepping the env (its MuJoCo steps counted, times the
            model's timestep), when the caller has it.

    Returns:
        ``env.unwrapped.dt`` when it is a whole number (≥ 1) of ``model.opt.timestep``s (the
        env's own control step, computed by Gymnasium from the model), and ``measured``; an
        empty tuple when neither is known.
    """
    out: list[float] = []
    timestep = float(model.opt.timestep)
    try:
        declared = float(env.unwrapped.dt)  # type: ignore[attr-defined]
    except Exception:  # noqa: BLE001 - an env without dt, or whose dt raises
        declared = math.nan
    if math.isfinite(declared) and declared > 0 and timestep > 0:
        n = round(declared / timestep)
        if n >= 1 and _close(n * timestep, declared):
            out.append(declared)
    if measured is not None and math.isfinite(measured) and measured > 0:
        out += [] if any(_close(measured, d) for d in out) else [float(measured)]
    return tuple(out)


def per_step(unit: str) -> str:
    """``u`` × one step: ``m/s`` → ``m/step``, ``m/s²`` → ``m/s/step``, ``m`` → ``m·s``."""
    m = _RATE.match(unit)
    if m is None:
        return f"{unit}·s"
    return f"{m['quantity']}/s/step" if m["squared"] else f"{m['quantity']}/step"


def scaled_unit(
    unit: str, scale: float | None, steps: Collection[float], length: float | None = None
) -> str:
    """The unit of ``scale · q`` for a quantity ``q`` of ``unit`` (see the module docstring).

    Args:
        unit: the unit of ``q``.
        scale: the factor (None: 1).
        steps: the env's step durations (`step_durations`).
        length: the fixed distance ``L`` between two rigidly attached points when ``q`` is their
            difference (or one's position relative to the other), else None.
    """
    if scale is None or abs(scale) == 1.0 or unit == _UNKNOWN:
        return unit
    k = abs(scale)
    if unit == _UNITLESS:
        return _UNITLESS
    if any(_close(k, step) for step in steps):
        return per_step(unit)
    if length is not None and length > 0 and _close(k * length, 1.0):
        return _UNITLESS
    ratio = shortest_decimal(1.0 / k, lambda v: v != 0 and _close(1.0 / v, k), max_digits=15)
    return f"{_UNITLESS} (÷ {_text(ratio)} {unit})"


# --------------------------------------------------------------------------- geometry


class Geometry:
    """What finalizing needs of a model: every element's unit and meaning, and the points that
    are rigidly attached to one another with their fixed distances."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        data = mujoco.MjData(model)
        mujoco.mj_kinematics(model, data)  # any state: rigid distances do not depend on it
        self._data = data
        self.semantics = Semantics(model)
        self.fields: dict[str, Field] = {f.name: f for f in catalogue(model, data)}

    def unit(self, field: str | None, element: int | None) -> str | None:
        """The catalogue's unit of ``MjData.<field>[element]``; None for a field not in it."""
        if field is None or element is None or field not in self.fields:
            return None
        return self.semantics.of(self.fields[field], element).unit

    def _root(self, body: int) -> int:
        """The body ``body`` moves with: up the tree while a body has no joint and no mocap."""
        m = self.model
        while body > 0 and int(m.body_jntnum[body]) == 0 and int(m.body_mocapid[body]) < 0:
            body = int(m.body_parentid[body])
        return body

    def _point(self, kind: str, index: int, field: str | None = None) -> tuple[int, np.ndarray]:
        """(the body it moves with, its position) of a body, site or geom."""
        m, d = self.model, self._data
        if kind == "site":
            return self._root(int(m.site_bodyid[index])), d.site_xpos[index]
        if kind == "geom":
            return self._root(int(m.geom_bodyid[index])), d.geom_xpos[index]
        return self._root(index), (d.xipos if field == "xipos" else d.xpos)[index]

    def rigid_distance(
        self, a: tuple[str, int, str | None], b: tuple[str, int, str | None]
    ) -> float | None:
        """The fixed distance between two points (kind, index, field) that move with one body;
        None when they can move apart or coincide."""
        (root_a, pa), (root_b, pb) = self._point(*a), self._point(*b)
        if root_a != root_b:
            return None
        distance = float(np.linalg.norm(pa - pb))
        return distance if distance > 0 else None

    def element_point(self, field: str, element: int) -> tuple[tuple[str, int, str], int] | None:
        """((kind, index, field), component) of a point field's element, else None."""
        kind = _POINTS.get(field)
        if kind is None or field not in self.fields:
            return None
        index, component = divmod(element, 3)
        return (kind, index, field), component


# --------------------------------------------------------------------------- units


def _difference_length(row: ObsRow, geo: Geometry) -> float | None:
    """``L`` when a difference row subtracts one component of two rigidly attached points."""
    if row.field is None or row.element is None or row.minus is None:
        return None
    plus = geo.element_point(row.field, row.element)
    minus = geo.element_point(row.minus.field, row.minus.element)
    if plus is None or minus is None or plus[1] != minus[1]:
        return None
    return geo.rigid_distance(plus[0], minus[0])


def _derived_unit(row: ObsRow, geo: Geometry, steps: Collection[float]) -> str:
    d = row.derivation
    assert d is not None
    base = quantity_unit(d)
    length = None
    if row.derivation_minus is not None:
        if quantity_unit(row.derivation_minus) != base:
            base = _UNKNOWN
    elif d.kind in (DerivationKind.RELATIVE, DerivationKind.DISTANCE) and d.ref_type is not None:
        assert d.ref is not None
        length = geo.rigid_distance((d.obj_type, d.obj, None), (d.ref_type, d.ref, None))
    return scaled_unit(base, row.scale, steps, length)


def _linear_unit(row: ObsRow, geo: Geometry, steps: Collection[float]) -> str:
    terms = list(row.terms or ())
    bases = [geo.unit(t.field, t.element) or _UNKNOWN for t in terms]
    units: set[str] = set()
    paired: set[int] = set()
    for i, ti in enumerate(terms):
        for j in range(i + 1, len(terms)):
            tj = terms[j]
            if i in paired or j in paired or not _close(ti.weight, -tj.weight):
                continue
            pi, pj = (
                geo.element_point(ti.field, ti.element),
                geo.element_point(tj.field, tj.element),
            )
            if pi is None or pj is None or pi[1] != pj[1]:
                continue
            length = geo.rigid_distance(pi[0], pj[0])
            if length is not None and _close(abs(ti.weight) * length, 1.0):
                units.add(_UNITLESS)
                paired |= {i, j}
    for n, t in enumerate(terms):
        if n not in paired:
            units.add(scaled_unit(bases[n], t.weight, steps))
    if len(units) == 1:
        return units.pop()
    quantities = set(bases)
    return quantities.pop() if len(quantities) == 1 else _UNKNOWN


def row_unit(row: ObsRow, geo: Geometry, steps: Collection[float]) -> str:
    """The unit of one row that is not a previous-step copy (see the module docstring)."""
    t = row.transform
    if t in _KEEP or t == Transform.PREVIOUS:
        return row.unit
    if t in _TO_NUMBER:
        return _UNITLESS
    if t == Transform.LINEAR:
        return _linear_unit(row, geo, steps)
    if t == Transform.DERIVED:
        return _derived_unit(row, geo, steps) if row.derivation is not None else row.unit
    base = geo.unit(row.field, row.element)
    if base is None:
        return row.unit
    if t in _CHANGES_NOTHING:
        return base
    length = None
    if t == Transform.DIFFERENCE and row.minus is not None:
        if geo.unit(row.minus.field, row.minus.element) != base:
            base = _UNKNOWN
        length = _difference_length(row, geo)
    if t in (Transform.SCALE, Transform.AFFINE, Transform.DIFFERENCE):
        return scaled_unit(base, row.scale, steps, length)
    return row.unit


# --------------------------------------------------------------------------- signs


def _positive(scale: float) -> float | None:
    return None if -scale == 1.0 else -scale


def canonical(row: ObsRow, geo: Geometry) -> ObsRow:
    """``row`` with a difference's operands in the order of its value (see the module
    docstring); any other row unchanged."""
    t = row.transform
    if t == Transform.DIFFERENCE and row.minus is not None and (row.scale or 0.0) < 0:
        m = row.minus
        if m.field not in geo.fields or row.field is None or row.element is None:
            return row
        meaning = geo.semantics.of(geo.fields[m.field], m.element)
        return dataclasses.replace(
            row,
            field=m.field,
            element=m.element,
            entity=meaning.entity,
            entity_type=meaning.entity_type,
            component=meaning.component,
            minus=Minus(field=row.field, element=row.element, entity=row.entity or "-"),
            scale=_positive(row.scale or 0.0),
        )
    if t == Transform.DERIVED and row.derivation_minus is not None and (row.scale or 0.0) < 0:
        first: Derivation = row.derivation_minus
        return dataclasses.replace(
            row,
            derivation=first,
            derivation_minus=row.derivation,
            entity=first.label,
            entity_type=first.obj_type,
            component=component_name(first),
            scale=_positive(row.scale or 0.0),
        )
    if t == Transform.LINEAR and row.terms is not None and len(row.terms) == 2:
        a, b = row.terms
        if a.weight < 0 < b.weight:
            terms: tuple[Term, ...] = (b, a)
            return dataclasses.replace(row, terms=terms)
    return row


# --------------------------------------------------------------------------- rows


def finalize(
    rows: Sequence[ObsRow], model: mujoco.MjModel, steps: Collection[float]
) -> tuple[ObsRow, ...]:
    """``rows`` with every difference in the order of its value and every unit computed from
    what the row reads and how (the module docstring gives the rules).

    Idempotent: units are computed from the model, never from a row's current unit.

    Args:
        rows: a layout in the flattened observation's order (each row naming its key).
        model: the env's compiled model.
        steps: the env's step durations (`step_durations`).
    """
    geo = Geometry(model)
    out = [canonical(r, geo) for r in rows]
    out = [dataclasses.replace(r, unit=row_unit(r, geo, steps)) for r in out]
    where = {(r.key, r.index): n for n, r in enumerate(out)}
    for n, r in enumerate(out):
        if r.transform != Transform.PREVIOUS or r.source is None:
            continue
        m = _SOURCE.fullmatch(r.source)
        if m is None:
            continue
        key = None if m.group(1) == "obs" else m.group(1)
        j = where.get((key, int(m.group(2))))
        if j is not None and out[j].transform != Transform.PREVIOUS:
            out[n] = dataclasses.replace(r, unit=out[j].unit)
    return tuple(out)
