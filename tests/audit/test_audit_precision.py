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


# ------------------------------------------------ the hand check of seed 2032 (precision-2032.md)


def _humanoid(text: str | None = None):
    """The audit of Humanoid-v5 against its docstring, or against ``text`` (a planted copy)."""
    from gymnasium.envs.registration import registry

    from mjinspect.audit import audit_report, documentation

    docs = documentation(registry["Humanoid-v5"].entry_point, "Humanoid-v5")
    if text is not None:
        docs = type(docs)(text, docs.owner, None, docs.defaults, "v5")
    return docs.doc, audit_report(committed("Humanoid-v5"), docs)


def test_a_component_order_is_filed_at_the_line_of_its_parenthesis():
    doc, result = _humanoid()
    lines = doc.expandtabs().splitlines()
    orders = [f for f in result.findings if f.kind == FindingKind.COMPONENT_ORDER]
    assert {f.truth.split("'s ")[1].split()[0] for f in orders} == {"cvel", "cfrc_ext"}
    for f in orders:  # "(com velocity - …)" is two lines below the bullet "- *cvel (78 …"
        assert f.docs in lines[f.line - 1], (f.line, f.docs)
    # a parenthesis wrapped over two lines is filed at the line where it opens
    cfrc = next(f for f in orders if "cfrc_ext" in f.truth)
    planted = "\n".join(
        ln.replace("force x, y, z and", "force x, y, z\nand") if i == cfrc.line - 1 else ln
        for i, ln in enumerate(doc.splitlines())
    )
    _, moved = _humanoid(planted)
    (again,) = [f for f in moved.findings if "cfrc_ext" in f.truth and f.kind == cfrc.kind]
    assert again.line == cfrc.line


def test_a_component_order_the_docs_get_right_is_no_finding():
    doc, _ = _humanoid()
    # written in MuJoCo's order (rotation first) the claim holds: no finding
    fixed = doc.replace(
        "(external forces - force x, y, z and torque x, y, z)",
        "(external forces - torque x, y, z and force x, y, z)",
    )
    _, right = _humanoid(fixed)
    kinds = [f for f in right.findings if f.kind == FindingKind.COMPONENT_ORDER]
    assert [f.truth.split("'s ")[1].split()[0] for f in kinds] == ["cvel"]


# ------------------------------------------------ the hand check of seed 2033 (precision-2033.md)


def _timesteps(result):
    return [f for f in result.findings if f.kind == FindingKind.TIMESTEP]


def test_a_timing_finding_is_filed_at_the_line_of_its_wrong_number():
    doc, result = _humanoid()
    lines = doc.expandtabs().splitlines()
    (found,) = _timesteps(result)
    # "… (default is $5$)," on one line, "and `frametime` which is $0.001$ …" on the next
    assert "frametime" in found.truth
    assert "`frametime` which is $0.001$" in lines[found.line - 1], (found.line, found.docs)
    assert "`frame_skip` parameter" not in lines[found.line - 1]
    # a wrong frame_skip is filed on its own line, the one before
    skip_said = "`frame_skip` parameter (default is $4$)"
    wrong_skip = doc.replace("`frame_skip` parameter (default is $5$)", skip_said)
    wrong_skip = wrong_skip.replace("$0.001$", "$0.003$")
    _, moved = _humanoid(wrong_skip)
    (skip,) = _timesteps(moved)
    assert skip.truth.startswith("frame_skip is 5")
    assert skip_said in wrong_skip.expandtabs().splitlines()[skip.line - 1]


def test_a_timing_claim_the_docs_get_right_is_no_finding():
    doc, _ = _humanoid()
    _, right = _humanoid(doc.replace("which is $0.001$", "which is $0.003$"))
    assert not _timesteps(right), _timesteps(right)
