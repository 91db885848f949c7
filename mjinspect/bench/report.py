"""``mjinspect bench report``: Markdown tables and learning-curve PNGs of every recorded run.

One section per env (id and kwargs), one table row per setting (`mjinspect.bench.summary`), one
learning-curve picture per algorithm (`mjinspect.render.curves`), rendered through
``templates/bench/`` by the one jinja2 environment of `mjinspect.render.markdown`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from mjinspect.bench.errors import BenchError
from mjinspect.bench.plan import check_writable, safe_name
from mjinspect.bench.record import load_records
from mjinspect.bench.summary import FINAL_FRACTION, GroupSummary, curve_set, summarize
from mjinspect.digest import canonical_json, digest
from mjinspect.render.curves import plot_learning_curves


@dataclass(frozen=True)
class ReportFiles:
    """What `write_report` wrote."""

    markdown: Path
    images: tuple[Path, ...]


@dataclass(frozen=True)
class Plot:
    """One learning-curve picture of a report section."""

    algo: str
    path: str  # relative to the report's Markdown


@dataclass
class Section:
    """One env (id and kwargs) of the report: its table rows and pictures."""

    env_id: str
    env_kwargs: dict[str, object]
    rows: list[GroupSummary] = field(default_factory=list)
    plots: list[Plot] = field(default_factory=list)


def write_report(
    results_dir: str | os.PathLike[str], out_dir: str | os.PathLike[str] | None = None
) -> ReportFiles:
    """Markdown tables and learning-curve PNGs from every record under ``results_dir``.

    Args:
        results_dir: where the records are.
        out_dir: where ``bench.md`` and ``curves/*.png`` go (default ``<results_dir>/report``).

    Returns:
        The paths written.

    Raises:
        BenchError: no records, or an unreadable one; `mjinspect.bench.errors.Unwritable` for an
            output directory that cannot be written.
    """
    from mjinspect.atomic import atomic_write_text
    from mjinspect.render.markdown import environment

    records = load_records(results_dir)
    if not records:
        raise BenchError(f"no run records under '{results_dir}': run `mjinspect bench` first")
    out = Path(out_dir) if out_dir is not None else Path(results_dir) / "report"
    check_writable(out)
    check_writable(out / "curves")
    sections: dict[str, Section] = {}
    by_algo: dict[tuple[str, str], list[GroupSummary]] = {}
    for g in summarize(records):
        env_key = canonical_json([g.env_id, g.env_kwargs])
        sections.setdefault(env_key, Section(g.env_id, g.env_kwargs)).rows.append(g)
        by_algo.setdefault((env_key, g.algo), []).append(g)
    images: list[Path] = []
    for (env_key, algo), groups in by_algo.items():
        sec = sections[env_key]
        kw = f"-{digest(sec.env_kwargs)[:8]}" if sec.env_kwargs else ""
        name = f"{safe_name(sec.env_id)}{kw}-{algo}.png"
        path = out / "curves" / name
        plot_learning_curves([curve_set(g) for g in groups], f"{sec.env_id} {algo}", path)
        images.append(path)
        sec.plots.append(Plot(algo, f"curves/{name}"))
    text = (
        environment()
        .get_template("bench/report.md.j2")
        .render(
            sections=list(sections.values()),
            n_records=len(records),
            final_fraction=FINAL_FRACTION,
        )
    )
    md = atomic_write_text(out / "bench.md", text)
    return ReportFiles(markdown=md, images=tuple(images))
