"""What the site search indexes: the tables' sections carry Material's ``data-search-exclude``
on the site and nothing in the describe command's Markdown, and the names block gives every named
element one line (a paragraph, the search's snippet unit)."""

from __future__ import annotations

from pathlib import Path

import pytest

from mjinspect.render.markdown import describe_markdown, render
from mjinspect.site.store import read_report

SITE = Path(__file__).resolve().parents[2] / "site"


@pytest.fixture(scope="module")
def hopper():
    report = read_report(SITE, "gymnasium", "Hopper-v5")
    if report is None:
        pytest.skip("site/reports has no committed report of Hopper-v5")
    return report


def test_table_sections_are_kept_out_of_the_site_search_only(hopper):
    site = render("partials/joints.md.j2", r=hopper, m=hopper.model, unindex_tables=True)
    assert site.splitlines()[0] == "## Joints { data-search-exclude }"
    plain = describe_markdown(hopper)
    assert "\n## Joints\n" in plain and "data-search-exclude" not in plain


def test_names_block_has_one_paragraph_per_named_element(hopper):
    text = render("site/names.md.j2", m=hopper.model)
    lines = text.splitlines()
    assert lines[0] == '??? info mji-names "Names in this model"'
    rows = [line.strip() for line in lines[1:] if line.strip()]
    # one paragraph each: a blank line after every row
    assert all(line == "" for line in lines[2::2]), lines[:8]
    m = hopper.model
    thigh = next(j for j in m.joints if j.label == "thigh_joint")
    # names escaped for Markdown (the page shows thigh_joint)
    assert f"joint thigh\\_joint: hinge, qpos {thigh.qpos_adr}, body {thigh.body_label}" in rows
    assert "body torso" in rows
    named = [x for x in (*m.bodies, *m.joints, *m.actuators) if x.named]
    sites = [s for b in m.bodies for s in b.sites if s.named]
    assert len(rows) == len(named) + len(sites) + sum(
        1 for x in (*m.tendons, *m.sensors, *m.equalities) if x.named
    )
