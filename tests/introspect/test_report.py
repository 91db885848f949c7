"""Tests of mjinspect.introspect.report: the frozen report dataclasses and ``to_jsonable``."""

from __future__ import annotations

import dataclasses
import inspect
import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import describe, obs_row

from mjinspect.introspect import report
from mjinspect.introspect.report import Minus, Target, TermStats, to_jsonable
from mjinspect.render.jsonout import describe_json

REPORT_CLASSES = [
    cls
    for _, cls in inspect.getmembers(report, inspect.isclass)
    if dataclasses.is_dataclass(cls) and cls.__module__ == report.__name__
]


def test_the_module_defines_the_report_classes():
    names = {cls.__name__ for cls in REPORT_CLASSES}
    assert {"EnvReport", "ModelReport", "ObsRow", "ActionRow", "RewardReport", "Target"} <= names


@pytest.mark.parametrize("cls", REPORT_CLASSES, ids=lambda c: c.__name__)
def test_every_report_dataclass_is_frozen(cls):
    assert cls.__dataclass_params__.frozen


def test_a_report_value_cannot_be_changed():
    target = Target(kind="file", id="a.xml")
    with pytest.raises(dataclasses.FrozenInstanceError):
        target.id = "b.xml"
    assert target.kwargs == {} and target.warnings == ()
    assert Target(kind="env", id="x").kwargs is not Target(kind="env", id="y").kwargs


class Opaque:
    def __repr__(self) -> str:
        return "<opaque thing>"


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        (math.nan, None),
        (math.inf, "inf"),
        (-math.inf, "-inf"),
        (1.5, 1.5),
        (np.float64(math.nan), None),
        (np.float32(math.inf), "inf"),
        (np.float32(0.5), 0.5),
        (np.int64(3), 3),
        (np.bool_(True), True),
        (np.array([1.0, math.nan, -math.inf]), [1.0, None, "-inf"]),
        (np.arange(4).reshape(2, 2), [[0, 1], [2, 3]]),
        ((1, (2, 3)), [1, [2, 3]]),
        ({1: "a", "b": (math.nan,)}, {"1": "a", "b": [None]}),
        (None, None),
        (True, True),
        ("text", "text"),
        (Opaque(), "<opaque thing>"),
        (Path("/tmp/x.xml"), repr(Path("/tmp/x.xml"))),
        ({3, 4}, repr({3, 4})),
        (TermStats, repr(TermStats)),  # a dataclass type is not an instance
    ],
)
def test_to_jsonable(value, expected):
    out = to_jsonable(value)
    assert out == expected and type(out) is type(expected)
    json.dumps(out, allow_nan=False)  # always valid JSON


def test_to_jsonable_nests_dataclasses_field_by_field():
    minus = Minus(field="xpos", element=15, entity="target")
    row = obs_row("difference", element=np.int64(12), minus=minus, clip=(-math.inf, 10.0))
    assert to_jsonable(row) == {
        "index": 0,
        "field": "qpos",
        "element": 12,
        "entity": "root",
        "entity_type": "joint",
        "component": "z",
        "transform": "difference",
        "unit": "m",
        "dead": False,
        "clip": ["-inf", 10.0],
        "minus": {"field": "xpos", "element": 15, "entity": "target"},
        "scale": None,
        "key": None,
        "offset": None,
        "terms": None,
        "source": None,
        "noise": None,
        "note": None,
        "threshold": None,
        "derivation": None,
        "derivation_minus": None,
        "dead_rule": None,
        "idle": False,
        "step_clip": None,
        "step_noise": None,
    }
    assert type(to_jsonable(row)["element"]) is int


@pytest.fixture(scope="module")
def env_report():
    return describe("InvertedPendulum-v5", steps=60, seed=1)


def test_the_json_of_a_real_report_round_trips(env_report):
    text = describe_json(env_report)
    data = json.loads(text)
    assert data == to_jsonable(env_report)
    assert set(data) == {f.name for f in dataclasses.fields(env_report)}
    assert data["target"]["id"] == "InvertedPendulum-v5"
    assert data["stats"]["steps"] == 60 and data["stats"]["seed"] == 1
    assert data["stats"]["mean"] == list(env_report.stats.mean)
    assert len(data["observation"]["rows"]) == env_report.observation.size
    # the text carries no NaN or Infinity token: every value went through to_jsonable
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON {c}")) == data


def test_the_json_of_a_file_report_round_trips(sink_path):
    rep = describe(str(sink_path))
    data = json.loads(describe_json(rep))
    assert data == to_jsonable(rep)
    assert data["observation"] is None and data["action"] is None
    assert [j["label"] for j in data["model"]["joints"]] == [j.label for j in rep.model.joints]
