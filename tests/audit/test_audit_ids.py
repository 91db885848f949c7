"""Env ids the docstring names (gym.make examples, prose bullets) against the registry: an id not
registered, and an example that makes another variant than its sentence says, are findings at
their lines; a registered id of the variant said is none; an older version the Version History
names is not judged."""

from __future__ import annotations

import json
from pathlib import Path

from mjinspect.audit import Documentation, FindingKind, audit_of, audit_report
from mjinspect.introspect.report import EnvReport, from_jsonable

REPORTS = Path(__file__).resolve().parents[2] / "site" / "reports"

SPECS = {
    "Thing-v3": {"reward_type": "sparse"},
    "ThingDense-v3": {"reward_type": "dense"},
    "Thing-v1": {"reward_type": "sparse"},
    "Other-v0": {"reward_type": "dense"},
}

DOC = """A test env.

## Rewards
The reward can be `sparse` or `dense`. For `sparse` reward the id is the default of the
environment, `Thing-v3`. However, for `dense` reward the id must be modified to `{dense}` and
initialized as follows:

```python
env = gym.make('{made}')
```

The variants are:
* `Thing-v3`
* `ThingSparce-v3`
* `Unrelated-v2`

## Version History
* v3: fixed a bug.
* v2: the first `Thing-v2`.
"""


def committed(env_id: str) -> EnvReport:
    (path,) = REPORTS.glob(f"*/{env_id}.json")
    return from_jsonable(EnvReport, json.loads(path.read_text()))


def _audit(doc: str, specs=SPECS):  # noqa: ANN001, ANN202
    docs = Documentation(doc, "test.Env", None, {}, "v3", specs=specs)
    return audit_report(committed("Hopper-v5"), docs)


def _ids(result):  # noqa: ANN001, ANN202
    return [f for f in result.findings if f.kind == FindingKind.ENV_ID]


def test_an_unknown_id_and_another_variant_are_findings_at_their_lines():
    result = _audit(DOC.format(dense="ThingDense-v3", made="Thing-v3"))
    by_line = {f.line: f for f in _ids(result)}
    assert sorted(by_line) == [9, 14]
    assert by_line[9].truth == (
        "said to make reward_type='dense', but the example makes Thing-v3, registered with "
        "reward_type='sparse'"
    )
    assert by_line[14].truth.startswith(
        "ThingSparce-v3 is not registered; the registered ids closest"
    )
    assert "Thing-v3" in by_line[14].truth
    why = {n.line: n.why for n in result.not_judged}
    assert "no registered id begins with Unrelated" in why[15]
    assert "older than v3" in why[19]


def test_the_right_variant_and_registered_ids_are_no_findings():
    doc = DOC.format(dense="ThingDense-v3", made="ThingDense-v3").replace("ThingSparce", "Thing")
    result = _audit(doc)
    assert not _ids(result)
    assert _audit(doc, specs=None).claims_checked < result.claims_checked


def test_a_version_not_registered_names_the_registered_ones_over_its_lines():
    result = _audit(DOC.format(dense="ThingDense-v2", made="ThingDense-v2"))
    (f,) = [f for f in _ids(result) if "ThingDense-v2" in f.truth]
    assert (f.line, f.lines) == (5, (5, 9))
    assert f.truth == "ThingDense-v2 is not registered; ThingDense is registered as ThingDense-v3"


def _robotics() -> None:
    from conftest import use_package

    use_package("gymnasium_robotics")


def test_antmaze_v5_names_unregistered_mazes_and_makes_the_sparse_env_for_dense():
    _robotics()
    result = audit_of(committed("AntMaze_UMaze-v5"))
    found = {f.line: f.truth for f in _ids(result)}
    assert sorted(found) == [16, 17, 22, 23, 29, 30, 137]
    assert found[16].startswith("AntMaze_BigMaze-v5 is not registered")
    assert found[137] == (
        "said to make reward_type='dense', but the example makes AntMaze_UMaze-v5, registered "
        "with reward_type='sparse'"
    )


def test_pointmaze_names_only_registered_ids_of_the_variants_said():
    _robotics()
    result = audit_of(committed("PointMaze_UMaze-v3"))
    assert not _ids(result)  # its dense example makes PointMaze_UMazeDense-v3


def test_adroit_relocate_misspells_its_sparse_id_and_door_does_not():
    _robotics()
    (f,) = _ids(audit_of(committed("AdroitHandRelocateSparse-v1")))
    assert f.line == 108 and "AdroitHandReloateSparse-v1 is not registered" in f.truth
    assert not _ids(audit_of(committed("AdroitHandDoorSparse-v1")))


def test_hand_reach_names_v2_ids_the_registry_lacks():
    _robotics()
    result = audit_of(committed("HandReach-v3"))
    found = {(f.line, f.lines): f.truth for f in _ids(result)}
    assert found == {
        (171, (171, 248)): "HandReach-v2 is not registered; HandReach is registered as "
        "HandReach-v0, HandReach-v3",
        (172, (172, 177)): "HandReachDense-v2 is not registered; HandReachDense is registered "
        "as HandReachDense-v0, HandReachDense-v3",
    }


# ---- a goal threshold said under a non-default argument, judged on the env built with it

ENDS = """A test env.

## Episode End
* `terminated` - The task can be set to be continuing with the `continuing_task` argument. In
this case the episode will never terminate. If the task is set not to be continuing the episode
will be terminated when the Euclidean distance to the goal is less or equal to {value}.
"""


def _ends(value: float, measure=None, defaults=None):  # noqa: ANN001, ANN202
    from mjinspect.audit import docstring as ds
    from mjinspect.audit.check import check_claims

    text = ENDS.format(value=value)
    report = committed("PointMaze_UMaze-v3")
    defaults = {"continuing_task": True} if defaults is None else defaults
    doc = ds.read_doc(text)
    return check_claims(report, doc, text, defaults=defaults, version="v3", measure=measure)


def _measured(kwargs):  # noqa: ANN001, ANN202
    from mjinspect.audit.arguments import Measured
    from mjinspect.introspect.report import GoalKind, GoalShape

    assert dict(kwargs) == {"continuing_task": False}
    shape = GoalShape(None, 2, GoalKind.SPARSE, threshold=0.45, inclusive=True)
    return Measured({None: 4}, 2, termination=shape)


def test_a_threshold_said_when_not_continuing_is_judged_with_the_flag_flipped():
    wrong = _ends(0.5, measure=_measured)
    (f,) = [f for f in wrong.findings if f.kind == FindingKind.GOAL_THRESHOLD]
    assert f.line == 6 and "less or equal to 0.5" in f.docs
    assert f.truth.startswith("under continuing_task=False, compute_terminated is true at goal")
    assert "≤ 0.45" in f.truth
    right = _ends(0.45, measure=_measured)
    assert not [f for f in right.findings if f.kind == FindingKind.GOAL_THRESHOLD]
    assert right.checked == wrong.checked


def test_without_a_live_env_or_a_boolean_flag_it_is_not_judged():
    alone = _ends(0.5)
    assert any(n.line == 6 and "no live env" in n.why for n in alone.not_judged)
    unknown = _ends(0.5, measure=_measured, defaults={"continuing_task": 1})
    assert any(n.line == 6 and n.why == "said of another setting" for n in unknown.not_judged)
    assert not [f for f in unknown.findings if f.kind == FindingKind.GOAL_THRESHOLD]


def test_maze_terminates_at_045_when_not_continuing_not_05():
    _robotics()
    for env_id, line in (("PointMaze_UMaze-v3", 254), ("AntMaze_UMaze-v5", 154)):
        result = audit_of(committed(env_id))
        (f,) = [
            f for f in result.findings if f.kind == FindingKind.GOAL_THRESHOLD and f.line == line
        ]
        assert f.truth == (
            "under continuing_task=False, compute_terminated is true at goal distance ≤ 0.45 "
            "(measured along the goal's axes)"
        )
