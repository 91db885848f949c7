"""A page of every family this venv describes, in headless Chromium: no console errors, every
picture and the animation load, the 3D viewer loads its model, and search finds the task by one
of its joint names.

The families are those whose committed reports (site/reports) were made on this venv's MuJoCo:
Gymnasium, Adroit, Maze and dm_control in the main venv, Fetch, Shadow Hand, Franka Kitchen and
Meta-World in the mujoco 3.3 venv of .ci/run. Each family's first committed task is described
again here (200 random steps) with its pictures, into a small site built with mkdocs.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from mjinspect import site
from mjinspect.introspect.families import families, mujoco_version
from mjinspect.site.store import read_family, read_meta
from tests.conftest import use_package
from tests.site.test_site_browser import (
    _IMAGES_DONE,
    _OPEN_VIEWER,
    _VIEWER_LOADED,
    _errors,
    _material_search,
    _serve,
    _wait,
    driver,
    mkdocs_html,
)
from tests.site.test_site_browser import pytestmark as browser_marks

ROOT = Path(__file__).resolve().parents[2]
SITE = ROOT / "site"
pytestmark = browser_marks

__all__ = ["driver"]  # the fixture, shared with test_site_browser


def _first_tasks() -> dict[str, tuple[str, dict]]:
    """family → (env id, task kwargs) of its first committed task with a report, for the families
    whose reports were made on this venv's MuJoCo."""
    out = {}
    for fam in families():
        stored = read_family(SITE, fam.name)
        if stored is None or stored.versions.get("mujoco") != mujoco_version():
            continue
        for task in stored.atlas.tasks:
            meta = read_meta(SITE, fam.name, task.slug)
            if meta is not None and meta.error is None and meta.layout_error is None:
                out[fam.name] = (task.env_id, dict(task.kwargs))
                break
    return out


FIRST = _first_tasks()


@pytest.fixture(scope="module")
def family_site(tmp_path_factory):
    from mjinspect.introspect.families import packages

    for package in packages():
        if package.importable:
            use_package(package.module)
    targets = [env_id if not kwargs else (env_id, kwargs) for env_id, kwargs in FIRST.values()]
    root = tmp_path_factory.mktemp("families")
    out = root / "site"
    site.build_site(targets, out=out, results=root / "none", versions=False, steps=200)
    with _serve(mkdocs_html(out, root / "html")) as url:
        yield url, out, dict(FIRST)


@pytest.mark.skipif(not FIRST, reason="no committed family was made on this venv's MuJoCo")
def test_a_page_of_every_family_loads_in_chromium(family_site, driver):
    import json

    url, out, tasks = family_site
    from mjinspect.site.atlas import task_slug, task_title

    for family, (env_id, kwargs) in tasks.items():
        slug = task_slug(env_id, kwargs)
        driver.get_log("browser")
        driver.get(f"{url}/tasks/{slug}.html")
        assert driver.title.startswith(task_title(env_id, kwargs)), (family, driver.title)
        driver.execute_script("document.querySelectorAll('img').forEach(i => i.loading = 'eager')")
        assert _wait(driver, _IMAGES_DONE, 30), family
        sizes = driver.execute_script(
            "return [...document.images].map(i => [i.getAttribute('src'), i.naturalWidth])"
        )
        assert len(sizes) >= 2 and all(w > 0 for _, w in sizes), (family, sizes)
        assert any("rollout" in src for src, _ in sizes), (family, sizes)
        driver.execute_script(_OPEN_VIEWER)
        assert _wait(driver, _VIEWER_LOADED, 90), f"{family}: model-viewer did not load its model"
        assert _errors(driver) == [], family

        # search finds the page by one of its joint names
        report = json.loads((out / "reports" / family / f"{slug}.json").read_text())
        joint = next(j["label"] for j in report["model"]["joints"] if j["named"])
        pages = _material_search(driver, url, joint)
        assert slug in pages, f"{family}: searching {joint!r} finds {pages}, not {slug}"
