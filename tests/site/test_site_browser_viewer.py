"""The 3D view tied to the tables, in headless Chromium (WebGL on SwiftShader): pointing at a row
lights up its body's materials in model-viewer's scene, read back through its API, and clicking a
body where the view draws it lists that body's rows under the view.

On Hopper-v5's page, built with pictures, and on the page of a model whose body, joint and
actuator names are HTML and Markdown (`EVIL_XML`): its names must reach the scene and the panel
as text.
"""

from __future__ import annotations

import time
from collections.abc import Iterator

import pytest

from mjinspect import site
from tests.site.test_site_browser import EVIL_XML, _errors, _serve, _wait, driver, mkdocs_html
from tests.site.test_site_browser import pytestmark as browser_marks

ENV = "Hopper-v5"
EVIL_BODY = "<script>alert(1)</script>"
pytestmark = browser_marks

__all__ = ["driver"]  # the fixture, shared with test_site_browser

_LOADED = "const v = document.querySelector('model-viewer'); return !!(v && v.loaded && v.model);"
# every material of the scene: [name, emissive factor]
_MATERIALS = (
    "return document.querySelector('model-viewer').model.materials"
    ".map(m => [m.name, m.emissiveFactor.map(x => Math.round(x * 100) / 100)]);"
)
# a point (pixels from the view's top left, on an 8-pixel grid) where the view draws each
# material, row by row from the top until every material is found
_SCREEN_POINTS = """
const v = document.querySelector('model-viewer');
const r = v.getBoundingClientRect();
const names = new Set(v.model.materials.map(m => m.name));
const out = {};
for (let y = 4; y < r.height && Object.keys(out).length < names.size; y += 8)
  for (let x = 4; x < r.width; x += 8) {
    const m = v.materialFromPoint(r.left + x, r.top + y);
    if (m && !(m.name in out)) out[m.name] = [x, y];
  }
return out;
"""
_PANEL = (
    "const p = document.querySelector('.mji-viewer-rows');"
    "return {hidden: p.hidden, title: p.querySelector('p') ? p.querySelector('p').textContent : '',"
    " code: p.querySelector('code') ? p.querySelector('code').textContent : null,"
    " links: [...p.querySelectorAll('a')].map(a => [a.getAttribute('href'), a.textContent])};"
)


@pytest.fixture(scope="module")
def viewer_site(tmp_path_factory) -> Iterator[tuple[str, str]]:
    """Hopper-v5 and the evil model built with pictures, served; (url, the evil page's slug)."""
    root = tmp_path_factory.mktemp("viewer")
    evil = root / "evil.xml"
    evil.write_text(EVIL_XML)
    out = root / "site"
    site.build_site([ENV, str(evil)], out=out, results=root / "none", versions=False, jobs=1)
    with _serve(mkdocs_html(out, root / "html")) as url:
        yield url, site.task_for(str(evil)).slug


def _open(drv, url: str) -> None:
    drv.get_log("browser")
    drv.get(url)
    # the 3D view is a closed <details> whose viewer script loads when it is opened and seen
    drv.execute_script(
        "const v = document.querySelector('model-viewer'); v.closest('details').open = true;"
        "v.scrollIntoView();"
    )
    assert _wait(drv, _LOADED, 60), "model-viewer did not load its model"


def _hover(drv, selector: str, *, row: bool = True) -> None:
    """Move the pointer onto the table row holding ``selector`` (``row=False``: onto it)."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    target = drv.find_element(By.CSS_SELECTOR, selector)
    if row:
        target = target.find_element(By.XPATH, "./ancestor::tr")
    drv.execute_script("arguments[0].scrollIntoView({block: 'center'})", target)
    ActionChains(drv).move_to_element(target).perform()


def _click_view(drv, x: float, y: float) -> None:
    """Click the viewer at (x, y) pixels from its top left corner."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    view = drv.find_element(By.CSS_SELECTOR, "model-viewer")
    w, h = view.size["width"], view.size["height"]
    ActionChains(drv).move_to_element_with_offset(view, x - w / 2, y - h / 2).click().perform()


def _lit(drv) -> dict[str, list[float]]:
    """Material name → emissive factor, of the materials that glow."""
    return {n: e for n, e in drv.execute_script(_MATERIALS) if any(e)}


def test_rows_carry_their_body(viewer_site, driver):
    url, _ = viewer_site
    _open(driver, f"{url}/tasks/{ENV}.html")
    bodies = driver.execute_script(
        "return [...document.querySelectorAll('tr.mji-linked')]"
        ".map(tr => [tr.querySelector('span.mji-body').dataset.mjiTable, tr.dataset.mjiBody]);"
    )
    # 6 joints, 3 actuators, 11 observation indices (qpos without rootx, qvel), 3 actions
    tables = [t for t, _ in bodies]
    assert [tables.count(t) for t in ("joint", "actuator", "observation", "action")] == [
        6,
        3,
        11,
        3,
    ]
    joints = ["torso", "torso", "torso", "thigh", "leg", "foot"]  # rootx, rootz, rooty, …
    assert [b for t, b in bodies if t == "joint"] == joints
    assert [b for t, b in bodies if t == "observation"] == joints[1:] + joints
    assert [b for t, b in bodies if t == "action"] == ["thigh", "leg", "foot"]
    # the scene's materials are named by the bodies
    names = sorted({n for n, _ in driver.execute_script(_MATERIALS)})
    assert names == ["foot", "leg", "thigh", "torso", "world"]


def test_pointing_at_a_row_lights_its_body(viewer_site, driver):
    url, _ = viewer_site
    _open(driver, f"{url}/tasks/{ENV}.html")
    assert _lit(driver) == {}
    _hover(driver, "#mji-observation-3")  # qpos.leg_joint
    assert _wait(
        driver, "return document.querySelector('model-viewer').dataset.mjiLit === 'leg'", 5
    )
    assert _lit(driver) == {"leg": [0.1, 0.55, 1.0]}
    _hover(driver, "#mji-action-2")  # the foot's actuator
    time.sleep(0.3)
    assert _lit(driver) == {"foot": [0.1, 0.55, 1.0]}
    _hover(driver, "h1", row=False)  # off the tables: nothing glows
    time.sleep(0.3)
    assert _lit(driver) == {}
    assert _errors(driver) == []


def test_clicking_a_body_lists_its_rows(viewer_site, driver):
    url, _ = viewer_site
    _open(driver, f"{url}/tasks/{ENV}.html")
    driver.execute_script(
        "document.querySelector('model-viewer').scrollIntoView({block: 'center'})"
    )
    time.sleep(1.0)
    points = driver.execute_script(_SCREEN_POINTS)
    assert {"torso", "thigh", "leg", "foot"} <= set(points), points
    _click_view(driver, *points["thigh"])
    assert _wait(driver, "return !document.querySelector('.mji-viewer-rows').hidden", 5)
    panel = driver.execute_script(_PANEL)
    assert panel["code"] == "thigh"
    assert [href for href, _ in panel["links"]] == [
        "#mji-joint-3",  # thigh_joint
        "#mji-actuator-0",
        "#mji-observation-2",  # qpos.thigh_joint
        "#mji-observation-8",  # qvel.thigh_joint
        "#mji-action-0",
    ]
    assert panel["links"][0][1] == "joint 3: thigh_joint"
    assert _lit(driver) == {"thigh": [0.1, 0.55, 1.0]}  # the clicked body stays lit
    # a link leads to its row
    driver.find_element("css selector", ".mji-viewer-rows a[href='#mji-observation-8']").click()
    assert driver.execute_script("return location.hash") == "#mji-observation-8"
    top = driver.execute_script(
        "return document.getElementById('mji-observation-8').closest('tr').getBoundingClientRect().top"
    )
    assert 0 <= top <= driver.execute_script("return innerHeight")
    assert _errors(driver) == []


def test_names_from_the_model_stay_text(viewer_site, driver):
    url, slug = viewer_site
    _open(driver, f"{url}/tasks/{slug}.html")
    names = sorted({n for n, _ in driver.execute_script(_MATERIALS)})
    assert names == [EVIL_BODY, "world"]
    _hover(driver, "#mji-joint-0")  # the joint "*bold*|pipe" moves the body <script>…
    time.sleep(0.3)
    assert _lit(driver) == {EVIL_BODY: [0.1, 0.55, 1.0]}
    driver.execute_script(
        "document.querySelector('model-viewer').scrollIntoView({block: 'center'})"
    )
    time.sleep(1.0)
    points = driver.execute_script(_SCREEN_POINTS)
    _click_view(driver, *points[EVIL_BODY])
    assert _wait(driver, "return !document.querySelector('.mji-viewer-rows').hidden", 5)
    panel = driver.execute_script(_PANEL)
    assert panel["code"] == EVIL_BODY
    assert [h for h, _ in panel["links"]] == ["#mji-joint-0", "#mji-actuator-0"]
    assert panel["links"][0][1] == "joint 0: *bold*|pipe"
    injected = driver.execute_script(
        "return document.querySelectorAll('.mji-viewer-rows script, .mji-viewer-rows b').length"
    )
    assert injected == 0
    assert _errors(driver) == []
