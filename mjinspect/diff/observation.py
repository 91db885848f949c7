"""Two observation layouts aligned by what each index reads.

Observation rows are matched by what they read (`row_key`), not by index: the ``Dict`` key,
then per row kind an ``MjData`` field element (field, entity type, entity, component), the
terms of a linear row, a derivation (its kind, entities by name, component, reference and
axes, and the derivation subtracted), an env attribute (its path), a constant (its value) or
the previous step's value of an index (what that index reads). The two layouts are aligned as
sequences of those keys (``difflib``'s longest matching blocks, no junk heuristic), so an
inserted or dropped block shifts the indices after it without breaking the match; identical
observation code therefore gives no observation change, whatever the kinds of its rows. A
matched pair whose transform, clip bounds, scale, subtrahend, offset, threshold or unit differ
is ``changed``; rows on one side only are ``removed`` (only in ``a``) or ``added`` (only in
``b``). Unattributed rows never match anything. A pair read the same way at another index is
``moved`` in `observation_changes`, the entries ``mjinspect diff`` lists.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from mjinspect.diff.status import Status
from mjinspect.introspect.report import Derivation, ObsRow, Transform


@dataclass(frozen=True)
class ObsPair:
    """One observation index of either side, matched to the other side's when they read the same."""

    status: Status  # same, changed, removed, added (moved: see `observation_changes`)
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


def _derivation_key(d: Derivation | None) -> tuple[Any, ...] | None:
    """A derivation by what it reads: entities by name, not by id (ids shift between models)."""
    if d is None:
        return None
    return (d.kind, d.obj_type, d.label, d.component, d.ref_type, d.ref_label, d.axes)


def _reads(row: ObsRow) -> tuple[Any, ...]:
    """What ``row`` reads, by its kind (a previous-step row: see `layout_keys`)."""
    if row.field is not None:
        return ("field", row.field, row.entity_type, row.entity, row.component)
    if row.transform is Transform.DERIVED and row.derivation is not None:
        return (
            "derived",
            _derivation_key(row.derivation),
            _derivation_key(row.derivation_minus),
        )
    if row.transform is Transform.LINEAR and row.terms:
        return ("linear", tuple((t.field, t.entity, t.component) for t in row.terms))
    if row.transform is Transform.ATTRIBUTE and row.source is not None:
        return ("attribute", row.source)
    if row.transform is Transform.CONSTANT and row.offset is not None:
        return ("constant", row.offset)
    if row.transform is Transform.PREVIOUS and row.source is not None:
        return ("previous", row.source)
    return ("unattributed", id(row))


def row_key(row: ObsRow) -> tuple[Any, ...]:
    """What an observation row reads, within its ``Dict`` key (see the module docstring);
    unattributed rows get a key that matches nothing else. A previous-step row is keyed by the
    label of the index it copies here; `layout_keys` resolves it to what that index reads."""
    return (row.key, *_reads(row))


def _label(row: ObsRow) -> str:
    """The label a previous-step row's ``source`` gives the index it copies: ``key[i]`` or
    ``obs[i]``."""
    return f"{row.key}[{row.index}]" if row.key is not None else f"obs[{row.index}]"


def layout_keys(rows: Sequence[ObsRow]) -> list[tuple[Any, ...]]:
    """`row_key` of every row of one layout, a previous-step row keyed by what the index it
    copies reads (so that it matches across layouts where that index moved)."""
    by_label = {_label(r): r for r in rows}
    keys = []
    for row in rows:
        source = by_label.get(row.source or "") if row.transform is Transform.PREVIOUS else None
        if source is not None and source.transform is not Transform.PREVIOUS:
            keys.append((row.key, "previous", row_key(source)))
        else:
            keys.append(row_key(row))
    return keys


def _how(row: ObsRow) -> tuple[Any, ...]:
    """How a matched row is made from what it reads: equal on both sides, or ``changed``."""
    minus = None if row.minus is None else (row.minus.field, row.minus.entity)
    terms = None if row.terms is None else tuple(t.weight for t in row.terms)
    return (
        row.transform,
        row.clip,
        row.scale,
        minus,
        row.offset,
        row.threshold,
        terms,
        row.unit,
    )


def align_rows(a: Sequence[ObsRow], b: Sequence[ObsRow]) -> tuple[ObsPair, ...]:
    """Pair the rows of two observation layouts by what they read (see module docstring); a
    ``Box`` layout against a ``Dict`` one is aligned without the keys only one side has."""
    keys_a = layout_keys(a)
    keys_b = layout_keys(b)
    if all(r.key is None for r in a) or all(r.key is None for r in b):
        keys_a = [(None, *k[1:]) for k in keys_a]
        keys_b = [(None, *k[1:]) for k in keys_b]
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


def observation_changes(pairs: Sequence[ObsPair]) -> tuple[ObsPair, ...]:
    """The aligned ``pairs`` that are not one index read the same way on both sides: a pair
    read the same way at another index is ``moved``; changed, removed and added pairs stay."""
    out = []
    for pair in pairs:
        if pair.status is Status.SAME and pair.a is not None and pair.b is not None:
            if pair.a.index == pair.b.index:
                continue
            pair = ObsPair(Status.MOVED, pair.a, pair.b)
        out.append(pair)
    return tuple(out)


def _side(pair: ObsPair) -> ObsRow:
    row = pair.a if pair.a is not None else pair.b
    assert row is not None
    return row


def _signature(pair: ObsPair) -> tuple[Any, ...]:
    row = _side(pair)
    ta = pair.a.transform if pair.a is not None else None
    tb = pair.b.transform if pair.b is not None else None
    return (pair.status, row.field, row.entity_type, ta, tb)


def _continues(group: Sequence[ObsPair], pair: ObsPair) -> bool:
    """Whether ``pair`` extends the block ``group``: same signature, the next index on each side."""
    last = group[-1]
    if _signature(pair) != _signature(last):
        return False
    if pair.a is not None and last.a is not None and pair.a.index != last.a.index + 1:
        return False
    return not (pair.b is not None and last.b is not None and pair.b.index != last.b.index + 1)


def _block(group: Sequence[ObsPair]) -> ObsBlock:
    first = group[0]
    row = _side(first)
    a_idx = [p.a.index for p in group if p.a is not None]
    b_idx = [p.b.index for p in group if p.b is not None]
    entities = tuple(dict.fromkeys(_side(p).entity for p in group if _side(p).entity))
    return ObsBlock(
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


def summarize_pairs(pairs: Sequence[ObsPair]) -> tuple[ObsBlock, ...]:
    """Group consecutive pairs of one status, field and transform into blocks."""
    blocks: list[ObsBlock] = []
    group: list[ObsPair] = []
    for pair in pairs:
        if group and not _continues(group, pair):
            blocks.append(_block(group))
            group = []
        group.append(pair)
    if group:
        blocks.append(_block(group))
    return tuple(blocks)
