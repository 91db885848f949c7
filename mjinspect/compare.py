"""Comparing two task reports: observation layout index by index, reward terms, constructor kwargs.

Works on two ``EnvReport`` objects (and, for kwargs, the two ``{name: value}`` maps of
``mjinspect.introspect.constructor.constructor_kwargs``), so the site's version pages (v4 vs v5)
and a ``diff`` command can share it. It never touches mujoco.

Observation rows are matched by what they read — ``(field, entity type, entity, component)`` —
not by index: the two layouts are aligned as sequences of those keys (``difflib``'s longest
matching blocks, no junk heuristic), so an inserted or dropped block shifts the indices after it
without breaking the match. A matched pair whose transform, clip bounds, scale, subtrahend or unit
differ is ``changed``; rows on one side only are ``removed`` (only in ``a``) or ``added`` (only in
``b``). Unattributed rows never match anything. `Status` is the one vocabulary of every comparison:
`mjinspect.diff` adds ``moved`` for a pair read the same way at another index.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from mjinspect.introspect.report import EnvReport, ObsRow


class Status(StrEnum):
    """How an item of ``a`` relates to its match in ``b``."""

    SAME = "same"  # read (or weighted, or set) the same way
    CHANGED = "changed"  # the same source read another way, another weight or value
    MOVED = "moved"  # read the same way, at another index (observation entries only)
    RENAMED = "renamed"  # reward terms: other info keys weighted by the same kwarg
    REMOVED = "removed"  # only in ``a``
    ADDED = "added"  # only in ``b``


_MISSING = object()


@dataclass(frozen=True)
class ObsPair:
    """One observation index of either side, matched to the other side's when they read the same."""

    status: Status  # same, changed, removed, added
    a: ObsRow | None
    b: ObsRow | None


@dataclass(frozen=True)
class ObsBlock:
    """A run of consecutive pairs with the same status and field (for a summary table).

    ``a_start``/``a_stop`` (and ``b_*``) are index ranges ``[start, stop)`` into each side's
    observation, None on the side where the rows do not exist.
    """

    status: Status
    field: str | None
    entity_type: str | None
    entities: tuple[str, ...]  # distinct entities in the block, in order
    a_start: int | None
    a_stop: int | None
    b_start: int | None
    b_stop: int | None
    transform_a: str | None
    transform_b: str | None

    @property
    def length(self) -> int:
        if self.a_start is not None and self.a_stop is not None:
            return self.a_stop - self.a_start
        return (self.b_stop or 0) - (self.b_start or 0)


@dataclass(frozen=True)
class TermDiff:
    """A reward term on either side: its info key, weight kwarg and weight.

    Terms match by info key; two terms left over on each side that are weighted by the same
    constructor kwarg (v4's ``reward_linvel`` and v5's ``reward_forward``, both
    ``forward_reward_weight``) match as ``renamed``.
    """

    status: Status  # same, changed (weight or kwarg differs), renamed, removed, added
    key_a: str | None
    key_b: str | None
    kwarg_a: str | None
    weight_a: float | None
    kwarg_b: str | None
    weight_b: float | None


@dataclass(frozen=True)
class KwargDiff:
    """A constructor kwarg on either side and its value in use (``repr``), None where absent."""

    name: str
    status: Status  # same, changed, removed, added
    a: str | None
    b: str | None


@dataclass(frozen=True)
class CountPair:
    """One model count (``nbody``, ``nq`` …) on both sides."""

    name: str
    a: int
    b: int


@dataclass(frozen=True)
class Comparison:
    """Everything that differs (and what does not) between two reports ``a`` and ``b``."""

    a_id: str
    b_id: str
    obs_size_a: int | None
    obs_size_b: int | None
    action_size_a: int | None
    action_size_b: int | None
    counts: tuple[CountPair, ...]  # the model counts of both sides
    pairs: tuple[ObsPair, ...]
    blocks: tuple[ObsBlock, ...]
    terms: tuple[TermDiff, ...]
    constant_a: float | None  # reward constant not reported in info (HumanoidStandup: 1)
    constant_b: float | None
    kwargs: tuple[KwargDiff, ...]

    def status_count(self, status: Status | str) -> int:
        """Number of observation pairs with ``status`` (a `Status` or its value; others raise)."""
        wanted = Status(status)
        return sum(p.status is wanted for p in self.pairs)


def row_key(row: ObsRow) -> tuple[Any, ...]:
    """What an observation row reads; unattributed rows get a key that matches nothing else."""
    if row.field is None:
        return ("unattributed", id(row))
    return (row.field, row.entity_type, row.entity, row.component)


def _how(row: ObsRow) -> tuple[Any, ...]:
    minus = None if row.minus is None else (row.minus.field, row.minus.entity)
    return (row.transform, row.clip, row.scale, minus, row.unit)


def align_rows(a: Sequence[ObsRow], b: Sequence[ObsRow]) -> tuple[ObsPair, ...]:
    """Pair the rows of two observation layouts by what they read (see module docstring)."""
    keys_a = [row_key(r) for r in a]
    keys_b = [row_key(r) for r in b]
    matcher = difflib.SequenceMatcher(a=keys_a, b=keys_b, autojunk=False)
    pairs: list[ObsPair] = []
    for tag, i0, i1, j0, j1 in matcher.get_opcodes():
        if tag == "equal":
            for ra, rb in zip(a[i0:i1], b[j0:j1], strict=True):
                pairs.append(
                    ObsPair(Status.SAME if _how(ra) == _how(rb) else Status.CHANGED, ra, rb)
                )
            continue
        pairs.extend(ObsPair(Status.REMOVED, r, None) for r in a[i0:i1])
        pairs.extend(ObsPair(Status.ADDED, None, r) for r in b[j0:j1])
    return tuple(pairs)


def _side(pair: ObsPair) -> ObsRow:
    row = pair.a if pair.a is not None else pair.b
    assert row is not None
    return row


def summarize_pairs(pairs: Sequence[ObsPair]) -> tuple[ObsBlock, ...]:
    """Group consecutive pairs of one status, field and transform into blocks."""
    blocks: list[ObsBlock] = []
    group: list[ObsPair] = []

    def signature(p: ObsPair) -> tuple[Any, ...]:
        row = _side(p)
        ta = p.a.transform if p.a is not None else None
        tb = p.b.transform if p.b is not None else None
        return (p.status, row.field, row.entity_type, ta, tb)

    def flush() -> None:
        if not group:
            return
        first = group[0]
        row = _side(first)
        a_idx = [p.a.index for p in group if p.a is not None]
        b_idx = [p.b.index for p in group if p.b is not None]
        entities = tuple(dict.fromkeys(_side(p).entity for p in group if _side(p).entity))
        blocks.append(
            ObsBlock(
                status=first.status,
                field=row.field,
                entity_type=row.entity_type,
                entities=entities,
                a_start=a_idx[0] if a_idx else None,
                a_stop=a_idx[-1] + 1 if a_idx else None,
                b_start=b_idx[0] if b_idx else None,
                b_stop=b_idx[-1] + 1 if b_idx else None,
                transform_a=first.a.transform if first.a is not None else None,
                transform_b=first.b.transform if first.b is not None else None,
            )
        )
        group.clear()

    for pair in pairs:
        if group and (
            signature(pair) != signature(group[-1])
            or (
                pair.a is not None
                and group[-1].a is not None
                and pair.a.index != group[-1].a.index + 1
            )
            or (
                pair.b is not None
                and group[-1].b is not None
                and pair.b.index != group[-1].b.index + 1
            )
        ):
            flush()
        group.append(pair)
    flush()
    return tuple(blocks)


def _status(a: Any, b: Any) -> Status:
    if a is _MISSING:
        return Status.ADDED
    if b is _MISSING:
        return Status.REMOVED
    return Status.SAME if a == b else Status.CHANGED


def compare_terms(a: EnvReport, b: EnvReport) -> tuple[TermDiff, ...]:
    """Reward terms of both reports (see ``TermDiff``), in ``a``'s order, then ``b``'s new ones."""
    ta = {t.key: t for t in a.reward.terms} if a.reward is not None else {}
    tb = {t.key: t for t in b.reward.terms} if b.reward is not None else {}
    left_b = [k for k in tb if k not in ta]
    by_kwarg = {}
    for key in left_b:
        kw = tb[key].weight_kwarg
        if kw is not None:
            by_kwarg[kw] = None if kw in by_kwarg else key  # None: not unique
    out = []
    used_b = set()
    for key, x in ta.items():
        y = tb.get(key)
        status = Status.SAME if y is not None else Status.REMOVED
        if y is None and x.weight_kwarg is not None and by_kwarg.get(x.weight_kwarg):
            y = tb[by_kwarg[x.weight_kwarg]]
            status = Status.RENAMED
        if y is not None:
            used_b.add(y.key)
            if status is Status.SAME and (x.weight_kwarg, x.weight) != (y.weight_kwarg, y.weight):
                status = Status.CHANGED
        out.append(
            TermDiff(
                status=status,
                key_a=key,
                key_b=y.key if y is not None else None,
                kwarg_a=x.weight_kwarg,
                weight_a=x.weight,
                kwarg_b=y.weight_kwarg if y is not None else None,
                weight_b=y.weight if y is not None else None,
            )
        )
    for key, y in tb.items():
        if key not in used_b:
            out.append(TermDiff(Status.ADDED, None, key, None, None, y.weight_kwarg, y.weight))
    return tuple(out)


def compare_kwargs(a: Mapping[str, Any], b: Mapping[str, Any]) -> tuple[KwargDiff, ...]:
    """Constructor kwargs of both sides by name, values compared by their ``repr``."""
    out = []
    for name in dict.fromkeys([*a, *b]):
        ra = repr(a[name]) if name in a else None
        rb = repr(b[name]) if name in b else None
        status = _status(_MISSING if ra is None else ra, _MISSING if rb is None else rb)
        out.append(KwargDiff(name=name, status=status, a=ra, b=rb))
    return tuple(out)


_COUNTS = ("nbody", "njnt", "nq", "nv", "nu", "ngeom", "nsite", "ntendon", "nsensor")


def compare(
    a: EnvReport,
    b: EnvReport,
    *,
    kwargs_a: Mapping[str, Any] | None = None,
    kwargs_b: Mapping[str, Any] | None = None,
) -> Comparison:
    """Compare two reports (``a`` is usually the older version).

    Args:
        a: the first report.
        b: the second report.
        kwargs_a: ``a``'s constructor kwargs and values in use, if known.
        kwargs_b: the same for ``b``.

    Returns:
        A ``Comparison``; observation pairs are empty when either report has no observation
        section, terms are empty when neither has a reward section.
    """
    pairs: tuple[ObsPair, ...] = ()
    if a.observation is not None and b.observation is not None:
        pairs = align_rows(a.observation.rows, b.observation.rows)
    counts = tuple(
        CountPair(name, getattr(a.model.counts, name), getattr(b.model.counts, name))
        for name in _COUNTS
    )
    return Comparison(
        a_id=a.target.id,
        b_id=b.target.id,
        obs_size_a=a.observation.size if a.observation is not None else None,
        obs_size_b=b.observation.size if b.observation is not None else None,
        action_size_a=a.action.size if a.action is not None else None,
        action_size_b=b.action.size if b.action is not None else None,
        counts=counts,
        pairs=pairs,
        blocks=summarize_pairs(pairs),
        terms=compare_terms(a, b),
        constant_a=a.reward.sum_check.constant if a.reward is not None else None,
        constant_b=b.reward.sum_check.constant if b.reward is not None else None,
        kwargs=compare_kwargs(kwargs_a or {}, kwargs_b or {}),
    )
