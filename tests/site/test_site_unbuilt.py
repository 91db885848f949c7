"""A site whose pictures were not built: it still builds with ``mkdocs build --strict``, carries
the package's CSS and JS, and each page says how to build the pictures it lacks instead of
linking a file that is not there; a picture that is there is linked (decided per file).

Two small tasks, described with few steps and no pictures; one of them pictured afterwards.
"""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from mjinspect import site
from mjinspect.site.pages import BUILD_PICTURES

TASKS = ["InvertedPendulum-v5", "Reacher-v5"]
SENTENCE = f"Pictures were not built for this page: `{BUILD_PICTURES}` renders them."


@pytest.fixture(scope="module")
def unbuilt(tmp_path_factory):
    root = tmp_path_factory.mktemp("unbuilt")
    out = root / "site"
    site.build_site(
        TASKS, out=out, results=root / "no-results", sweeps=None, pictures=False,
        versions=False, steps=100, jobs=1,
    )  # fmt: skip
    return out


def _mkdocs_strict(out, dest):
    return subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-f", str(out / "mkdocs.yml")]
        + ["-d", str(dest)],
        capture_output=True,
        text=True,
        env={"NO_MKDOCS_2_WARNING": "1", "PATH": "/usr/bin:/bin"},
        check=False,
    )


def test_a_site_without_pictures_builds_strict_with_its_css_and_js(unbuilt, tmp_path):
    for name in ("mjinspect.css", "model-viewer.min.js"):
        assert (unbuilt / "docs" / "assets" / "mjinspect" / name).stat().st_size > 1000
    result = _mkdocs_strict(unbuilt, tmp_path / "html")
    assert result.returncode == 0, result.stdout + result.stderr
    assert (tmp_path / "html" / "assets" / "mjinspect" / "mjinspect.css").is_file()


@pytest.mark.parametrize("target", TASKS)
def test_a_page_without_pictures_says_how_to_build_them(unbuilt, target):
    page = (unbuilt / "docs" / "tasks" / f"{site.task_for(target).slug}.md").read_text()
    assert SENTENCE in page
    for link in (".webp", ".glb", "<model-viewer", "<img"):
        assert link not in page
    index = (unbuilt / "docs" / "index.md").read_text()
    assert "thumb.webp" not in index


def test_a_picture_on_disk_is_linked_and_a_missing_one_named(unbuilt, tmp_path):
    out = tmp_path / "site"
    shutil.copytree(unbuilt, out)
    target = TASKS[0]
    kwargs = {"out": out, "results": tmp_path / "no-results", "sweeps": None, "versions": False}
    site.build_site(TASKS, pictures=True, steps=100, jobs=1, **kwargs)
    slug = site.task_for(target).slug
    page = (out / "docs" / "tasks" / f"{slug}.md").read_text()
    base = f"assets/tasks/{slug}"
    for name in ("free.webp", "rollout.webp", "model.glb"):
        assert (out / "docs" / base / name).is_file()
        assert f'src="../{base}/{name}"' in page
    assert f"{base}/thumb.webp" in (out / "docs" / "index.md").read_text()
    assert "not built" not in page
    # pictures gone from disk are named, not linked, by the next build (even --no-pictures)
    (out / "docs" / base / "free.webp").unlink()
    (out / "docs" / base / "model.glb").unlink()
    site.build_site(TASKS, pictures=False, steps=100, jobs=1, **kwargs)
    page = (out / "docs" / "tasks" / f"{slug}.md").read_text()
    assert f'src="../{base}/rollout.webp"' in page
    assert f"{base}/free.webp" not in page and f"{base}/model.glb" not in page
    stills = page.count("<figure>") + 1  # the stills left, and the missing free camera
    assert f"1 of the {stills + 1} pictures of this page were not built here" in page
    assert f"The 3D model of this page was not built here: `{BUILD_PICTURES}`" in page
    result = _mkdocs_strict(out, tmp_path / "html")
    assert result.returncode == 0, result.stdout + result.stderr


def test_an_atlas_without_pictures_says_so_on_its_home_and_family_pages(tmp_path):
    """Rendered from committed reports (whose metas plan thumbnails) without pictures: the home
    page and each family index count the thumbnails not built and name the command."""
    from tests.site.test_site_browser_tables import PAGES, _small_site

    out = tmp_path / "site"
    _small_site(out)
    site.build_site(out=out, results=tmp_path / "none", pictures=False, only=())
    sentence = f"of the thumbnails below were not built here: `{BUILD_PICTURES}` renders them."
    home = (out / "docs" / "index.md").read_text()
    assert f"{len(PAGES)} {sentence}" in home and "thumb.webp" not in home
    for family in PAGES:
        index = (out / "docs" / "families" / family / "index.md").read_text()
        assert f"1 {sentence}" in index, family
        assert "thumb.webp" not in index, family
