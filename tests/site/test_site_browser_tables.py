"""The widest task pages on a 1280×800 screen, in headless Chromium: every column of the
observation table can be scrolled into view inside its wrapper, the first column stays in view
when it is, no name breaks inside a token (only after ``.`` or ``_``), and the home page's task
table shows every column.

The pages are those of Humanoid-v5, Meta-World's reach-v3, FrankaKitchen-v1 and AntMaze_Large-v5,
rendered without pictures from their committed reports (site/reports): nothing is described, so
the families need not build here.
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pytest

from mjinspect import site
from mjinspect.site.store import family_dir, read_family, write_family
from tests.site.test_site_browser import _serve, driver, mkdocs_html
from tests.site.test_site_browser import pytestmark as browser_marks

ROOT = Path(__file__).resolve().parents[2]
SITE = ROOT / "site"
# family → the slug of the task whose page is checked: the pages found cut off at 1280 px
PAGES = {
    "gymnasium": "Humanoid-v5",
    "metaworld": "Meta-World_MT1_reach-v3",
    "kitchen": "FrankaKitchen-v1",
    "maze": "AntMaze_Large-v5",
}
WIDTH, HEIGHT = 1280, 800
pytestmark = browser_marks

__all__ = ["driver"]  # the fixture, shared with test_site_browser


def _small_site(out: Path) -> None:
    """``out`` holding only the committed reports of the `PAGES` tasks, and their families' plans
    cut down to those tasks."""
    for family, slug in PAGES.items():
        stored = read_family(SITE, family)
        if stored is None or not (family_dir(SITE, family) / f"{slug}.json").is_file():
            pytest.skip(f"site/reports has no committed report of {slug}")
        atlas = dataclasses.replace(
            stored.atlas,
            tasks=tuple(t for t in stored.atlas.tasks if t.slug == slug),
            rows=tuple(r for r in stored.atlas.rows if r.page == slug),
        )
        write_family(out, dataclasses.replace(stored, atlas=atlas))
        for path in family_dir(SITE, family).glob(f"{slug}.*json"):
            if path.name in {f"{slug}{ext}" for ext in (".json", ".site.json", ".audit.json")}:
                shutil.copy(path, family_dir(out, family) / path.name)


@pytest.fixture(scope="module")
def table_site(tmp_path_factory):
    root = tmp_path_factory.mktemp("tables")
    out = root / "site"
    _small_site(out)
    built = site.build_site(out=out, results=root / "none", pictures=False, only=())
    assert sorted(built.tasks) == sorted(
        {"Humanoid-v5", "Meta-World/MT1", "FrankaKitchen-v1", "AntMaze_Large-v5"}
    )
    with _serve(mkdocs_html(out, root / "html")) as url:
        yield url


@pytest.fixture
def screen(driver):
    """The shared driver with a 1280×800 viewport, for one test."""
    driver.execute_cdp_cmd(
        "Emulation.setDeviceMetricsOverride",
        {"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False},
    )
    try:
        yield driver
    finally:
        driver.execute_cdp_cmd("Emulation.clearDeviceMetricsOverride", {})


# The observation table, its scrolling wrapper (Material's .md-typeset__scrollwrap) and header.
_TABLE = """
const h = [...document.querySelectorAll('h2')].find(h => h.id.startsWith('observation-layout'));
let t = h.nextElementSibling;
while (t && t.tagName !== 'TABLE' && !t.querySelector('table')) t = t.nextElementSibling;
const table = t.tagName === 'TABLE' ? t : t.querySelector('table');
const wrap = table.closest('.md-typeset__scrollwrap');
const ths = [...table.querySelectorAll('thead th')];
"""

# Scroll the wrapper to each header cell in turn: is the cell then wholly inside the wrapper,
# right of the held first column? And at the far right, is the first column where it was?
_REACH = (
    _TABLE
    + """
wrap.scrollIntoView({block: 'start'});
const box = () => wrap.getBoundingClientRect();
const out = {viewport: innerWidth, wrapRight: box().right, wrapHeight: box().height,
             innerHeight: innerHeight, client: wrap.clientWidth, scroll: wrap.scrollWidth,
             unreachable: []};
const first = table.querySelector('tbody tr > td');
wrap.scrollLeft = 0;
const held = ths[0].getBoundingClientRect().width;
for (const th of ths.slice(1)) {
  wrap.scrollLeft += th.getBoundingClientRect().left - (box().left + held);
  const r = th.getBoundingClientRect(), w = box();
  if (r.left < w.left + held - 1 || r.right > w.left + wrap.clientWidth + 1)
    out.unreachable.push(th.textContent.trim());
}
wrap.scrollLeft = wrap.scrollWidth;
out.scrolled = wrap.scrollLeft;
const f = first.getBoundingClientRect(), w = box();
out.firstInside = f.left >= w.left - 0.5 && f.right <= w.left + wrap.clientWidth;
const hit = document.elementFromPoint(f.left + f.width / 2, f.top + f.height / 2);
out.firstOnTop = !!hit && first.contains(hit);
wrap.scrollLeft = 0;
return out;
"""
)

# Every line break inside an identifier cell (index, name, field, entity), by character rects:
# the character before the break must be "." or "_" (or either side whitespace).
_BREAKS = (
    _TABLE
    + """
const cols = [0, 1, 2, 4];
const bad = [];
let cells = 0;
for (const tr of table.querySelectorAll('tbody tr')) for (const i of cols) {
  const cell = tr.children[i];
  cells++;
  const chars = [];  // [offset in the cell's text, top, height] of each laid-out character
  let text = '';
  const walk = document.createTreeWalker(cell, NodeFilter.SHOW_TEXT);
  for (let n; (n = walk.nextNode());) {
    for (let k = 0; k < n.length; k++) {
      const range = document.createRange();
      range.setStart(n, k);
      range.setEnd(n, k + 1);
      const r = range.getClientRects()[0];
      if (r && r.width > 0) chars.push([text.length + k, r.top, r.height]);
    }
    text += n.data;
  }
  for (let k = 1; k < chars.length; k++) {
    const [a, top, height] = chars[k - 1], [b, next] = chars[k];
    // a break between a and b: after "." or "_", or at a space (collapsed at the line's end)
    if (next > top + height / 2 && !/[._]$|\\s/.test(text.slice(a, b)))
      bad.push(text.slice(0, b) + ' / ' + text.slice(b));
  }
}
return {cells, bad: bad.slice(0, 5), count: bad.length};
"""
)


def test_observation_tables_fit_a_1280_px_screen(table_site, screen):
    scrolled = []
    for slug in PAGES.values():
        screen.get(f"{table_site}/tasks/{slug}.html")
        assert screen.execute_script("return innerWidth") == WIDTH
        r = screen.execute_script(_REACH)
        # the wrapper fits the window, and so do its scroll bars
        assert r["wrapRight"] <= r["viewport"], (slug, r)
        assert r["wrapHeight"] <= r["innerHeight"], (slug, r)
        assert r["unreachable"] == [], (slug, r)
        assert r["firstInside"] and r["firstOnTop"], (slug, r)
        if r["scroll"] > r["client"]:
            assert r["scrolled"] == r["scroll"] - r["client"], (slug, r)
            scrolled.append(slug)
        breaks = screen.execute_script(_BREAKS)
        assert breaks["cells"] > 0 and breaks["count"] == 0, (slug, breaks)
    # Kitchen's table is wider than the screen: the held first column was tried
    assert "FrankaKitchen-v1" in scrolled


def test_home_task_table_shows_every_column(table_site, screen):
    screen.get(f"{table_site}/index.html")
    r = screen.execute_script(
        "const h = document.getElementById('tasks');"
        "let t = h.nextElementSibling;"
        "while (t && !t.querySelector('table')) t = t.nextElementSibling;"
        "const wrap = t.querySelector('.md-typeset__scrollwrap') || t;"
        "const w = wrap.getBoundingClientRect();"
        "return {cut: [...t.querySelectorAll('thead th')]"
        ".filter(th => th.getBoundingClientRect().right > Math.min(w.right, innerWidth) + 1)"
        ".map(th => th.textContent.trim()), n: t.querySelectorAll('thead th').length,"
        " client: wrap.clientWidth, scroll: wrap.scrollWidth}"
    )
    assert r["n"] == 11 and r["cut"] == [] and r["scroll"] <= r["client"], r
