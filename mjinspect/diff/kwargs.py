"""Constructor kwargs of two reports: by ``repr`` for a version page (`KwargDiff`), as values for
``mjinspect diff`` (`kwarg_changes`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from mjinspect.diff.status import Status
from mjinspect.diff.values import Change, value_changes


@dataclass(frozen=True)
class KwargDiff:
    """A constructor kwarg on either side and its value in use (``repr``), None where absent."""

    name: str
    status: Status  # same, changed, removed, added
    a: str | None
    b: str | None


def compare_kwargs(a: Mapping[str, Any], b: Mapping[str, Any]) -> tuple[KwargDiff, ...]:
    """Constructor kwargs of both sides by name, values compared by their ``repr``."""
    out = []
    for name in dict.fromkeys([*a, *b]):
        ra = repr(a[name]) if name in a else None
        rb = repr(b[name]) if name in b else None
        if ra is None:
            status = Status.ADDED
        elif rb is None:
            status = Status.REMOVED
        else:
            status = Status.SAME if ra == rb else Status.CHANGED
        out.append(KwargDiff(name=name, status=status, a=ra, b=rb))
    return tuple(out)


def kwarg_changes(a: dict[str, Any], b: dict[str, Any]) -> list[Change]:
    """The kwargs whose values in use differ (numbers to rounding), as `Change` rows."""
    return value_changes("kwarg", "", a, b)
