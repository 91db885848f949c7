"""Arguments named in prose (tried on the live id; a refusal is one finding over its lines),
sizes said under them (judged against the env built with them), and transforms a table does not
say (a scaling by dt, a division by a length, a clip only step() applies)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import pytest

from mjinspect.audit import Documentation, FindingKind, audit_of, audit_report, documentation
from mjinspect.audit.arguments import Acceptance, Measured
from mjinspect.introspect.report import EnvReport, from_jsonable

REPORTS = Path(__file__).resolve().parents[2] / "site" / "reports"

PROSE = """A test env.

## Observation Space

The observation space is a `Box(-Inf, Inf, (11,), float64)`.
These can be included by passing `exclude_current_positions_from_observation=False` during construction.
In this case, the observation space will be a `Box(-Inf, Inf, ({size},), float64)`.
Contact forces are included only if the argument `use_magic` is set to `True`.
"""


def committed(env_id: str) -> EnvReport:
    (path,) = REPORTS.glob(f"*/{env_id}.json")
    return from_jsonable(EnvReport, json.loads(path.read_text()))


def _probe(name: str, value: Any) -> Acceptance:
    if name == "use_magic":
        return Acceptance(False, "the constructor", f"TypeError: unexpected keyword {name!r}")
    return Acceptance(True, "the constructor")


def _measure(kwargs: Any) -> Measured:
    assert dict(kwargs) == {"exclude_current_positions_from_observation": False}
    return Measured({None: 12}, 3)


def _synthetic(doc: str, report: EnvReport | None = None, **kw: Any):
    report = report or committed("Hopper-v5")
    docs = Documentation(
        doc, "test.Env", None, {}, "v5", probe=kw.get("probe"), measure=kw.get("measure")
    )
    return audit_report(report, docs)


def test_a_size_under_an_argument_is_judged_against_the_env_built_with_it():
    wrong = _synthetic(PROSE.format(size=13), probe=_probe, measure=_measure)
    (size,) = [f for f in wrong.findings if f.kind == FindingKind.OBSERVATION_SIZE]
    assert size.line == 7 and "(13,)" in size.docs
    assert size.truth == (
        "under exclude_current_positions_from_observation=False the observation has 12 entries"
    )
    right = _synthetic(PROSE.format(size=12), probe=_probe, measure=_measure)
    assert not [f for f in right.findings if f.kind == FindingKind.OBSERVATION_SIZE]
    assert right.claims_checked == wrong.claims_checked


def test_an_argument_the_constructor_refuses_is_one_finding_quoting_its_line():
    result = _synthetic(PROSE.format(size=12), probe=_probe, measure=_measure)
    (unknown,) = [f for f in result.findings if f.kind == FindingKind.ARGUMENT_UNKNOWN]
    assert unknown.line == 8 and "`use_magic` is set to `True`" in unknown.docs
    assert "use_magic=True" in unknown.truth and "TypeError" in unknown.truth


def test_without_a_live_env_the_conditional_size_is_not_judged():
    result = _synthetic(PROSE.format(size=13))
    assert not [f for f in result.findings if f.kind == FindingKind.OBSERVATION_SIZE]
    assert any(n.line == 7 and "no live env" in n.why for n in result.not_judged)
    assert any(n.line == 8 and n.docs == "use_magic" for n in result.not_judged)


def _robotics() -> None:
    from conftest import use_package

    use_package("gymnasium_robotics")


def test_antmaze_v5_names_an_argument_its_constructor_refuses():
    _robotics()
    result = audit_of(committed("AntMaze_UMaze-v5"))
    (unknown,) = [f for f in result.findings if f.kind == FindingKind.ARGUMENT_UNKNOWN]
    assert (unknown.line, unknown.lines) == (71, (71, 105))
    assert "unexpected keyword argument 'use_contact_forces'" in unknown.truth
    (size,) = [n for n in result.not_judged if n.docs == "shape `(111,)`"]
    assert "refuses use_contact_forces" in size.why


def test_antmaze_v4_takes_it_and_its_size_under_it_is_right():
    _robotics()
    result = audit_of(committed("AntMaze_UMaze-v4"))
    kinds = {FindingKind.ARGUMENT_UNKNOWN, FindingKind.OBSERVATION_SIZE}
    assert not [f for f in result.findings if f.kind in kinds], result.findings
    assert not [n for n in result.not_judged if n.docs == "shape `(111,)`"]
    report = committed("AntMaze_UMaze-v4")
    measured = documentation(report.target.entry_point, report.target.id).measure
    assert measured is not None
    assert measured({"use_contact_forces": True}).observation == {
        "achieved_goal": 2,
        "desired_goal": 2,
        "observation": 111,
    }


def test_fetch_says_its_velocities_are_multiplied_by_dt():
    pytest.importorskip("gymnasium_robotics")
    report = committed("FetchPush-v4")
    result = audit_of(report)
    assert not [f for f in result.findings if f.kind == FindingKind.TRANSFORM]
    units = [f for f in result.findings if f.kind == FindingKind.UNIT and f.line in (46, 49)]
    assert len(units) == 2
    assert all(f.truth.startswith("line 26 of the prose says") for f in units)
    # the same docstring without that sentence hides the scaling: a transform finding
    docs = documentation(report.target.entry_point, report.target.id)
    assert docs.doc is not None
    hidden = docs.doc.replace("velocity values are multiplied by the step time", "velocities")
    result = audit_report(report, dataclasses.replace(docs, doc=hidden, probe=None, measure=None))
    found = [f for f in result.findings if f.kind == FindingKind.TRANSFORM]
    assert {f.truth for f in found} == {
        "multiplied by the step dt = 0.04 s (m/step)",
        "multiplied by the step dt = 0.04 s (rad/step)",
    }
    assert sorted(i for f in found for i in f.indices) == list(range(14, 25))


def test_adroit_pen_divides_its_orientations_by_the_pen_length():
    pytest.importorskip("gymnasium_robotics")
    result = audit_of(committed("AdroitHandPenSparse-v1"))
    (found,) = [f for f in result.findings if f.kind == FindingKind.TRANSFORM]
    assert found.line == 82 and found.indices == (33, 34, 35, 36, 37, 38, 42, 43, 44)
    assert found.truth.startswith("divided by 0.13 m")


def test_a_clip_only_step_applies_is_a_finding_unless_said():
    report = committed("Hopper-v5")
    rows = list(report.observation.rows)
    rows[0] = dataclasses.replace(rows[0], step_clip=(-10.0, 10.0))
    obs = dataclasses.replace(report.observation, rows=tuple(rows))
    clipped = dataclasses.replace(report, observation=obs)
    docs = documentation(report.target.entry_point, report.target.id)
    assert docs.doc is not None
    plain = dataclasses.replace(docs, probe=None, measure=None)
    result = audit_report(clipped, plain)
    (found,) = [f for f in result.findings if f.kind == FindingKind.TRANSFORM and 0 in f.indices]
    assert found.indices == (0,) and found.truth == "step() clips it to [-10, 10]"
    said = dataclasses.replace(
        plain,
        doc=docs.doc.replace(
            "## Observation Space\n", "## Observation Space\nstep() clips obs[0].\n", 1
        ),
    )
    for other in (audit_report(clipped, said), audit_report(report, plain)):
        assert not [f for f in other.findings if f.kind == FindingKind.TRANSFORM and 0 in f.indices]
