"""Model parameters of two reports: counts, options, bodies, joints, actuators and tendons
(matched by label), and what each action index drives (from the action layouts)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from mjinspect.diff.values import Change, by_label, same, value_changes
from mjinspect.introspect.report import ActionReport, ActionRow, EnvReport

COUNTS = ("nbody", "njnt", "nq", "nv", "nu", "ngeom", "nsite", "ntendon", "nsensor")
"""The model counts a version page sets side by side."""

OPTIONS = (
    "timestep",
    "frame_skip",
    "dt",
    "max_episode_steps",
    "integrator",
    "solver",
    "iterations",
    "cone",
    "gravity",
    "wind",
    "density",
    "viscosity",
)
"""The options (and env step settings) compared."""

_JOINT = (
    "type",
    "qpos_adr",
    "dof_adr",
    "limited",
    "range",
    "damping",
    "armature",
    "stiffness",
    "frictionloss",
)
_ACTUATOR = (
    "trntype",
    "target",
    "gear",
    "ctrlrange",
    "forcerange",
    "generalized_force_range",
    "gaintype",
    "biastype",
)


@dataclass(frozen=True)
class CountPair:
    """One model count (``nbody``, ``nq`` …) on both sides."""

    name: str
    a: int
    b: int


def count_pairs(a: EnvReport, b: EnvReport) -> tuple[CountPair, ...]:
    """The `COUNTS` of both models."""
    return tuple(
        CountPair(name, getattr(a.model.counts, name), getattr(b.model.counts, name))
        for name in COUNTS
    )


def model_changes(a: EnvReport, b: EnvReport) -> list[Change]:
    """Counts, options, bodies, joints, actuators and tendons that differ."""
    ma, mb = a.model, b.model
    out = value_changes("model", "counts", vars(ma.counts), vars(mb.counts))
    out += value_changes(
        "option",
        "options",
        {k: getattr(ma.options, k) for k in OPTIONS},
        {k: getattr(mb.options, k) for k in OPTIONS},
    )
    out += by_label("body", ma.bodies, mb.bodies, ("mass", "inertia", "pos", "parent"))
    out += by_label("joint", ma.joints, mb.joints, _JOINT)
    out += by_label("actuator", ma.actuators, mb.actuators, _ACTUATOR)
    out += by_label("tendon", ma.tendons, mb.tendons, ("kind", "range", "stiffness", "damping"))
    return out


def _drives(row: ActionRow) -> tuple[str, ...]:
    """What an action index moves, entry by entry: ``ctrl hip_4``, ``mocap_pos robot0:mocap x``."""
    out = []
    for e in row.effects:
        what = e.entity if e.entity is not None else str(e.element)
        out.append(" ".join(x for x in (e.field, what, e.component) if x))
    return tuple(out)


def _offsets(row: ActionRow) -> tuple[float | None, ...]:
    """Each effect's offset; None where it follows a state the step reads (``offset_varies``)."""
    return tuple(None if e.offset_varies else e.offset for e in row.effects)


def _bounds(row: ActionRow) -> tuple[float | None, float | None]:
    """The action space bounds; None for an unprobed space's NaN."""
    return (
        None if math.isnan(row.low) else row.low,
        None if math.isnan(row.high) else row.high,
    )


def _layout_changes(a: ActionReport, b: ActionReport) -> list[Change]:
    """Action index by index, from the two probed layouts: how it maps, what it moves, its
    scales and offsets, its bounds."""
    out = []
    for i in range(max(a.size, b.size)):
        x = a.rows[i] if i < len(a.rows) else None
        y = b.rows[i] if i < len(b.rows) else None
        item = f"action {i}"
        if x is None or y is None:
            dx = None if x is None else _drives(x)
            dy = None if y is None else _drives(y)
            out.append(Change("action", item, "drives", dx, dy))
            continue
        values = {
            "mapping": (x.mapping, y.mapping),
            "drives": (_drives(x), _drives(y)),
            "scale": (tuple(e.scale for e in x.effects), tuple(e.scale for e in y.effects)),
            "offset": (_offsets(x), _offsets(y)),
            "bounds": (_bounds(x), _bounds(y)),
        }
        for attr, (va, vb) in values.items():
            if not same(va, vb):
                out.append(Change("action", item, attr, va, vb))
    return out


def _ctrl_changes(a: EnvReport, b: EnvReport) -> list[Change]:
    """Control by control, for a model file (its actions are its controls): the actuator's
    target, gear, ctrlrange and force range."""
    acts_a, acts_b = a.model.actuators, b.model.actuators
    out = []
    for i in range(max(len(acts_a), len(acts_b))):
        x = acts_a[i] if i < len(acts_a) else None
        y = acts_b[i] if i < len(acts_b) else None
        item = f"action {i}"
        if x is None or y is None:
            target_a = None if x is None else x.target
            target_b = None if y is None else y.target
            out.append(Change("action", item, "target", target_a, target_b))
            continue
        for attr in _ACTUATOR:
            va, vb = getattr(x, attr), getattr(y, attr)
            if not same(va, vb):
                out.append(Change("action", item, attr, va, vb))
    return out


def action_changes(a: EnvReport, b: EnvReport) -> list[Change]:
    """What each action index drives and whether the action order is the joints' order.

    From the two action layouts where both reports have one (an env's action need not be
    its actuator's control: Fetch's first three move a mocap body); else control by control,
    as a model file's actions are (the actuators themselves are compared by label in
    `model_changes`).
    """
    if a.action is not None and b.action is not None:
        out = _layout_changes(a.action, b.action)
        order = (a.action.order_differs, b.action.order_differs)
    else:
        out = _ctrl_changes(a, b)
        order = (a.model.action_order_differs, b.model.action_order_differs)
    if order[0] != order[1]:
        out.append(Change("action", "order", "differs from qpos order", *order))
    return out
