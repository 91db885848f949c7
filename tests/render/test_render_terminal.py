"""`mjinspect.render.terminal`: the rich view keeps short cells whole and shows headers as text."""

from __future__ import annotations

import io
import re

import pytest
from conftest import describe
from rich.console import Console

from mjinspect.render.terminal import SHORT_CELL, cell_width, fit_columns, obs_table, render


@pytest.fixture(scope="module")
def ant_v4():
    return describe("Ant-v4", steps=100)


def _text(report, width: int) -> str:
    buf = io.StringIO()
    render(report, Console(file=buf, width=width, highlight=False))
    return buf.getvalue()


@pytest.mark.parametrize("width", [160, 120, 100])
def test_observation_addresses_are_never_cut(ant_v4, width):
    text = _text(ant_v4, width)
    cells = re.findall(r"│ (q(?:pos|vel)\S*)", text)
    assert len(cells) == ant_v4.observation.size
    assert all(re.fullmatch(r"q(pos|vel)\[\d+\]", c) for c in cells), cells


def test_a_header_with_brackets_is_text_not_markup(ant_v4):
    assert "field[element]" in _text(ant_v4, 160)


def test_long_columns_give_up_room_before_short_ones(ant_v4):
    table = obs_table(ant_v4.observation.rows, stats=(ant_v4.stats.mean, ant_v4.stats.std))
    natural = [c.width for c in fit_columns(table).columns]
    total = sum(natural) + 3 * len(natural) + 1
    narrower = [c.width for c in fit_columns(table, width=total - 4).columns]
    assert sum(narrower) == sum(natural) - 4
    # the shorter columns kept their width: the room came from the widest
    for before, after in zip(natural, narrower, strict=True):
        if before <= min(natural):
            assert after == before
    assert max(natural) <= 60 and len("qpos[2]") <= SHORT_CELL


@pytest.mark.parametrize(
    "cell",
    [
        "qpos[2]",
        "[italic]body 4[/] [dim](unnamed)[/]",
        "\\[bold]x\\[/]",  # escaped markup: printed as text
        "a\\\\[b]",  # an escaped backslash, then a tag
        "a\\\\\\[b]",  # an escaped backslash, then an escaped bracket
        "[red]unattributed[/]\nsecond line, longer",
        "N·m kg·m²",
        "plain [2, 3] and [#ff0000]colour[/]",
    ],
)
def test_cell_width_is_what_rich_prints(cell):
    from rich.text import Text

    assert cell_width(cell) == max(Text.from_markup(line).cell_len for line in cell.split("\n"))


def test_a_renderable_cell_has_no_width_of_its_own():
    from rich.text import Text

    assert cell_width(Text("qpos[2]")) == 0


def test_the_action_layout_says_it_was_verified_one_to_one(ant_v4):
    text = _text(ant_v4, 200)
    assert "Action layout verified (each index i is written to ctrl[i] unchanged)" in text
    assert "rebuilt on 8 action vectors, largest error 0." in text


def test_a_probed_action_layout_prints_what_each_index_writes_as_text(ant_v4):
    import dataclasses

    from mjinspect.introspect.report import (
        ActionBase,
        ActionEffect,
        ActionReport,
        ActionVerification,
    )

    itself = ActionBase("mocap_pos", 0, "[b]m[/b]", "body", "x")
    effect = ActionEffect("mocap_pos", 0, "[b]m[/b]", "body", "x", "m", 0.01, 0.0, itself)
    effect = dataclasses.replace(effect, clip=(-0.5, 0.5))
    row = dataclasses.replace(ant_v4.action.rows[0], mapping="delta", effects=(effect,))
    row = dataclasses.replace(row, actuator=None, gear=None)
    check = ActionVerification(8, 0.5, False, ("ctrl[3]",))
    action = ActionReport(1, (row,), False, None, probes=9, verification=check, note="[red]x")
    text = _text(dataclasses.replace(ant_v4, action=action), 200)
    # names are text, not markup (a long cell wraps in its column)
    assert "mocap_pos[0] (body [b]m[/b], x, m) = clip(mocap_pos[0] +" in text
    assert "0.01·a, [-0.5, 0.5])" in text
    assert "Action layout FAILED (probed): 9 env.step calls" in text
    assert "not rebuilt: ctrl[3]" in text and "[red]x" in text
