"""The reports committed under site/reports are what `describe` says on this install.

For every family whose reports were made on this install's MuJoCo and packages (the main venv
makes Gymnasium's, Adroit's, Maze's and dm_control's; the mujoco 3.3 venv of .ci/run makes
Fetch's, Shadow Hand's, Franka Kitchen's and Meta-World's), tasks are described again with the
steps and seed their meta names and compared with the committed JSON, measured values (env steps
per second) aside and floats to 1e-6 relative (a fit's last bits depend on the BLAS kernel).

By default two tasks per family are described again (the first and the last of its plan);
``MJINSPECT_SITE_REPORTS=all`` describes every one (`bash scripts/build-site` does the same work).
The pages' names are also checked to be escaped wherever the models' names appear.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest

from mjinspect.introspect.families import families, mujoco_version
from mjinspect.introspect.report import to_jsonable
from mjinspect.site.store import read_family, read_meta
from tests.conftest import use_package

ROOT = Path(__file__).resolve().parents[2]
SITE = ROOT / "site"
MEASURED = {("stats", "steps_per_second")}


def _made_here() -> list[tuple[str, str]]:
    """(family, slug) of the committed tasks this install made: its MuJoCo and package versions
    are the ones the family's plan names."""
    from mjinspect.introspect.installed import installed_version

    out = []
    for fam in families():
        stored = read_family(SITE, fam.name)
        if stored is None or stored.versions.get("mujoco") != mujoco_version():
            continue
        if any(
            installed_version(lib) != version
            for lib, version in stored.versions.items()
            if lib not in ("python", "mjinspect")
        ):
            continue
        slugs = [t.slug for t in stored.atlas.tasks]
        if os.environ.get("MJINSPECT_SITE_REPORTS") != "all":
            reported = [s for s in slugs if (SITE / "reports" / fam.name / f"{s}.json").is_file()]
            slugs = reported or slugs
            slugs = list(dict.fromkeys([slugs[0], slugs[-1]]))
        out += [(fam.name, slug) for slug in slugs]
    return out


def _differences(a, b, path=()):
    """Where two JSON values differ (floats to 1e-6 relative), measured paths skipped."""
    if path[-2:] in MEASURED or (len(path) >= 2 and (path[0], path[-1]) in MEASURED):
        return []
    if isinstance(a, dict) and isinstance(b, dict):
        if set(a) != set(b):
            return [(path, sorted(set(a) ^ set(b)))]
        return [d for k in a for d in _differences(a[k], b[k], (*path, k))]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [(path, f"{len(a)} vs {len(b)} items")]
        return [
            d
            for i, (x, y) in enumerate(zip(a, b, strict=True))
            for d in _differences(x, y, (*path, i))
        ]
    numbers = isinstance(a, (int, float)) and isinstance(b, (int, float))
    floats = isinstance(a, float) or isinstance(b, float)
    if numbers and floats and math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-9):
        return []
    if a != b:
        return [(path, f"{a!r} != {b!r}")]
    return []


MADE_HERE = _made_here() if SITE.is_dir() else []


@pytest.mark.skipif(not MADE_HERE, reason="no committed family was made on this install's versions")
@pytest.mark.parametrize(("family", "slug"), MADE_HERE)
def test_committed_report_is_what_describe_says_now(family, slug):
    import warnings

    from mjinspect.errors import UserError
    from mjinspect.introspect.families import packages
    from mjinspect.introspect.targets import load
    from mjinspect.site.jobs import describe_for_site

    for package in packages():  # register the ecosystem's ids for this test module
        if package.importable:
            use_package(package.module)
    meta = read_meta(SITE, family, slug)
    assert meta is not None, f"site/reports/{family}/{slug}.site.json is missing"
    committed = SITE / "reports" / family / f"{slug}.json"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            loaded = load(meta.target, meta.kwargs)
        except UserError as exc:
            assert meta.error == str(exc) and not committed.exists()
            return
        try:  # as the site build describes it (camera images, failed layouts and all)
            outcome = describe_for_site(loaded, steps=meta.steps, seed=meta.seed)
        finally:
            loaded.close()
    if outcome.error is not None:
        assert meta.error == outcome.error and not committed.exists()
        return
    report, layout_error = outcome.report, outcome.layout_error
    assert meta.error is None
    assert layout_error == meta.layout_error
    now = json.loads(json.dumps(to_jsonable(report)))
    then = json.loads(committed.read_text())
    diffs = _differences(then, now)
    assert not diffs, f"{committed.relative_to(ROOT)} differs from describe now: {diffs[:5]}"


@pytest.mark.skipif(not MADE_HERE, reason="no committed family was made on this install's versions")
def test_a_fresh_clone_describes_no_committed_task_again():
    """Every committed report of the families made here is keyed to this install's code and
    versions, so `bash scripts/site` on a fresh clone renders pictures and pages only (a change
    to the introspection code makes every report stale: `bash scripts/build-site` remakes them)."""
    import warnings

    from mjinspect.introspect.families import packages
    from mjinspect.render.images import ImageSettings
    from mjinspect.site.generate import find_work
    from mjinspect.site.plan import BuildOptions, atlas_plan

    for package in packages():  # register the ecosystem's ids for this test module
        if package.importable:
            use_package(package.module)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        made_here = {family for family, _ in MADE_HERE}
        plan = atlas_plan(SITE, versions=True, only=None, write=False)
        plan.here = {t.slug for t in plan.everything if t.family in made_here}
        options = BuildOptions(out=SITE, results=ROOT / "results", write=False, pictures=False)
        work = find_work(plan, options, ImageSettings())
    assert len(work.keys) == len(plan.here) > 0
    stale = sorted(j.task.slug for j in work.todo if j.describe)
    assert not stale, (
        f"{len(stale)} of {len(plan.here)} committed reports of {sorted(made_here)} are not "
        f"keyed to this install's code (first: {stale[:3]}): run `bash scripts/build-site`"
    )


def test_difference_finder_can_fail():
    a = {"stats": {"steps_per_second": 10.0, "mean": [1.0, 2.0]}, "n": 3}
    assert _differences(a, {"stats": {"steps_per_second": 99.0, "mean": [1.0, 2.0]}, "n": 3}) == []
    assert (
        _differences(a, {"stats": {"steps_per_second": 10.0, "mean": [1.0, 2.0000001]}, "n": 3})
        == []
    )
    assert _differences(a, {"stats": {"steps_per_second": 10.0, "mean": [1.0, 2.1]}, "n": 3})
    assert _differences(a, {"stats": {"steps_per_second": 10.0, "mean": [1.0]}, "n": 3})
    assert _differences(a, {"stats": {"steps_per_second": 10.0, "mean": [1.0, 2.0]}, "n": 4})


def _committed_pages():
    from mjinspect.introspect.report import EnvReport, from_jsonable

    for fam in families():
        stored = read_family(SITE, fam.name)
        if stored is None:
            continue
        for task in stored.atlas.tasks:
            path = SITE / "reports" / fam.name / f"{task.slug}.json"
            page = SITE / "docs" / "tasks" / f"{task.slug}.md"
            if path.is_file():
                yield task.slug, from_jsonable(EnvReport, json.loads(path.read_text())), page


@pytest.mark.skipif(not (SITE / "reports").is_dir(), reason="no committed reports")
def test_every_model_name_on_the_pages_is_escaped():
    """Names from these packages' models (``robot0:gripper_link``, ``A_ARTz``, ``*bold*`` …) appear
    on their pages only through the Markdown escaper."""
    from mjinspect.render.fmt import md

    checked = 0
    for slug, report, page in _committed_pages():
        assert page.is_file(), f"{slug}: no page"
        text = page.read_text()
        for joint in report.model.joints:
            assert md(joint.label) in text, (slug, joint.label)
            checked += 1
        for body in report.model.bodies:
            name = body.label
            if any(c in name for c in "_*<>|`[]"):
                raw = f"| {name} |"
                assert raw not in text, (slug, name)
    assert checked > 0
