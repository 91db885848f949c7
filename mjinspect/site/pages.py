"""Every text file of the site — mkdocs.yml, the task, family, benchmark, paper, FAQ, about and
documentation-audit pages, the manifest — rendered from the data of the other ``mjinspect.site``
modules through the one jinja2 environment of `mjinspect.render.markdown` (templates under
``templates/site/``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from mjinspect.introspect.versions import versions
from mjinspect.render.audit import overview_view, task_view
from mjinspect.site.benchmarks import Benchmarks, reference_facts
from mjinspect.site.claims import judge_paper
from mjinspect.site.cli_reference import cli_page
from mjinspect.site.faq import faq
from mjinspect.site.overview import overview
from mjinspect.site.paper import paper, paper_rows
from mjinspect.site.tasks import Described, VersionPair

DOCS = "docs"
BUILD_DIR = "_build"
TEMPLATES = "site"
MANIFEST = "manifest.json"
SITE_NAME = "mjinspect: MuJoCo tasks, exactly"


def _render(name: str, **context: Any) -> str:
    from mjinspect.render.markdown import render

    return render(f"{TEMPLATES}/{name}", **context)


def pages(
    described: Sequence[Described],
    companions: Mapping[str, Described],
    pairs: Sequence[VersionPair],
    comparisons: Mapping[str, Any],
    bench: Benchmarks,
    *,
    settings: Any,
    pictures: bool,
    results: Path,
    sweeps: Path | None = None,
    atlases: Sequence[Any] = (),
    all_described: Sequence[Described] | None = None,
    missing: Mapping[str, str] | None = None,
    audits: Mapping[str, Any] | None = None,
) -> dict[str, str]:
    """Every text file of the project, by path relative to the project directory.

    ``described`` are the tasks with a report (each gets a page), ``all_described`` every task
    of the families' plans ``atlases`` (`mjinspect.site.store.StoredFamily`), reported or not,
    ``missing`` the families the site has no plan of, with why, and ``audits`` the stored
    documentation audits by task slug (`mjinspect.audit.stored.StoredAudit`)."""
    from mjinspect.site.atlas import family_rows

    pair_of = {m.env_id: p for p in pairs for m in p.members}
    source = paper()
    tabular, ddpg = paper_rows(bench, source)
    described_by_slug = {d.task.slug: d for d in (all_described or described)}
    family_pages = [family_rows(stored, described_by_slug) for stored in atlases]
    common = {
        "family_pages": family_pages,
        "family_titles": {fp.name: fp.title for fp in family_pages},
        "missing_families": dict(missing or {}),
        "site": {
            "name": SITE_NAME,
            "description": "Every MuJoCo task described from the live model and env: body tree, "
            "joints, actuators, observation/action/reward layouts (verified), pictures, 3D views, "
            "benchmarks.",
            "site_dir": BUILD_DIR,
        },
        "versions": versions(),
        "tasks": [d.task for d in described],
        "version_pairs": pairs,
        "bench": bench,
        "ref": reference_facts(bench, described, sweeps, results),
    }
    out: dict[str, str] = {}
    out["mkdocs.yml"] = _render("mkdocs.yml.j2", **common)
    out[".gitignore"] = _render("gitignore.j2")
    out[f"{DOCS}/index.md"] = _render("index.md.j2", described=described, **common)
    page_of_family = {f.name: f for f in family_pages}
    for d in described:
        out[f"{DOCS}/tasks/{d.task.slug}.md"] = _render(
            "task.md.j2",
            r=d.report,
            task=d.task,
            pictures=d.pictures,
            pictures_error=d.pictures_error,
            layout_error=d.layout_error,
            pair=pair_of.get(d.task.target),
            atlas=page_of_family.get(d.task.family),
            bench_task=bench.tasks.get(d.task.target),
            use_in_code="../use-in-code.md",
            audit=task_view((audits or {}).get(d.task.slug)),
            **common,
        )
    for fp in family_pages:
        out[f"{DOCS}/families/{fp.name}/index.md"] = _render("family_index.md.j2", f=fp, **common)
    if pairs:
        out[f"{DOCS}/versions/index.md"] = _render(
            "versions.md.j2", comparisons=comparisons, **common
        )
    everything = {d.task.target: d for d in described} | dict(companions)
    for pair in {p.slug: p for p in pairs}.values():
        out[f"{DOCS}/versions/{pair.slug}.md"] = _render(
            "version.md.j2",
            pair=pair,
            c=comparisons.get(pair.name),
            reports={k: everything[k].report for k in everything},
            **common,
        )
    out[f"{DOCS}/benchmarks.md"] = _render(
        "benchmarks.md.j2", results=str(results), described=described, **common
    )
    out[f"{DOCS}/records.md"] = _render("records.md.j2", results=str(results), **common)
    cheetah = next((d for d in described if d.task.target == "HalfCheetah-v5"), None)
    out[f"{DOCS}/paper.md"] = _render(
        "paper.md.j2",
        cheetah=None if cheetah is None else {"report": cheetah.report, "slug": cheetah.task.slug},
        tabular=tabular,
        ddpg=ddpg,
        judged=judge_paper(bench, source),
        title=source.title,
        **common,
    )
    out[f"{DOCS}/faq.md"] = _render("faq.md.j2", faq=faq(described, comparisons), **common)
    out[f"{DOCS}/use-in-code.md"] = _render("use_in_code.md.j2", **common)
    out[f"{DOCS}/api.md"] = _render("api.md.j2", **common)
    out[f"{DOCS}/cli.md"] = cli_page()
    titled = {d.task.slug: common["family_titles"].get(d.task.family) for d in described}
    ov = overview(described, family_of={k: v for k, v in titled.items() if v} or None)
    out[f"{DOCS}/overview.md"] = _render("overview.md.j2", ov=ov, **common)
    au = overview_view([(d.task, (audits or {}).get(d.task.slug)) for d in described])
    out[f"{DOCS}/audit.md"] = _render("audit.md.j2", au=au, **common)
    out[f"{DOCS}/about.md"] = _render(
        "about.md.j2",
        settings=settings,
        pictures=pictures,
        described=described,
        results=str(results),
        **common,
    )
    return out


def manifest(
    described: Sequence[Described], texts: Mapping[str, str], assets: Sequence[str]
) -> str:
    """The manifest: the versions a build used, each task's picture inputs, every file."""
    data = {
        "generator": "mjinspect site build",
        # A new MuJoCo changes every random-policy statistic, so the pages name what made them.
        "versions": versions(),
        "tasks": {
            d.task.slug: {
                "target": d.task.target,
                "pictures": None
                if d.pictures is None
                else {"inputs": d.pictures.inputs, "files": list(d.pictures.files())},
            }
            for d in described
        },
        "files": sorted([*texts, MANIFEST]),
        "assets": sorted(assets),
    }
    return json.dumps(data, indent=1, sort_keys=False) + "\n"


def static_assets() -> dict[str, bytes]:
    """The bundled viewer, its licence and the CSS, by path relative to docs/."""
    root = resources.files("mjinspect") / "site_assets"
    return {
        f"assets/mjinspect/{item.name}": item.read_bytes()
        for item in sorted(root.iterdir(), key=lambda p: p.name)
        if item.is_file() and not item.name.startswith(".")
    }
