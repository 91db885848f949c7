"""The FAQ page's data: the answers to the questions users keep asking, found in the reports.

Which observation indices are dead (proved) or idle (merely still), which tasks reorder their
actions, what ``cfrc_ext``'s six components are, which gears scale the actions, what a joint's
addresses are, and how the observation sizes of v4 and v5 differ.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mjinspect.introspect.report import Joint
from mjinspect.site.described import Described
from mjinspect.site.tasks import Task

if TYPE_CHECKING:
    from mjinspect.diff import Comparison


@dataclass(frozen=True)
class DeadRow:
    """A task's dead observation indices (proved constant), by field and by the rule that proved
    them, and its idle ones (not proved, constant over the seeded random rollout)."""

    task: Task
    size: int
    dead: int
    fields: tuple[tuple[str, int], ...]  # (field, dead indices of that field)
    rules: tuple[tuple[str, int], ...] = ()  # (dead rule, indices it proved)
    idle: int = 0
    idle_steps: int | None = None  # the rollout that found them idle


@dataclass(frozen=True)
class GearRow:
    """The range of a task's actuator gears and the units their forces come in."""

    task: Task
    low: float
    high: float
    units: tuple[str, ...]


@dataclass(frozen=True)
class OrderRow:
    """A task whose actions drive joints in another order than their qpos order (its action
    layout's note)."""

    task: Task
    note: str


@dataclass(frozen=True)
class CfrcExample:
    """The ``cfrc_ext`` rows of one body of a task: their components, transform and clip."""

    task: Task
    components: tuple[str, ...]
    transform: str
    clip: tuple[float, float] | None


@dataclass(frozen=True)
class JointExample:
    """A task and one of its named hinge/slide joints, to show addresses with."""

    task: Task
    joint: Joint


@dataclass(frozen=True)
class SizeRow:
    """The observation sizes of a family's v4 and v5 ids."""

    family: str
    a_id: str
    a_size: int | None
    b_id: str
    b_size: int | None


@dataclass(frozen=True)
class Faq:
    """Everything the FAQ page shows."""

    dead: tuple[DeadRow, ...]
    order: tuple[OrderRow, ...]
    cfrc: CfrcExample | None
    gear: tuple[GearRow, ...]
    joint: JointExample | None
    sizes: tuple[SizeRow, ...]


def faq(described: Sequence[Described], comparisons: Mapping[str, Comparison]) -> Faq:
    """The FAQ's data from the described tasks and the v4-vs-v5 comparisons (by version page)."""
    dead, order, gear = [], [], []
    cfrc = joint = None
    for d in described:
        r = d.report
        if r.observation is not None:
            o = r.observation
            by_field: dict[str, int] = {}
            by_rule: dict[str, int] = {}
            for row in o.rows:
                if row.dead:
                    name = row.field or str(row.transform)
                    by_field[name] = by_field.get(name, 0) + 1
                    by_rule[str(row.dead_rule)] = by_rule.get(str(row.dead_rule), 0) + 1
            dead.append(
                DeadRow(
                    d.task,
                    o.size,
                    o.dead,
                    tuple(by_field.items()),
                    tuple(sorted(by_rule.items())),
                    o.idle,
                    o.idle_steps,
                )
            )
            rows = [row for row in r.observation.rows if row.field == "cfrc_ext"]
            if cfrc is None and rows:
                first = [row for row in rows if row.entity == rows[0].entity]
                components = tuple(row.component or "-" for row in first)
                cfrc = CfrcExample(d.task, components, first[0].transform, first[0].clip)
        # from the action layout: an index that moves a mocap body or several actuators names
        # no joint (mjinspect.introspect.action.order), whatever the actuators' ctrl order
        if r.action is not None and r.action.order_differs:
            order.append(OrderRow(d.task, r.action.order_note or ""))
        # the gear an action is multiplied by: actions written to ctrl one to one, scalar gears
        actions = r.action.rows if r.action is not None else ()
        scalar = [a for a in actions if a.mapping == "ctrl" and a.gear and not any(a.gear[1:])]
        if scalar:
            gears = [a.gear[0] for a in scalar]
            units = tuple(dict.fromkeys(a.force_unit or "-" for a in scalar))
            gear.append(GearRow(d.task, min(gears), max(gears), units))
        if joint is None:
            hinge = [j for j in r.model.joints if j.type in ("hinge", "slide") and j.named]
            if hinge:
                joint = JointExample(d.task, hinge[len(hinge) // 2])
    sizes = tuple(
        SizeRow(name, c.a_id, c.obs_size_a, c.b_id, c.obs_size_b) for name, c in comparisons.items()
    )
    return Faq(tuple(dead), tuple(order), cfrc, tuple(gear), joint, sizes)
