"""What changed between two targets, by meaning rather than by text.

Two env ids (Ant-v4 vs Ant-v5), one id under two kwarg sets, or an env against an MJCF file are
described, then compared: observation indices matched by what they read (``mjinspect.compare``:
field, entity, component), so an index that moved is reported old → new rather than as a removal
and an addition; the action order and the actuators' gear and ctrlrange; reward terms and their
weights; constructor defaults; termination settings; and model parameters (body masses, joint
ranges, damping, armature, stiffness, timestep, frame_skip …). Bodies, joints and actuators are
matched by label. Identical targets give an empty diff.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from mjinspect import compare as cmp
from mjinspect.compare import Status
from mjinspect.introspect.report import EnvReport, ObsRow, Target, to_jsonable
from mjinspect.render.fmt import transform as transform_text


@dataclass(frozen=True)
class ObsChange:
    """One observation entry that is not at the same index with the same meaning on both sides.

    ``status``: ``moved`` (same source and transform, other index), ``changed`` (same source,
    another transform, clip bound, scale, subtrahend or unit; maybe also moved), ``removed``
    (only in A) or ``added`` (only in B).
    """

    status: Status
    a_index: int | None
    b_index: int | None
    field: str | None
    entity: str | None
    component: str | None
    a_how: str | None  # transform with its parameters, e.g. "clip [-1, 1]"
    b_how: str | None


@dataclass(frozen=True)
class Change:
    """One differing value: ``section`` (model, option, actuator, joint, body, action, reward,
    kwarg, termination), the ``item`` it belongs to, the ``attribute`` and both sides' values
    (None where the item is absent on that side)."""

    section: str
    item: str
    attribute: str
    a: Any
    b: Any


@dataclass(frozen=True)
class DiffReport:
    """Everything that differs between targets ``a`` and ``b``; ``identical`` when nothing does."""

    a: Target
    b: Target
    identical: bool
    obs_size: tuple[int | None, int | None]
    action_size: tuple[int | None, int | None]
    observation: tuple[ObsChange, ...]
    changes: tuple[Change, ...]


def _how(row: ObsRow) -> str:
    return f"{transform_text(row)}, {row.unit}"


def observation_changes(a: EnvReport, b: EnvReport) -> tuple[ObsChange, ...]:
    """Observation entries added, removed, moved or changed from ``a`` to ``b``."""
    if a.observation is None or b.observation is None:
        return ()
    out = []
    for pair in cmp.align_rows(a.observation.rows, b.observation.rows):
        ra, rb = pair.a, pair.b
        row = ra if ra is not None else rb
        assert row is not None
        status = pair.status
        if status is Status.SAME and ra is not None and rb is not None:
            if ra.index == rb.index:
                continue
            status = Status.MOVED
        out.append(
            ObsChange(
                status=status,
                a_index=None if ra is None else ra.index,
                b_index=None if rb is None else rb.index,
                field=row.field,
                entity=row.entity,
                component=row.component,
                a_how=None if ra is None else _how(ra),
                b_how=None if rb is None else _how(rb),
            )
        )
    return tuple(out)


def _same(x: Any, y: Any) -> bool:
    if isinstance(x, float) and isinstance(y, float):
        return x == y or math.isclose(x, y, rel_tol=1e-12, abs_tol=1e-15)
    if isinstance(x, (tuple, list)) and isinstance(y, (tuple, list)):
        return len(x) == len(y) and all(_same(u, v) for u, v in zip(x, y, strict=True))
    return x == y


def _by_label(
    section: str, items_a: Iterable[Any], items_b: Iterable[Any], attributes: tuple[str, ...]
) -> list[Change]:
    """Changes of ``attributes`` between items matched by ``label``; items on one side only."""
    da = {x.label: x for x in items_a}
    db = {x.label: x for x in items_b}
    out = []
    for label in dict.fromkeys([*da, *db]):
        x, y = da.get(label), db.get(label)
        if x is None or y is None:
            out.append(Change(section, label, "present", x is not None, y is not None))
            continue
        for attr in attributes:
            va, vb = getattr(x, attr), getattr(y, attr)
            if not _same(va, vb):
                out.append(Change(section, label, attr, va, vb))
    return out


def _values(section: str, item: str, a: dict[str, Any], b: dict[str, Any]) -> list[Change]:
    out = []
    for key in dict.fromkeys([*a, *b]):
        va, vb = a.get(key), b.get(key)
        if not _same(to_jsonable(va), to_jsonable(vb)):
            out.append(Change(section, item if item else key, key if item else "value", va, vb))
    return out


_OPTIONS = (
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


def model_changes(a: EnvReport, b: EnvReport) -> list[Change]:
    """Counts, options, bodies, joints, actuators and tendons that differ."""
    ma, mb = a.model, b.model
    out = _values("model", "counts", vars(ma.counts), vars(mb.counts))
    out += _values(
        "option",
        "options",
        {k: getattr(ma.options, k) for k in _OPTIONS},
        {k: getattr(mb.options, k) for k in _OPTIONS},
    )
    out += _by_label("body", ma.bodies, mb.bodies, ("mass", "inertia", "pos", "parent"))
    out += _by_label(
        "joint",
        ma.joints,
        mb.joints,
        (
            "type",
            "qpos_adr",
            "dof_adr",
            "limited",
            "range",
            "damping",
            "armature",
            "stiffness",
            "frictionloss",
        ),
    )
    out += _by_label("tendon", ma.tendons, mb.tendons, ("kind", "range", "stiffness", "damping"))
    return out


def action_changes(a: EnvReport, b: EnvReport) -> list[Change]:
    """Action index by index: the actuator's target, gear, ctrlrange and force range."""
    acts_a, acts_b = a.model.actuators, b.model.actuators
    out = []
    for i in range(max(len(acts_a), len(acts_b))):
        x = acts_a[i] if i < len(acts_a) else None
        y = acts_b[i] if i < len(acts_b) else None
        item = f"action {i}"
        if x is None or y is None:
            out.append(
                Change(
                    "action",
                    item,
                    "target",
                    None if x is None else x.target,
                    None if y is None else y.target,
                )
            )
            continue
        for attr in (
            "target",
            "gear",
            "ctrlrange",
            "forcerange",
            "generalized_force_range",
            "gaintype",
            "biastype",
        ):
            va, vb = getattr(x, attr), getattr(y, attr)
            if not _same(va, vb):
                out.append(Change("action", item, attr, va, vb))
    if a.model.action_order_differs != b.model.action_order_differs:
        out.append(
            Change(
                "action",
                "order",
                "differs from qpos order",
                a.model.action_order_differs,
                b.model.action_order_differs,
            )
        )
    return out


def reward_changes(a: EnvReport, b: EnvReport) -> list[Change]:
    """Reward terms (matched by info key, or renamed when the same kwarg weights them)."""
    out = []
    for t in cmp.compare_terms(a, b):
        if t.status is Status.SAME:
            continue
        item = (
            t.key_a
            if t.key_a == t.key_b or t.key_b is None
            else (t.key_b if t.key_a is None else f"{t.key_a} → {t.key_b}")
        )
        out.append(
            Change(
                "reward",
                item,
                t.status.value,
                None if t.key_a is None else {"kwarg": t.kwarg_a, "weight": t.weight_a},
                None if t.key_b is None else {"kwarg": t.kwarg_b, "weight": t.weight_b},
            )
        )
    ca = a.reward.sum_check.constant if a.reward is not None else None
    cb = b.reward.sum_check.constant if b.reward is not None else None
    if not _same(ca, cb):
        out.append(Change("reward", "constant", "value", ca, cb))
    return out


def termination_changes(a: EnvReport, b: EnvReport) -> list[Change]:
    if a.reward is None or b.reward is None:
        return []
    ta, tb = a.reward.termination, b.reward.termination
    keys = ("terminate_when_unhealthy", "max_episode_steps", "reset_noise_scale")
    out = _values(
        "termination", "", {k: getattr(ta, k) for k in keys}, {k: getattr(tb, k) for k in keys}
    )
    out += _values("termination", "", ta.healthy_ranges, tb.healthy_ranges)
    return out


def diff_reports(a: EnvReport, b: EnvReport) -> DiffReport:
    """Compare two describe reports (``a`` is usually the older or default one)."""
    observation = observation_changes(a, b)
    changes = [
        *model_changes(a, b),
        *action_changes(a, b),
        *reward_changes(a, b),
        *_values("kwarg", "", a.constructor, b.constructor),
        *termination_changes(a, b),
    ]
    return DiffReport(
        a=a.target,
        b=b.target,
        identical=not observation
        and not changes
        and (a.observation is None) == (b.observation is None),
        obs_size=(
            None if a.observation is None else a.observation.size,
            None if b.observation is None else b.observation.size,
        ),
        action_size=(
            None if a.action is None else a.action.size,
            None if b.action is None else b.action.size,
        ),
        observation=observation,
        changes=tuple(changes),
    )


def diff(
    target_a: str,
    target_b: str,
    *,
    kwargs_a: dict[str, Any] | None = None,
    kwargs_b: dict[str, Any] | None = None,
    steps: int = 300,
    seed: int = 0,
) -> DiffReport:
    """Describe both targets (layouts, reward terms; short rollouts) and compare them.

    Raises:
        UserError: either target or kwarg set is bad.
    """
    from mjinspect.introspect.describe import describe

    sections = ("model", "observation", "action", "reward")
    a = describe(target_a, kwargs_a, steps=steps, seed=seed, sections=sections)
    b = describe(target_b, kwargs_b, steps=steps, seed=seed, sections=sections)
    return diff_reports(a, b)
