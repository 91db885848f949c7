"""Search and the weight of a first visit, in headless Chromium, on a small atlas: the task pages
of FetchReach-v4, Hopper-v5 and dm_control's CmuHumanoidRunWalls-v0, rendered without pictures
from their committed reports (site/reports), built by mkdocs and served over http.

Searching a joint name of each family through the search box lists its task page first, with the
name's own line as the snippet; a cold visit of a task page (empty cache) transfers at most 3 MB,
search index included.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import time
from pathlib import Path

import pytest

from mjinspect import site
from mjinspect.site.store import family_dir, read_family, write_family
from tests.site.test_site_browser import _material_search, _serve, _wait, driver, mkdocs_html
from tests.site.test_site_browser import pytestmark as browser_marks

ROOT = Path(__file__).resolve().parents[2]
SITE = ROOT / "site"
# family → the task page and a joint of its model: a name with a colon prefix (Fetch), one with a
# slash (dm_control's composer walker), one with an underscore (Gymnasium)
PAGES = {
    "fetch": ("FetchReach-v4", "robot0:shoulder_pan_joint"),
    "gymnasium": ("Hopper-v5", "thigh_joint"),
    "dm_control": ("dm_control_CmuHumanoidRunWalls-v0", "walker/lfemurrz"),
}
LIMIT = 3_000_000  # bytes a first visit of a task page may transfer
pytestmark = browser_marks

__all__ = ["driver"]  # the fixture, shared with test_site_browser


def _small_atlas(out: Path) -> None:
    """``out`` holding only the committed reports of the `PAGES` tasks, and their families' plans
    cut down to those tasks."""
    for family, (slug, _) in PAGES.items():
        stored = read_family(SITE, family)
        if stored is None or not (family_dir(SITE, family) / f"{slug}.json").is_file():
            pytest.skip(f"site/reports has no committed report of {slug}")
        atlas = dataclasses.replace(
            stored.atlas,
            tasks=tuple(t for t in stored.atlas.tasks if t.slug == slug),
            rows=tuple(r for r in stored.atlas.rows if r.page == slug),
        )
        write_family(out, dataclasses.replace(stored, atlas=atlas))
        for ext in (".json", ".site.json", ".audit.json"):
            path = family_dir(SITE, family) / f"{slug}{ext}"
            if path.is_file():
                shutil.copy(path, family_dir(out, family) / path.name)


@pytest.fixture(scope="module")
def atlas(tmp_path_factory):
    root = tmp_path_factory.mktemp("atlas")
    out = root / "site"
    _small_atlas(out)
    site.build_site(out=out, results=root / "none", pictures=False, only=(), versions=False)
    html = mkdocs_html(out, root / "html")
    with _serve(html) as url:
        yield url, out, html


def _joint_row(out: Path, family: str, slug: str, name: str) -> str:
    """The line of the page's names block that describes joint ``name``."""
    report = json.loads((family_dir(out, family) / f"{slug}.json").read_text())
    j = next(j for j in report["model"]["joints"] if j["label"] == name)
    return f"joint {name}: {j['type']}, qpos {j['qpos_adr']}, body {j['body_label']}"


# the text of each result's first teaser block (<p>), best result first
_SNIPPETS = (
    "return [...document.querySelectorAll('.md-search-result__item > a article')]"
    ".map(a => [...a.querySelectorAll('p')].map(p => p.textContent.trim()))"
)


@pytest.mark.parametrize("family", list(PAGES))
def test_a_joint_name_finds_its_task_first_with_its_line(atlas, driver, family):
    url, out, _ = atlas
    slug, joint = PAGES[family]
    pages = _material_search(driver, url, joint)
    assert pages[0] == slug, f"searching {joint!r} lists {pages}"
    snippets = driver.execute_script(_SNIPPETS)
    row = _joint_row(out, family, slug, joint)
    if ":" in joint:
        # Material reads "robot0:" as a lunr field and searches "robot0" too: the snippet is the
        # first two lines holding either word, lines of the names block all the same
        assert len(snippets[0]) == 2 and all(len(s) < 120 for s in snippets[0]), snippets[0]
        assert all("robot0:" in s for s in snippets[0]), snippets[0]
        # without the prefix, the joint's own line
        pages = _material_search(driver, url, joint.split(":", 1)[1])
        assert pages[0] == slug, pages
        snippets = driver.execute_script(_SNIPPETS)
    # the joint's line first; a second line only where another element bears the same name
    # (dm_control's actuators are named after their joints)
    assert snippets[0][0] == row and 1 <= len(snippets[0]) <= 2, snippets[0]
    assert all(joint.split(":")[-1] in s and len(s) < 120 for s in snippets[0]), snippets[0]


def test_the_index_holds_names_as_words_and_no_table(atlas):
    _, _, html = atlas
    index = json.loads((html / "search" / "search_index.json").read_text())
    assert index["config"]["pipeline"] == ["stopWordFilter", "trimmer"]
    locations = {d["location"] for d in index["docs"]}
    for slug, _ in PAGES.values():
        assert f"tasks/{slug}.html" in locations
        assert not any(loc.startswith(f"tasks/{slug}.html#joints") for loc in locations)
        assert not any(loc.startswith(f"tasks/{slug}.html#observation-layout") for loc in locations)
    # the joint table's header is in no task entry (the docs pages may quote it)
    tasks = [d for d in index["docs"] if d["location"].startswith("tasks/")]
    assert tasks and not any("qpos adr" in d["text"] for d in tasks)


def test_a_cold_task_page_visit_transfers_at_most_3_mb(atlas, driver):
    url, _, _ = atlas
    driver.execute_cdp_cmd("Network.enable", {})
    driver.execute_cdp_cmd("Network.clearBrowserCache", {})
    driver.execute_cdp_cmd("Network.setCacheDisabled", {"cacheDisabled": True})
    try:
        for slug, _ in PAGES.values():
            driver.get(f"{url}/tasks/{slug}.html")
            # the search index is fetched at load (the box is enabled once the worker has it)
            assert _wait(
                driver, "return !!document.querySelector('.md-search__input:not([disabled])')", 30
            )
            time.sleep(1.0)
            got = driver.execute_script(
                "const nav = performance.getEntriesByType('navigation')[0];"
                "const res = performance.getEntriesByType('resource');"
                "return [nav.transferSize, res.map(e => [e.name, e.transferSize])]"
            )
            page, resources = got
            names = [n for n, _ in resources]
            assert any(n.endswith("/search/search_index.json") for n in names), names
            assert not any(n.endswith("/model-viewer.min.js") for n in names), names
            assert page > 0 and all(size > 0 for _, size in resources), got
            total = page + sum(size for _, size in resources)
            assert total <= LIMIT, (slug, total, sorted(resources, key=lambda r: -r[1])[:5])
    finally:
        driver.execute_cdp_cmd("Network.setCacheDisabled", {"cacheDisabled": False})
