"""Every text file of the site — mkdocs.yml, the task, family, version, benchmark, paper, FAQ,
about and documentation-audit pages, the manifest — rendered from a `SiteContent` (the data of the
other ``mjinspect.site`` modules) through the one jinja2 environment of `mjinspect.render.markdown`
(templates under ``templates/site/``).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mjinspect.introspect.versions import versions
from mjinspect.render.audit import overview_view, task_view
from mjinspect.site.benchmarks import Benchmarks, family_tables, reference_facts
from mjinspect.site.claims import judge_paper
from mjinspect.site.cli_reference import cli_page
from mjinspect.site.described import Described
from mjinspect.site.faq import faq
from mjinspect.site.overview import overview
from mjinspect.site.paper import paper, paper_citation, paper_rows
from mjinspect.site.tasks import VersionPair
from mjinspect.site.viewer import row_bodies

if TYPE_CHECKING:
    from mjinspect.audit.stored import StoredAudit
    from mjinspect.diff import Comparison
    from mjinspect.render.images import ImageSettings
    from mjinspect.site.atlas import FamilyPage
    from mjinspect.site.envcode import StoredCode
    from mjinspect.site.store import StoredFamily

DOCS = "docs"
# the command a page names where its pictures were not built (README: The site)
BUILD_PICTURES = "bash scripts/site"
BUILD_DIR = "_build"
TEMPLATES = "site"
MANIFEST = "manifest.json"
SITE_NAME = "mjinspect: MuJoCo tasks, exactly"
DESCRIPTION = (
    "Every MuJoCo task described from the live model and env: body tree, joints, actuators, "
    "observation/action/reward layouts (verified), pictures, 3D views, benchmarks."
)


@dataclass(frozen=True)
class SiteContent:
    """What every text file is rendered from.

    ``described`` are the tasks with a report (each gets a page), ``all_described`` every task
    of the families' plans ``atlases``, reported or not (default ``described``), ``missing`` the
    families the site has no plan of, with why, and ``audits`` the stored documentation audits
    by task slug."""

    described: Sequence[Described]
    companions: Mapping[str, Described]  # env id → an older version described for its page
    pairs: Sequence[VersionPair]  # the version pages
    comparisons: Mapping[str, Comparison]  # version page name → the comparison of its pair
    bench: Benchmarks
    settings: ImageSettings
    pictures: bool  # pictures were rendered (False: the pages say they were not)
    results: Path  # the run-records directory, as given
    sweeps: Path | None = None
    atlases: Sequence[StoredFamily] = ()
    all_described: Sequence[Described] | None = None
    missing: Mapping[str, str] = field(default_factory=dict)
    audits: Mapping[str, StoredAudit | None] = field(default_factory=dict)
    codes: Mapping[str, StoredCode | None] = field(default_factory=dict)  # by task slug


def _render(name: str, **context: Any) -> str:
    from mjinspect.render.markdown import render

    return render(f"{TEMPLATES}/{name}", **context)


def pages(content: SiteContent) -> dict[str, str]:
    """Every text file of the project, by path relative to the project directory."""
    family_pages = _family_pages(content)
    common = _common(content, family_pages)
    out: dict[str, str] = {}
    out["mkdocs.yml"] = _render("mkdocs.yml.j2", **common)
    out[".gitignore"] = _render("gitignore.j2")
    out[f"{DOCS}/index.md"] = _render("index.md.j2", described=content.described, **common)
    out |= _task_pages(content, family_pages, common)
    for fp in family_pages:
        out[f"{DOCS}/families/{fp.name}/index.md"] = _render("family_index.md.j2", f=fp, **common)
    out |= _version_pages(content, common)
    out |= _record_pages(content, common)
    out |= _reading_pages(content, common)
    return out


def _family_pages(content: SiteContent) -> list[FamilyPage]:
    """The index page of each family's plan, with the tasks it describes."""
    from mjinspect.site.atlas import family_rows

    by_slug = {d.task.slug: d for d in (content.all_described or content.described)}
    return [family_rows(stored, by_slug) for stored in content.atlases]


def _common(content: SiteContent, family_pages: Sequence[FamilyPage]) -> dict[str, Any]:
    """The context every page template is given."""
    return {
        "family_pages": family_pages,
        "family_titles": {fp.name: fp.title for fp in family_pages},
        "missing_families": dict(content.missing),
        "site": {"name": SITE_NAME, "description": DESCRIPTION, "site_dir": BUILD_DIR},
        "break_names": True,  # names in tables break after "." and "_" only (`ident`, `wbr`)
        "unindex_tables": True,  # the tables' sections stay out of the search index (`unindexed`)
        "versions": versions(),
        "build_pictures": BUILD_PICTURES,
        "unbuilt_thumbs": sum(
            d.pictures is not None and not d.has(d.pictures.thumb) for d in content.described
        ),
        "tasks": [d.task for d in content.described],
        "version_pairs": content.pairs,
        "bench": content.bench,
        "ref": reference_facts(content.bench, content.described, content.sweeps, content.results),
        "family_bench": family_tables(
            content.bench, content.described, {fp.name: fp.title for fp in family_pages}
        ),
    }


def _task_pages(
    content: SiteContent, family_pages: Sequence[FamilyPage], common: Mapping[str, Any]
) -> dict[str, str]:
    """One page per described task."""
    pair_of = {m.env_id: p for p in content.pairs for m in p.members}
    page_of_family = {f.name: f for f in family_pages}
    out = {}
    for d in content.described:
        out[f"{DOCS}/tasks/{d.task.slug}.md"] = _render(
            "task.md.j2",
            r=d.report,
            task=d.task,
            pictures=d.pictures,
            pictures_error=d.pictures_error,
            built=_built(d),
            layout_error=d.layout_error,
            pair=pair_of.get(d.task.target),
            atlas=page_of_family.get(d.task.family),
            bench_task=_bench_of(content.bench, d),
            family_runs=_family_runs(content, d),
            bench_command=_bench_command(d),
            use_in_code="../use-in-code.md",
            audit=task_view(content.audits.get(d.task.slug)),
            # the rows' bodies, for the 3D view (none without one)
            viewer=None if d.pictures is None or d.report is None else row_bodies(d.report),
            code=content.codes.get(d.task.slug),
            **common,
        )
    return out


def _bench_of(bench: Benchmarks, d: Described) -> Any:
    """The benchmark rows of ``d``'s page (`BenchTask.for_page`), or None."""
    task = bench.tasks.get(d.task.target)
    return None if task is None else task.for_page(dict(d.task.kwargs))


def _bench_command(d: Described) -> str:
    """The command that records a DDPG run of ``d``'s task: its env id and the kwargs that make
    the task (Meta-World's ``env_name``), not those its page was described seeded with
    (`mjinspect.site.atlas.SEEDS`: the bench seeds the env itself)."""
    from mjinspect.site.atlas import SEEDS

    kw = "".join(
        f" --kw {k}={v}"
        for k, v in d.task.kwargs.items()
        if not (k in SEEDS and SEEDS[k] == v)
    )
    return f"mjinspect bench --algo ddpg --env {d.task.target}{kw}"


def _family_runs(content: SiteContent, d: Described) -> list[Described]:
    """The other tasks of ``d``'s family whose pages show recorded runs (for a page without
    its own: where its family's runs are)."""
    return [
        o
        for o in content.described
        if o.task.family == d.task.family
        and o.task.slug != d.task.slug
        and _bench_of(content.bench, o) is not None
    ]


def _built(d: Described) -> dict[str, Any] | None:
    """Which pictures of a task page are there to show: its stills, whether its animation and
    GLB file are, and how many of its pictures (stills, animation) are not."""
    if d.pictures is None:
        return None
    p = d.pictures
    stills = [s for s in p.stills if d.has(s.path)]
    animation = d.has(p.animation.path)
    return {
        "stills": stills,
        "animation": animation,
        "glb": d.has(p.glb.path),
        "total": len(p.stills) + 1,
        "missing": len(p.stills) - len(stills) + (not animation),
    }


def _version_pages(content: SiteContent, common: Mapping[str, Any]) -> dict[str, str]:
    """The version pages' index and one page per version pair (v4 vs v5)."""
    out = {}
    if content.pairs:
        out[f"{DOCS}/versions/index.md"] = _render(
            "versions.md.j2", comparisons=content.comparisons, **common
        )
    everything = {d.task.target: d for d in content.described} | dict(content.companions)
    reports = {k: everything[k].report for k in everything}
    for pair in {p.slug: p for p in content.pairs}.values():
        out[f"{DOCS}/versions/{pair.slug}.md"] = _render(
            "version.md.j2",
            pair=pair,
            c=content.comparisons.get(pair.name),
            reports=reports,
            **common,
        )
    return out


def _record_pages(content: SiteContent, common: Mapping[str, Any]) -> dict[str, str]:
    """The benchmark and run-record pages, and the paper's findings judged."""
    results = str(content.results)
    described = content.described
    source = paper()
    tabular, ddpg = paper_rows(content.bench, source)
    cheetah = next((d for d in described if d.task.target == "HalfCheetah-v5"), None)
    return {
        f"{DOCS}/benchmarks.md": _render(
            "benchmarks.md.j2", results=results, described=described, **common
        ),
        f"{DOCS}/records.md": _render("records.md.j2", results=results, **common),
        f"{DOCS}/paper.md": _render(
            "paper.md.j2",
            cheetah=None
            if cheetah is None
            else {"report": cheetah.report, "slug": cheetah.task.slug},
            tabular=tabular,
            ddpg=ddpg,
            judged=judge_paper(content.bench, source),
            title=source.title,
            cite=paper_citation(),
            **common,
        ),
    }


def _reading_pages(content: SiteContent, common: Mapping[str, Any]) -> dict[str, str]:
    """The FAQ, the usage pages, the overview, the documentation audit and the about page."""
    described = content.described
    out = {}
    out[f"{DOCS}/faq.md"] = _render("faq.md.j2", faq=faq(described, content.comparisons), **common)
    out[f"{DOCS}/use-in-code.md"] = _render("use_in_code.md.j2", **common)
    out[f"{DOCS}/api.md"] = _render("api.md.j2", **common)
    out[f"{DOCS}/cli.md"] = cli_page()
    titled = {d.task.slug: common["family_titles"].get(d.task.family) for d in described}
    ov = overview(described, family_of={k: v for k, v in titled.items() if v} or None)
    out[f"{DOCS}/overview.md"] = _render("overview.md.j2", ov=ov, **common)
    au = overview_view([(d.task, content.audits.get(d.task.slug)) for d in described])
    out[f"{DOCS}/audit.md"] = _render("audit.md.j2", au=au, **common)
    out[f"{DOCS}/about.md"] = _render(
        "about.md.j2",
        settings=content.settings,
        pictures=content.pictures,
        described=described,
        results=str(content.results),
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
