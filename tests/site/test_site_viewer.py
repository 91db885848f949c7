"""Tests of mjinspect.site.viewer (the body of each table row, for the 3D view) and of the marks
the task page's tables carry: read from committed reports (site/reports) and a tiny model file."""

from __future__ import annotations

import html
import re
from pathlib import Path

import pytest

from mjinspect.render import fmt
from mjinspect.render.markdown import describe_markdown, render
from mjinspect.site.store import read_report
from mjinspect.site.viewer import row_bodies

SITE = Path(__file__).resolve().parents[2] / "site"

ARM = """<mujoco model="arm">
  <worldbody>
    <body name="a|*b*&lt;" pos="0 0 1">
      <joint name="j1" type="hinge"/>
      <geom type="capsule" size="0.05 0.2"/>
      <site name="tip"/>
    </body>
    <body name="other" pos="1 0 1"><joint name="j2" type="slide"/><geom type="box" size=".1 .1 .1"/></body>
  </worldbody>
  <tendon><fixed name="t"><joint joint="j1" coef="1"/><joint joint="j2" coef="1"/></fixed></tendon>
  <actuator>
    <motor name="on_site" site="tip" gear="0 0 1 0 0 0"/>
    <motor name="on_tendon" tendon="t"/>
    <motor name="on_j2" joint="j2"/>
  </actuator>
</mujoco>"""


def _report(family: str, slug: str):
    report = read_report(SITE, family, slug)
    if report is None:
        pytest.skip(f"site/reports has no committed report of {slug}")
    return report


def test_ant_rows_name_their_bodies():
    report = _report("gymnasium", "Ant-v5")
    bodies = row_bodies(report)
    rows = report.observation.rows
    assert len(bodies.observation) == len(rows) == 105
    # qpos of the root joint → the torso; a hip → its leg; cfrc_ext of a body → that body
    assert bodies.observation[0] == "torso"
    hip = next(i for i, r in enumerate(rows) if r.entity == "hip_1" and r.field == "qpos")
    assert bodies.observation[hip] == next(
        j.body_label for j in report.model.joints if j.label == "hip_1"
    )
    force = [i for i, r in enumerate(rows) if r.field == "cfrc_ext"]
    assert [bodies.observation[i] for i in force] == [rows[i].entity for i in force]
    # actions in ctrl order: hip_4 first (Ant's order differs from its joints')
    hip_4 = next(j.body_label for j in report.model.joints if j.label == "hip_4")
    assert bodies.action[0] == bodies.actuators[0] == hip_4
    assert len(bodies.joints) == len(report.model.joints)
    assert None not in bodies.action


def test_model_file_rows(tmp_path):
    from mjinspect.api import describe

    path = tmp_path / "arm.xml"
    path.write_text(ARM)
    report = describe(str(path), cache=False)
    bodies = row_bodies(report)
    assert bodies.joints == ("a|*b*<", "other")
    # a site's actuator → the site's body; a tendon's → none; a joint's → the joint's body
    assert bodies.actuators == ("a|*b*<", None, "other")
    assert bodies.observation == () and bodies.action == ()


def test_attr_escapes_everything_markdown_or_html_reads():
    text = "a|*b*<&\"'`_[x] ü"
    escaped = fmt.attr(text)
    assert re.fullmatch(r"[A-Za-z0-9 .\-&#;]*", escaped)
    assert "|" not in escaped and "<" not in escaped and '"' not in escaped
    assert html.unescape(escaped) == text


def test_marks_on_site_pages_only():
    report = _report("gymnasium", "Hopper-v5")
    plain = describe_markdown(report)
    assert "mji-body" not in plain
    bodies = row_bodies(report)
    page = render("partials/joints.md.j2", r=report, m=report.model, viewer=bodies)
    marks = re.findall(r'<span class="mji-body" id="mji-joint-(\d+)" data-mji-table="joint" '
                       r'data-mji-body="([^"]*)"></span>', page)  # fmt: skip
    assert marks == [(str(i), b) for i, b in enumerate(bodies.joints)]
