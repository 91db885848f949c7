"""Findings the hand check of issue 30 found wrong (a stratified sample of 40, seed 2026): a row
named by the site its sensor sits on, and a v4 env held to an arguments table that documents v5."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mjinspect.audit import FindingKind, audit_of
from mjinspect.introspect.report import EnvReport, from_jsonable

REPORTS = Path(__file__).resolve().parents[2] / "site" / "reports"


def committed(env_id: str) -> EnvReport:
    (path,) = REPORTS.glob(f"*/{env_id}.json")
    return from_jsonable(EnvReport, json.loads(path.read_text()))


def test_a_sensor_row_named_by_the_site_it_sits_on_is_right():
    pytest.importorskip("gymnasium_robotics")
    report = committed("AdroitHandHammerSparse-v1")
    (sensor,) = [s for s in report.model.sensors if s.label == "S_nail"]
    assert (sensor.object_type, sensor.object) == ("site", "S_target")
    result = audit_of(report)
    assert not [f for f in result.findings if f.kind == FindingKind.ENTITY], result.findings


def test_a_v4_env_is_not_held_to_an_arguments_table_of_v5():
    result = audit_of(committed("HumanoidStandup-v4"))
    kinds = {FindingKind.ARGUMENT_UNKNOWN, FindingKind.ARGUMENT_DEFAULT}
    assert not [f for f in result.findings if f.kind in kinds], result.findings
    # the rows the Version History explains cite it; the one it omits cites the table's version
    table = [n for n in result.not_judged if n.line > 200]  # the Arguments table's rows
    (cited,) = [n for n in table if "the table documents v5" in n.why]
    assert cited.docs == "exclude_current_positions_from_observation" and "not v4" in cited.why
    assert sum("Added" in n.why for n in result.not_judged) >= 5


def test_the_same_table_is_still_judged_for_the_version_it_documents():
    result = audit_of(committed("Reacher-v5"))
    (default,) = [f for f in result.findings if f.kind == FindingKind.ARGUMENT_DEFAULT]
    assert "reward_control_weight" in default.docs and "1" in default.truth
    assert not [n for n in result.not_judged if "the table documents" in n.why]
