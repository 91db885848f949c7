"""One line of text per observation index: what ``mjinspect obs`` prints for a layout row.

``obs[27] = clip(cfrc_ext[1].torque_x, -1, 1) — body torso, N·m``. This formats an ``ObsRow``
that the introspection layer derived; it reads nothing from a model or an env. The only thing it
takes from the introspection layer is MuJoCo's field catalogue (numbers per entity and component
order of each ``MjData`` array), which a row does not carry: ``element`` is a flat index.
"""

from __future__ import annotations

import math

from mjinspect.introspect.observation.fields import FIELD_SIZES, VECTOR_FIELDS, entity_kind
from mjinspect.introspect.report import ObsRow, Transform
from mjinspect.render.fmt import derived, entity, step_path

__all__ = ["explain"]

_WIDTH = {name: width for name, (_, width) in FIELD_SIZES.items()}


def _num(value: float) -> str:
    """The shortest text that reads back as ``value`` exactly: a clip bound or factor as the env
    wrote it (``-1``, ``0.25``), not rounded to a few digits as ``fmt.num`` does."""
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    short = format(value, "g")
    return short if float(short) == value else repr(float(value))


def _ref(field: str, element: int, component: str | None) -> tuple[str, bool]:
    """``cfrc_ext[1].torque_x`` for per-entity vectors, ``qvel[3]`` for scalars (then True)."""
    width = _WIDTH.get(field, 1)
    if width > 1 and component:
        return f"{field}[{element // width}].{component}", False
    return f"{field}[{element}]", True


def _component_of(field: str, element: int, fallback: str | None) -> str | None:
    """The component of a vector field's element from MuJoCo's order; ``fallback`` otherwise."""
    width = _WIDTH.get(field, 1)
    if field in VECTOR_FIELDS and width == len(VECTOR_FIELDS[field][0]):
        return VECTOR_FIELDS[field][0][element % width]
    return fallback


def explain(row: ObsRow) -> str:
    """One line saying where an observation index comes from.

    ``obs[27] = clip(cfrc_ext[1].torque_x, -1, 1) — body torso, N·m``,
    ``obs[5] = qvel[3] (hip_1 angular velocity) — joint hip_1, rad/s``; ``[dead: <rule>]`` at the
    end of an index proved dead (the `DeadRule` that proved it), ``[idle]`` at the end of one that
    merely stayed still along the rollout; ``obs[k] = unattributed`` where the source is unknown.
    Formats the row only.

    Args:
        row: one row of a layout (as from ``mjinspect.introspect.observation.derive_layout``).

    What ``step()`` does after the observer follows the source (``; step() clips to [lo, hi]``).

    Returns:
        The line, without a newline.
    """
    line = _line(row)
    step = step_path(row)
    if not step:
        return line
    mark = _mark(row)
    return line.removesuffix(mark) + step + mark


def _mark(row: ObsRow) -> str:
    """The row's liveness marker: `` [dead: RULE]``, `` [idle]`` or nothing."""
    rule = getattr(row, "dead_rule", None)
    if row.dead:
        return f" [dead: {rule}]" if rule else " [dead]"
    return " [idle]" if getattr(row, "idle", False) else ""


def _line(row: ObsRow) -> str:
    dead = _mark(row)
    name = (
        f"{row.key}[{row.index}]" if getattr(row, "key", None) is not None else f"obs[{row.index}]"
    )
    if row.transform == Transform.UNATTRIBUTED:
        why = f" ({row.note})" if getattr(row, "note", None) else ""
        return f"{name} = unattributed{why}{dead}"
    if row.transform == Transform.CONSTANT:
        return f"{name} = {_num(row.offset)} (constant){dead}"
    if row.transform == Transform.ATTRIBUTE:
        return f"{name} = env.unwrapped.{row.source} (an env attribute, not in MjData){dead}"
    if row.transform == Transform.PREVIOUS:
        return f"{name} = the previous step's {row.source}{dead}"
    if row.transform == Transform.DERIVED and getattr(row, "derivation", None) is not None:
        return f"{name} = {derived(row)} — {row.unit}{dead}"
    if row.transform == Transform.LINEAR and row.terms:
        expr = " ".join(
            f"{'−' if t.weight < 0 else '+'} {_num(abs(t.weight))} · {t.field}[{t.element}]"
            for t in row.terms
        ).removeprefix("+ ")
        if row.offset is not None:
            expr += f" {'−' if row.offset < 0 else '+'} {_num(abs(row.offset))}"
        owners = ", ".join(dict.fromkeys(str(t.entity) for t in row.terms))
        return f"{name} = {expr} — {owners}, {row.unit}{dead}"
    if row.field is None or row.element is None:
        return f"{name} = {row.transform}{dead}"
    ref, scalar = _ref(row.field, row.element, row.component)
    what = f"{row.entity} {row.component}" if row.entity else (row.component or "")
    if row.transform in (Transform.SIN, Transform.COS, Transform.LOG1P, Transform.ARCSINH):
        expr = f"{row.transform}({ref})"
    elif row.transform == Transform.CLIP and row.clip is not None:
        expr = f"clip({ref}, {_num(row.clip[0])}, {_num(row.clip[1])})"
    elif row.transform in (Transform.SCALE, Transform.AFFINE) and row.scale is not None:
        expr = f"{_num(row.scale)} · {ref}"
    elif row.transform == Transform.INDICATOR and row.threshold is not None:
        high = (row.offset or 0.0) + (row.scale if row.scale is not None else 1.0)
        expr = f"{_num(high)} if {ref} > {_num(row.threshold)} else {_num(row.offset or 0.0)}"
    elif row.transform == Transform.DIFFERENCE and row.minus is not None:
        minus_component = _component_of(row.minus.field, row.minus.element, row.component)
        minus_ref, _ = _ref(row.minus.field, row.minus.element, minus_component)
        expr = f"{ref} − {minus_ref}"
        if row.scale is not None:
            expr = f"{_num(row.scale)} · ({expr})"
        what = f"{row.entity} {row.component} − {row.minus.entity} {minus_component}"
    else:
        expr = ref
    note = f" ({what})" if scalar and row.entity else ""
    owner = entity(row.entity_type, row.entity) if row.entity_type else ""
    if row.transform == Transform.DIFFERENCE and row.minus is not None and row.entity_type:
        kind = entity_kind(row.minus.field) or row.entity_type
        owner = f"{owner} − {entity(kind, row.minus.entity)}"
    offset = getattr(row, "offset", None)
    if offset is not None and row.transform != Transform.INDICATOR:
        expr = f"{expr} {'−' if offset < 0 else '+'} {_num(abs(offset))}"
    tail = f"{owner}, {row.unit}" if owner else row.unit
    return f"{name} = {expr}{note} — {tail}{dead}"
