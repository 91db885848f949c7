"""Tests of mjinspect.render.fmt: numbers, ranges and text as the renderers print them.

``md`` and ``code`` are checked by rendering their output with real Markdown renderers: the
site's Python-Markdown and CommonMark (markdown-it, GFM tables).
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from conftest import HtmlTables, obs_row, to_html

from mjinspect.introspect.report import Derivation, Minus
from mjinspect.render import fmt


@pytest.mark.parametrize(
    ("x", "digits", "text"),
    [
        (None, 4, "-"),
        (True, 4, "yes"),
        (False, 4, "no"),
        (3, 4, "3"),
        (np.int64(3), 4, "3"),
        (0.0, 4, "0"),
        (-0.0, 4, "0"),
        (math.nan, 4, "nan"),
        (math.inf, 4, "inf"),
        (-math.inf, 4, "-inf"),
        (0.123456, 4, "0.1235"),
        (np.float32(0.1), 4, "0.1"),
        (1.5e-5, 4, "1.5e-05"),
        (23000.0, 4, "23000"),  # not 2.3e+04
        (12345.6, 4, "12346"),
        (-23456.7, 4, "-23457"),
        (999999999.0, 4, "999999999"),
        (2.5e9, 4, "2.5e+09"),
        (math.pi, 2, "3.1"),
        (math.pi, 6, "3.14159"),
    ],
)
def test_num(x, digits, text):
    assert fmt.num(x, digits) == text


@pytest.mark.parametrize(
    ("call", "text"),
    [
        (lambda: fmt.rng(None), "-"),
        (lambda: fmt.rng((-1, 1)), "[-1, 1]"),
        (lambda: fmt.rng((-0.5, math.inf)), "[-0.5, inf]"),
        (lambda: fmt.rng((-math.pi / 2, math.pi / 2), 3), "[-1.57, 1.57]"),
        (lambda: fmt.vec(None), "-"),
        (lambda: fmt.vec((0, 0, -9.81)), "(0, 0, -9.81)"),
        (lambda: fmt.vec((1 / 3,)), "(0.333)"),
        (lambda: fmt.vec(np.array([1.0, 2.5])), "(1, 2.5)"),
        (lambda: fmt.gear((150, 0, 0, 0, 0, 0)), "150"),
        (lambda: fmt.gear((0, 0, 1, 0, 0, 0)), "(0, 0, 1, 0, 0, 0)"),
        (lambda: fmt.gear((2.5, 0, 0, 0, 0, 1)), "(2.5, 0, 0, 0, 0, 1)"),
        (lambda: fmt.uniform(()), "-"),
        (lambda: fmt.uniform((0.5,) * 6), "0.5"),
        (lambda: fmt.uniform((1 / 3,) * 3), "0.3333"),
        (lambda: fmt.uniform((1, 2)), "(1, 2)"),
        (lambda: fmt.entity("joint", "hip_1"), "joint hip_1"),
        (lambda: fmt.entity("body", "body 4 (child of aux_1)"), "body 4 (child of aux_1)"),
        (lambda: fmt.entity("body", "bodyguard"), "body bodyguard"),
        (lambda: fmt.entity(None, "qpos"), "qpos"),
        (lambda: fmt.entity("joint", None), "-"),
        (lambda: fmt.count(0, "run"), "0 runs"),
        (lambda: fmt.count(1, "run"), "1 run"),
        (lambda: fmt.count(2, "seed"), "2 seeds"),
        (lambda: fmt.stat(None), "n/a"),
        (lambda: fmt.stat(SimpleNamespace(mean=-133.24, std=None)), "-133.2"),
        (lambda: fmt.stat(SimpleNamespace(mean=-133.24, std=12.0)), "-133.2 ± 12.0"),
        (lambda: fmt.stat(SimpleNamespace(mean=2501.6, std=80.44), 0), "2502 ± 80"),
    ],
)
def test_ranges_vectors_and_labels(call, text):
    assert call() == text


@pytest.mark.parametrize(
    ("row", "text"),
    [
        (obs_row("identity"), "identity"),
        (obs_row("sin"), "sin"),
        (obs_row("clip", clip=(-10.0, 10.0)), "clip [-10, 10]"),
        (obs_row("scale", scale=0.5), "scale × 0.5"),
        (
            obs_row("difference", minus=Minus(field="xpos", element=12, entity="target")),
            "difference − xpos[12] (target)",
        ),
    ],
)
def test_transform(row, text):
    assert fmt.transform(row) == text


def test_a_derived_row_is_derived_and_another_row_is_refused():
    velocity = Derivation("velocity", "site", 0, "object0", 3)
    assert fmt.transform(obs_row("derived", derivation=velocity)) == (
        "velocity of site object0 (lin_x, Jacobian · qvel)"
    )
    with pytest.raises(ValueError, match="not a derived row"):
        fmt.derived(obs_row("identity"))


def test_measured_is_marked_for_the_site_check():
    assert fmt.measured(1234.5678) == (
        '<span class="mji-measured" title="measured while building">1235</span>'
    )
    assert ">-<" in fmt.measured(None)


@pytest.mark.parametrize(
    "value",
    [
        "plain",
        "yes",
        "no",
        "null",
        "1.0",
        "a: b",
        "#not a comment",
        "- item",
        'say "hi"',
        "é ü",
        "",
        3,
        1.5,
        True,
        None,
    ],
)
def test_yaml_scalars_read_back_as_the_value(value):
    text = fmt.yaml(value)
    assert "\n" not in text
    assert yaml.safe_load(f"key: {text}") == {"key": value}


HOSTILE = [
    "<script>alert(1)</script>",
    "*bold*|pipe",
    "a_b_c",
    "[x](y)",
    "![img](x.png)",
    "back\\slash",
    "`tick`",
    "#heading",
    "{braces}",
    "&amp; &lt;",
    "<b>cam</b>|*x*",
    "line\nbreak",
    "x~y~",
]


@pytest.mark.parametrize(
    ("renderer", "name"),
    [(r, n) for r in ("site", "commonmark") for n in HOSTILE],
)
def test_md_cell_reads_as_the_text_in_one_cell(renderer, name):
    html = to_html(f"| name | next |\n|---|---|\n| {fmt.md(name)} | end |\n", renderer)
    tables = HtmlTables(html)
    assert tables.rows == [["name", "next"], [name.replace("\n", " "), "end"]]
    assert set(tables.tags) <= {"table", "thead", "tbody", "tr", "th", "td"}  # no markup made


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("<script>alert(1)</script>", "&lt;script&gt;alert(1)&lt;/script&gt;"),
        ("*bold*|pipe", "\\*bold\\*\\|pipe"),
        ("a&b", "a&amp;b"),
        ("one\ntwo", "one two"),
        (3.5, "3.5"),
    ],
)
def test_md_escapes(text, expected):
    assert fmt.md(text) == expected
    assert "<" not in fmt.md(text)


@pytest.mark.parametrize(
    ("text", "span"),
    [
        ("plain", "`plain`"),
        ("a`b", "``a`b``"),
        ("a``b", "```a``b```"),
        ("`x`", "`` `x` ``"),
        ("<i>x</i>", "`<i>x</i>`"),
        ("one\ntwo", "`one two`"),
    ],
)
def test_code_spans_survive_backticks_and_html(text, span):
    assert fmt.code(text) == span
    html = to_html(f"see {span} here\n", "site")
    tables = HtmlTables(f"<table><tr><td>{html}</td></tr></table>")
    assert tables.rows == [[f"see {text.replace(chr(10), ' ')} here"]]
    assert tables.tags.count("code") == 1 and "i" not in tables.tags


def _effect(**fields):
    from mjinspect.introspect.report import ActionEffect

    base = dict(field="ctrl", element=3, entity="A_ARRz", entity_type="actuator", component=None)
    return ActionEffect(**(base | {"unit": "-", "scale": 1.5, "offset": 0.5} | fields))


@pytest.mark.parametrize(
    ("fields", "text"),
    [
        ({}, "ctrl[3] (actuator A_ARRz) = 0.5 + 1.5·a"),
        ({"scale": 1.0, "offset": 0.0}, "ctrl[3] (actuator A_ARRz) = a"),
        ({"scale": -1.0, "offset": -0.25, "unit": "m"}, "ctrl[3] (actuator A_ARRz, m) = -0.25 - a"),
        ({"scale": 0.0, "offset": 0.0}, "ctrl[3] (actuator A_ARRz) = 0"),
        ({"clip": (-1.8, math.inf)}, "ctrl[3] (actuator A_ARRz) = clip(0.5 + 1.5·a, [-1.8, inf])"),
        ({"shared_with": (1, 2)}, "ctrl[3] (actuator A_ARRz) = 0.5 + 1.5·a (plus the terms of "
         "action 1, 2)"),
        ({"offset_varies": True, "offset": -1.769}, "ctrl[3] (actuator A_ARRz) = c + 1.5·a; "
         "c = -1.769 after the reset, changing with the env's state"),
    ],
)  # fmt: skip
def test_effect_says_what_an_index_writes(fields, text):
    assert fmt.effect(_effect(**fields)) == text


def test_effect_names_what_the_actuator_drives_and_its_gear():
    drives = {"target_type": "site", "target": "hand", "gear": (0, 0, 1, 0, 0, 0)}
    assert fmt.effect(_effect(**drives, component="expmap_x", unit="rad")) == (
        "ctrl[3] (actuator A_ARRz → site hand, expmap_x, gear (0, 0, 1, 0, 0, 0), rad) = 0.5 + 1.5·a"
    )


def test_effect_names_the_value_a_delta_starts_from():
    from mjinspect.introspect.report import ActionBase

    mocap = dict(field="mocap_pos", element=1, entity="mocap", entity_type="body", component="y")
    itself = ActionBase("mocap_pos", 1, "mocap", "body", "y")
    gripper = ActionBase("xpos", 58, "robot0:gripper_link", "body", "y")
    own = _effect(**mocap, unit="m", scale=0.01, offset=0.0, base=itself, clip=(0.4, 1.0))
    assert (
        fmt.effect(own) == "mocap_pos[1] (body mocap, y, m) = clip(mocap_pos[1] + 0.01·a, [0.4, 1])"
    )
    fetch = _effect(**mocap, unit="m", scale=0.05, offset=0.0, base=gripper)
    assert fmt.effect(fetch) == (
        "mocap_pos[1] (body mocap, y, m) = xpos[58] (body robot0:gripper_link, y) + 0.05·a"
    )
    quat = _effect(**(mocap | {"field": "mocap_quat", "component": "qw"}), unit="unitless",
                   scale=0.0, offset=1.0)  # fmt: skip
    assert fmt.effect(quat) == "mocap_quat[1] (body mocap, qw, unitless) = 1"


@pytest.mark.parametrize(("adr", "n", "text"), [(3, 1, "3"), (0, 3, "0–2"), (5, 4, "5–8")])
def test_controls(adr, n, text):
    assert fmt.controls(adr, n) == text
