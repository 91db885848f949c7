"""The views of a `mjinspect.diff.Comparison` for ``mjinspect diff``: its JSON document
(`DiffReport`, the schema ``mjinspect schema diff`` prints), Markdown (``templates/diff.md.j2``)
and the rich terminal view.

The comparison is data; every text here is made from it: an observation entry's transform with
its parameters and unit (`mjinspect.render.fmt.transform`), the targets with their kwargs.
"""

from __future__ import annotations

from dataclasses import dataclass

from rich.console import RenderableType
from rich.markup import escape
from rich.table import Table

from mjinspect.diff import Change, Comparison, ObsPair, Status
from mjinspect.introspect.report import ObsRow, Target, Transform
from mjinspect.render.fmt import num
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
    # what a row that reads no MjData element is made from: derived, linear, attribute,
    # previous or constant (its transform); None for a field's row and an unattributed one
    kind: str | None = None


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


def how(row: ObsRow) -> str:
    """How an observation entry is read: ``clip [-1, 1], N·m``."""
    return f"{transform_text(row)}, {row.unit}"


def _kind(row: ObsRow) -> str | None:
    if row.field is not None or row.transform is Transform.UNATTRIBUTED:
        return None
    return row.transform.value


def obs_change(pair: ObsPair) -> ObsChange:
    """One entry of `Comparison.observation`, with its transforms in words."""
    ra, rb = pair.a, pair.b
    row = ra if ra is not None else rb
    assert row is not None
    return ObsChange(
        status=pair.status,
        a_index=None if ra is None else ra.index,
        b_index=None if rb is None else rb.index,
        field=row.field,
        entity=row.entity,
        component=row.component,
        a_how=None if ra is None else how(ra),
        b_how=None if rb is None else how(rb),
        kind=_kind(row),
    )


def diff_report(c: Comparison) -> DiffReport:
    """The ``mjinspect diff`` document of a comparison (``--format json`` prints it)."""
    return DiffReport(
        a=c.a,
        b=c.b,
        identical=c.identical,
        obs_size=(c.obs_size_a, c.obs_size_b),
        action_size=(c.action_size_a, c.action_size_b),
        observation=tuple(obs_change(p) for p in c.observation),
        changes=c.changes,
    )


def diff_markdown(d: DiffReport) -> str:
    """The ``mjinspect diff`` Markdown (``templates/diff.md.j2``)."""
    from mjinspect.render.markdown import render

    return render("diff.md.j2", d=d)


def _table(title: str, *columns: str) -> Table:
    # the look of every table of the terminal views (`mjinspect.render.terminal`)
    table = Table(title=title, title_justify="left", title_style="bold", header_style="bold cyan")
    for c in columns:
        table.add_column(escape(c), overflow="fold")
    return table


def _side(t: Target) -> str:
    kw = ", ".join(f"{k}={v!r}" for k, v in t.kwargs.items())
    return escape(t.id + (f" ({kw})" if kw else ""))


def diff_renderables(d: DiffReport) -> list[RenderableType]:
    """The ``mjinspect diff`` terminal view."""
    out: list[RenderableType] = [f"[bold]{_side(d.a)}[/] → [bold]{_side(d.b)}[/]"]
    if d.identical:
        out.append("[green]No differences.[/]")
        return out
    out.append(
        f"observation size {num(d.obs_size[0])} → {num(d.obs_size[1])}; "
        f"action size {num(d.action_size[0])} → {num(d.action_size[1])}"
    )
    if d.observation:
        t = _table(
            "Observation", "status", "A", "B", "field", "entity", "component", "A how", "B how"
        )
        for o in d.observation:
            t.add_row(
                o.status,
                num(o.a_index),
                num(o.b_index),
                escape(o.field or o.kind or "unattributed"),
                escape(o.entity or "-"),
                escape(o.component or "-"),
                escape(o.a_how or "-"),
                escape(o.b_how or "-"),
            )
        out.append(t)
    if d.changes:
        t = _table("Other changes", "section", "item", "attribute", "A", "B")
        for c in d.changes:
            t.add_row(
                c.section,
                escape(str(c.item)),
                escape(str(c.attribute)),
                escape(repr(c.a)),
                escape(repr(c.b)),
            )
        out.append(t)
    return out
