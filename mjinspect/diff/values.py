"""`Change`, one differing value of two reports, and how values are held against each other:
numbers to rounding, sequences element by element, items matched by label."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from mjinspect.introspect.report import to_jsonable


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


def same(x: Any, y: Any) -> bool:
    """Equal values: floats to 1e-12 (relative), sequences element by element."""
    if isinstance(x, float) and isinstance(y, float):
        return x == y or math.isclose(x, y, rel_tol=1e-12, abs_tol=1e-15)
    if isinstance(x, (tuple, list)) and isinstance(y, (tuple, list)):
        return len(x) == len(y) and all(same(u, v) for u, v in zip(x, y, strict=True))
    return x == y


def by_label(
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
            if not same(va, vb):
                out.append(Change(section, label, attr, va, vb))
    return out


def value_changes(section: str, item: str, a: dict[str, Any], b: dict[str, Any]) -> list[Change]:
    """The keys of two ``{name: value}`` maps whose values differ (as JSON values): each a
    `Change` of ``item``'s attribute ``key``, or with no ``item`` of the item ``key``'s value."""
    out = []
    for key in dict.fromkeys([*a, *b]):
        va, vb = a.get(key), b.get(key)
        if not same(to_jsonable(va), to_jsonable(vb)):
            out.append(Change(section, item if item else key, key if item else "value", va, vb))
    return out
