"""The site's documentation audits: stored beside the committed reports, reused where the env's
class is not importable, shown on each task page and counted on the overview page."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

from mjinspect.audit.stored import read_audit, refresh_audits
from mjinspect.render.audit import overview_view, task_view
from mjinspect.render.markdown import render
from mjinspect.site.tasks import task_for

ROOT = Path(__file__).resolve().parents[2]
SITE = ROOT / "site"


def _copy(tmp_path: Path, *slugs: str, family: str = "gymnasium") -> Path:
    out = tmp_path / "site"
    (out / "reports" / family).mkdir(parents=True)
    for slug in slugs:
        for ext in (".json", ".audit.json"):
            src = SITE / "reports" / family / f"{slug}{ext}"
            if src.exists():
                shutil.copy(src, out / "reports" / family / src.name)
    return out


def test_committed_gymnasium_audits_are_current(tmp_path):
    slugs = sorted(
        p.name[: -len(".json")] for p in (SITE / "reports" / "gymnasium").glob("*-v[45].json")
    )
    assert len(slugs) == 21
    out = _copy(tmp_path, *slugs)
    result = refresh_audits(out)
    assert result.written == () and result.unchanged == 21, (
        "stale audits: run `mjinspect site audit` and commit site/reports"
    )


def test_an_audit_is_recomputed_from_the_report_alone(tmp_path):
    out = _copy(tmp_path, "Hopper-v5")
    (out / "reports" / "gymnasium" / "Hopper-v5.audit.json").unlink()
    result = refresh_audits(out)
    assert result.written == ("reports/gymnasium/Hopper-v5.audit.json",)
    stored = read_audit(out, "gymnasium", "Hopper-v5")
    report = (out / "reports" / "gymnasium" / "Hopper-v5.json").read_bytes()
    assert stored.report_sha256 == hashlib.sha256(report).hexdigest()
    assert stored.versions["gymnasium"] and stored.audit.counts["transform"] == 1


def test_a_class_not_importable_here_keeps_its_stored_audit(tmp_path):
    out = _copy(tmp_path, "Hopper-v5")
    path = out / "reports" / "gymnasium" / "Hopper-v5.json"
    data = json.loads(path.read_text())
    data["target"]["entry_point"] = "no_such_package_xyz.envs:HopperEnv"
    path.write_text(json.dumps(data))
    before = (out / "reports" / "gymnasium" / "Hopper-v5.audit.json").read_bytes()
    result = refresh_audits(out)
    assert "no_such_package_xyz" in result.reused["gymnasium/Hopper-v5"]
    assert (out / "reports" / "gymnasium" / "Hopper-v5.audit.json").read_bytes() == before
    # without a stored audit the page says so
    (out / "reports" / "gymnasium" / "Hopper-v5.audit.json").unlink()
    refresh_audits(out)
    assert read_audit(out, "gymnasium", "Hopper-v5") is None
    text = render("site/audit_section.md.j2", audit=task_view(None))
    assert "## Where the documentation differs" in text and "Not audited: no audit" in text


def test_task_section_and_overview_page():
    hopper = read_audit(SITE, "gymnasium", "Hopper-v5")
    text = render("site/audit_section.md.j2", audit=task_view(hopper))
    assert (
        "| transform not said (clip, sin, cos, × dt, ÷ a length) | line 43 (Observation Space) | obs\\[5–10\\]"
        in text
    )
    assert "clipped to \\[-10, 10\\]" in text
    cheetah = read_audit(SITE, "dm_control", "dm_control_cheetah-run-v0")
    text = render("site/audit_section.md.j2", audit=task_view(cheetah))
    assert "Not audited: the env is made by a function" in text
    tasks = [
        (task_for("Hopper-v5"), hopper),
        (task_for("Ant-v5"), read_audit(SITE, "gymnasium", "Ant-v5")),
        (task_for("dm_control/cheetah-run-v0"), cheetah),
    ]
    view = overview_view(tasks)
    page = render("site/audit.md.j2", au=view)
    assert view["findings"] == len(hopper.audit.findings) + len(tasks[1][1].audit.findings)
    assert "2 tasks audited" in page and "## Not audited" in page
    names = {k["kind"]: (k["findings"], k["tasks"]) for k in view["kinds"]}
    assert names["name that does not exist"] == (4, 1)  # Ant's angle_1…angle_4
    assert names["action unit (gear × action, servo target)"] == (2, 2)
    assert "](tasks/Ant-v5.md#where-the-documentation-differs)" in page


def test_committed_overview_page_is_in_the_nav():
    assert "  - Documentation audit: audit.md" in (SITE / "mkdocs.yml").read_text()
    page = (SITE / "docs" / "audit.md").read_text()
    assert "## By kind" in page and "## By task" in page


def test_every_finding_kind_has_a_title_on_the_pages():
    from mjinspect.audit.result import FindingKind
    from mjinspect.render.audit import KIND_TITLES

    missing = [k.value for k in FindingKind if k not in KIND_TITLES]
    assert not missing, f"no page title for finding kinds {missing}"
    assert len(set(KIND_TITLES.values())) == len(KIND_TITLES)  # two kinds, one title: ambiguous
