"""Transforms and derivation kinds are enums between the layers, plain strings in the JSON."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import describe

from mjinspect.introspect.report import (
    DerivationKind,
    EnvReport,
    Transform,
    from_jsonable,
    to_jsonable,
)

ROOT = Path(__file__).resolve().parents[2]


def test_a_described_row_carries_a_transform_and_its_json_the_plain_name():
    report = describe("InvertedPendulum-v5", steps=30)
    rows = report.observation.rows
    assert all(isinstance(r.transform, Transform) for r in rows)
    data = to_jsonable(report)
    assert {r["transform"] for r in data["observation"]["rows"]} == {"identity"}
    assert json.loads(json.dumps(data))["observation"]["rows"][0]["transform"] == "identity"
    back = from_jsonable(EnvReport, data)
    assert back == report
    assert back.observation.rows[0].transform is Transform.IDENTITY


def test_every_transform_and_kind_of_the_committed_reports_is_a_member():
    seen: set[str] = set()
    kinds: set[str] = set()
    for path in sorted((ROOT / "site" / "reports").glob("*/*.json")):
        if path.name.endswith((".site.json", ".audit.json")) or path.name == "family.json":
            continue
        obs = json.loads(path.read_text()).get("observation") or {}
        rows = [r for key in obs.get("keys") or () for r in key.get("rows") or ()]
        rows += obs.get("rows") or []
        seen |= {r["transform"] for r in rows}
        kinds |= {r["derivation"]["kind"] for r in rows if r.get("derivation")}
    assert seen and kinds, "no committed report read"
    assert seen <= {t.value for t in Transform}
    assert kinds <= {k.value for k in DerivationKind}


def test_a_name_that_is_no_transform_does_not_read_back():
    data = to_jsonable(describe("InvertedPendulum-v5", steps=30))
    data["observation"]["rows"][0]["transform"] = "squared"
    with pytest.raises(TypeError, match="transform"):
        from_jsonable(EnvReport, data)


def test_derivation_kinds_are_the_quantities_derived_reads():
    assert {k.value for k in DerivationKind} == {
        "velocity",
        "euler",
        "quaternion",
        "relative",
        "distance",
    }
