"""Tests of mjinspect.render.markdown: the jinja2 environment and the describe report's Markdown.

The Markdown is rendered to HTML (the site's Python-Markdown and CommonMark) to check that model
names stay text: no element is made from them and table rows keep their cells.
"""

from __future__ import annotations

import shutil
from html import escape
from pathlib import Path
from types import SimpleNamespace

import gymnasium
import jinja2
import mujoco
import pytest
from conftest import HtmlTables, describe, to_html

from mjinspect.render import fmt
from mjinspect.render.markdown import describe_markdown, environment, render

SCRIPT = "<script>alert(1)</script>"
BOLD = "*bold*|pipe"

# Hostile names on every kind of element the report lists (XML-escaped in the attributes).
HOSTILE = """
<mujoco model="hostile">
  <worldbody>
    <body name="&lt;script&gt;alert(1)&lt;/script&gt;">
      <joint name="*bold*|pipe"/>
      <geom name="&lt;img src=x onerror=alert(2)&gt;" size=".1"/>
      <site name="[link](javascript:alert(3))"/>
      <body name="*bold*|pipe" pos="0 0 .3">
        <joint name="&lt;script&gt;alert(1)&lt;/script&gt;" type="slide"/><geom size=".1"/>
      </body>
    </body>
  </worldbody>
  <tendon><fixed name="`tick`|t"><joint joint="*bold*|pipe" coef="1"/></fixed></tendon>
  <actuator>
    <motor name="&lt;script&gt;alert(1)&lt;/script&gt;" joint="*bold*|pipe" ctrlrange="-1 1"/>
    <motor name="_under_" tendon="`tick`|t"/>
  </actuator>
  <sensor><jointpos name="*bold*|pipe" joint="*bold*|pipe"/></sensor>
</mujoco>
"""

FILTERS = [
    "num",
    "rng",
    "vec",
    "gear",
    "controls",
    "effect",
    "entity",
    "transform",
    "uniform",
    "md",
    "code",
    "count",
    "stat",
    "measured",
    "yaml",
]


def test_one_shared_environment_with_the_fmt_filters():
    env = environment()
    assert env is environment()
    for name in FILTERS:
        assert env.filters[name] is getattr(fmt, name), name
    assert env.autoescape("describe.md.j2") is False  # Markdown escapes through the md filter
    assert env.autoescape("page.html") is True


@pytest.mark.parametrize(
    ("source", "context"),
    [
        ("{{ r.missing }}", {"r": SimpleNamespace(present=1)}),
        ("{{ nothing | md }}", {}),
        ("{% for x in r.rows %}{{ x }}{% endfor %}", {"r": SimpleNamespace()}),
    ],
)
def test_a_missing_field_raises_instead_of_printing_nothing(source, context):
    with pytest.raises(jinja2.UndefinedError):
        environment().from_string(source).render(**context)


def test_a_template_without_its_report_raises():
    with pytest.raises(jinja2.UndefinedError, match="'r' is undefined"):
        render("describe.md.j2")


@pytest.fixture(scope="module")
def hostile_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("md") / "hostile.xml"
    path.write_text(HOSTILE)
    return path


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    path = tmp_path_factory.mktemp("md") / "hostile.xml"
    path.write_text(HOSTILE)
    report = describe(str(path), sections=("model",))
    return mujoco.MjModel.from_xml_path(str(path)), describe_markdown(report)


def test_hostile_names_never_reach_the_markdown_as_markup(hostile):
    _, text = hostile
    assert "<script>" not in text and "<img" not in text
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert r"\*bold\*\|pipe" in text and "*bold*|pipe" not in text
    assert r"\[link\](javascript:alert(3))" in text


def table(tables: HtmlTables, first_header: str, second_header: str) -> list[list[str]]:
    (found,) = [t for t in tables.tables if t[0][:2] == [first_header, second_header]]
    return found


@pytest.mark.parametrize("renderer", ["site", "commonmark"])
def test_hostile_names_render_as_text_in_their_cells(hostile, renderer):
    model, text = hostile
    html = to_html(text, renderer)
    tables = HtmlTables(html)
    assert not {"script", "img", "a"} & set(tables.tags)
    for t in tables.tables:  # no name split a row: every row has its header's cells
        assert {len(row) for row in t} == {len(t[0])}, t[0]

    def names(obj, n):
        return [mujoco.mj_id2name(model, obj, i) for i in range(n)]

    assert [r[1] for r in table(tables, "id", "joint")[1:]] == names(
        mujoco.mjtObj.mjOBJ_JOINT, model.njnt
    )
    assert [r[1] for r in table(tables, "ctrl", "actuator")[1:]] == names(
        mujoco.mjtObj.mjOBJ_ACTUATOR, model.nu
    )
    assert [r[1] for r in table(tables, "id", "tendon")[1:]] == ["`tick`|t"]
    assert [r[1] for r in table(tables, "id", "sensor")[1:]] == [BOLD]
    # the body tree: each body's name in bold, as written
    for name in names(mujoco.mjtObj.mjOBJ_BODY, model.nbody)[1:]:
        assert f"<strong>{escape(name, quote=False)}</strong>" in html


def _hostile_action(model_report):
    """A probed, not one-to-one, action layout naming the hostile model's elements."""
    from mjinspect.introspect.report import (
        ActionBase,
        ActionEffect,
        ActionReport,
        ActionRow,
        ActionVerification,
    )

    none = dict.fromkeys(
        ("actuator", "control", "target_type", "target", "qpos_adr", "dof_adr", "gear"), None
    ) | dict.fromkeys(("ctrlrange", "generalized_force_range", "force_unit"), None)

    def row(index, mapping, effects, unexplained=(), **actuator):
        fields = none | {"actuator_named": False} | actuator
        return ActionRow(index, -1.0, 1.0, mapping, effects, unexplained, **fields)

    body = ActionBase("xpos", 3, SCRIPT, "body", "x")
    moves = ActionEffect("mocap_pos", 0, BOLD, "body", "x", "m", 0.05, 0.0, base=body)
    grip = ActionEffect(
        "ctrl", 0, SCRIPT, "actuator", "[link](javascript:alert(3))", "-", 1.0, 0.5,
        clip=(0.0, 1.0), target_type="joint", target=BOLD, gear=(1.0, 0, 0, 0, 0, 0),
    )  # fmt: skip
    a = model_report.actuators[0]
    rows = (
        row(0, "delta", (moves,)),
        row(1, "affine", (grip,), actuator=a.label, control="[link](javascript:alert(3))",
            target_type=a.target_type, target=a.target, gear=a.gear),
        row(2, "nonlinear", (), ("ctrl[1]",)),
    )  # fmt: skip
    quat = ActionEffect("mocap_quat", 0, BOLD, "body", "qw", "unitless", 0.0, 1.0)
    check = ActionVerification(vectors=8, max_abs_error=0.0, ok=False, failed=("ctrl[1]",))
    return ActionReport(
        size=3,
        rows=rows,
        order_differs=False,
        order_note=None,
        probes=30,
        verification=check,
        set_each_step=(quat,),
        note=f"{SCRIPT} {BOLD}",
    )


@pytest.mark.parametrize("renderer", ["site", "commonmark"])
def test_hostile_names_in_a_probed_action_layout_render_as_text(hostile_path, renderer):
    import dataclasses

    report = describe(str(hostile_path), sections=("model",))
    report = dataclasses.replace(report, action=_hostile_action(report.model))
    text = describe_markdown(report)
    assert "<script>" not in text and "*bold*|pipe" not in text
    tables = HtmlTables(to_html(text, renderer))
    assert not {"script", "img", "a"} & set(tables.tags)
    (layout,) = [t for t in tables.tables if t[0][:3] == ["action", "bounds", "mapping"]]
    assert {len(row) for row in layout} == {4}
    assert layout[1][3] == (
        f"mocap_pos[0] (body {BOLD}, x, m) = xpos[3] (body {SCRIPT}, x) + 0.05·a"
    )
    assert layout[2][3] == (
        f"ctrl[0] (actuator {SCRIPT} → joint {BOLD}, [link](javascript:alert(3)), gear 1) = "
        "clip(0.5 + a, [0, 1])"
    )
    assert layout[3][3] == "moves ctrl[1] in a way no fit explains"
    html = to_html(text, renderer)
    assert f"Set by every step whatever the action: mocap_quat[0] (body {escape(BOLD)}" in html
    assert "failed</strong> for ctrl[1]" in html


SECTION_HEADINGS = (
    "## Observation layout",
    "## Action layout",
    "## Reward",
    "## Rollout statistics",
)


@pytest.mark.parametrize(
    ("sections", "shown"),
    [
        (("model",), ()),
        (("model", "action"), ("## Action layout",)),
        (("observation", "action", "reward", "stats"), SECTION_HEADINGS),
    ],
)
def test_the_markdown_has_a_part_for_each_section_in_the_report(sections, shown):
    text = describe_markdown(describe("InvertedPendulum-v5", steps=40, sections=sections))
    assert text.startswith("# InvertedPendulum-v5\n")
    for heading in ("## Options", "## Body tree", "## Joints", "## Actuators (in ctrl order)"):
        assert f"\n{heading}" in text
    assert [h for h in SECTION_HEADINGS if f"\n{h}" in text] == list(shown)


HOSTILE_PATH = "x`<img src=x onerror=alert(1)>`.xml"


def file_target(tmp_path: Path) -> str:
    path = tmp_path / HOSTILE_PATH
    path.write_text(
        "<mujoco><worldbody><body><joint/><geom size='.1'/></body></worldbody></mujoco>"
    )
    return describe_markdown(describe(str(path), sections=("model",)))


def kwarg_target(tmp_path: Path) -> str:
    assets = Path(gymnasium.__file__).parent / "envs" / "mujoco" / "assets"
    path = tmp_path / HOSTILE_PATH
    shutil.copy(assets / "inverted_pendulum.xml", path)
    report = describe("InvertedPendulum-v5", {"xml_file": str(path)}, sections=("model",))
    return describe_markdown(report)


@pytest.mark.parametrize("make", [file_target, kwarg_target])
def test_a_hostile_target_path_stays_text(tmp_path, make):
    html = to_html(make(tmp_path), "site")
    assert "img" not in HtmlTables(html).tags
