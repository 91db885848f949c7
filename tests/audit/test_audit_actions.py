"""An action table's bound columns ("Angle Min/Max", "-0.3 (m)") and servo unit cells, held
against what the action's bounds command through its ctrl mapping and the actuator's force law
(`mjinspect.audit.check.commanded`): synthetic docstrings over a committed report, and the real
Adroit and Shadow Hand docstrings."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
from conftest import use_package

from mjinspect.audit import FindingKind, audit_of
from mjinspect.audit import docstring as ds
from mjinspect.audit.check import check_claims
from mjinspect.audit.check.commanded import bound_columns
from mjinspect.introspect.laws import ActuatorLaw
from mjinspect.introspect.report import EnvReport, from_jsonable

REPORTS = Path(__file__).resolve().parents[2] / "site" / "reports"
HEADER = (
    "| Num | Action | Control Min | Control Max | Angle Min | Angle Max | Name | Joint | Unit |\n"
    "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n"
)


def committed(env_id: str) -> EnvReport:
    (path,) = REPORTS.glob(f"*/{env_id}.json")
    return from_jsonable(EnvReport, json.loads(path.read_text()))


def _servo(ctrl: int, kp: float, b1: float) -> ActuatorLaw:
    return ActuatorLaw(ctrl, "none", "fixed", "affine", (kp, 0.0, 0.0), (0.0, b1, 0.0), True)


# Adroit Relocate's laws as its XML and __init__ set them: the arm kp 500, bias −200 (not a true
# servo: at rest qpos = 2.5·ctrl), the wrist and fingers true servos (kp = −bias).
LAWS = {0: _servo(0, 500, -200), 6: _servo(6, 10, -10), 8: _servo(8, 1, -1)}


def _check(rows: str, report: EnvReport | None = None, laws=LAWS):
    report = report or committed("AdroitHandRelocateSparse-v1")
    text = "## Action Space\n\n" + HEADER + rows
    return check_claims(
        report,
        ds.read_doc(text),
        text,
        defaults=None,
        version=None,
        laws=(lambda: laws) if laws is not None else None,
    )


def _target(result) -> list:
    return [f for f in result.findings if f.kind == FindingKind.ACTION_TARGET_RANGE]


def test_bound_columns_are_learned_from_the_header():
    header = ("Num", "Control Min", "Control Max", "Angle Min", "Angle Max", "Velocity Max")
    (pair,) = bound_columns(header)
    assert (pair.low, pair.high, pair.quantity) == (3, 4, "position")
    assert bound_columns(("Num", "Action Min", "Action Max")) == []


def test_right_bounds_give_no_finding_and_are_counted():
    rows = (
        "| 0 | x | -1 | 1 | -0.25 (m) | 0.25 (m) | A_ARTx | slide | position (m) |\n"
        "| 6 | wrist | -1 | 1 | -0.524 (rad) | 0.175 (rad) | A_WRJ1 | hinge | angle (rad) |\n"
        "| 8 | ff | -1 | 1 | -0.44 (rad) | 0.44(rad) | A_FFJ3 | hinge | angle (rad) |\n"
    )
    result = _check(rows)
    assert not result.findings, result.findings
    assert not result.not_judged
    # per row: Num names, the control range, joint type, the bound pair and the unit cell
    assert result.checked >= 3 * 2


def test_a_wrong_target_range_is_found_with_the_mapping_and_law():
    rows = "| 0 | x | -1 | 1 | -0.3 (m) | 0.5 (m) | A_ARTx | slide | position (m) |\n"
    (f,) = _target(_check(rows))
    assert f.indices == (0,) and f.line == 5
    assert f.docs == "Angle Min -0.3 (m), Angle Max 0.5 (m)"
    assert "ctrl = 0.25·a" in f.truth and "500·ctrl − 200·qpos" in f.truth
    assert f.truth.endswith("limited by the joint's range to -0.25…0.25 m")


def test_a_true_servo_s_target_and_the_joint_range_reading():
    rows = "| 6 | wrist | -1 | 1 | -0.6 (rad) | 0.175 (rad) | A_WRJ1 | hinge | angle (rad) |\n"
    (f,) = _target(_check(rows))
    assert "target of the position servo A_WRJ1 on hinge WRJ1: -0.524…0.175 rad" in f.truth


def test_a_servo_documented_as_a_velocity_is_a_unit_finding():
    rows = "| 8 | ff | -1 | 1 | -0.44 (rad) | 0.44 (rad) | A_FFJ3 | hinge | velocity (rad/s) |\n"
    result = _check(rows)
    (f,) = [f for f in result.findings if f.kind == FindingKind.ACTION_UNIT]
    assert f.docs == "velocity (rad/s)" and "commands a position in rad" in f.truth
    assert not _target(result)


def test_unknown_laws_motors_and_other_mappings_are_not_judged():
    rows = "| 8 | ff | -1 | 1 | -0.9 (rad) | 0.9 (rad) | A_FFJ3 | hinge | angle (rad) |\n"
    result = _check(rows, laws=None)
    assert not _target(result) and "force laws were not read" in result.not_judged[0].why
    motor = {8: ActuatorLaw(8, "none", "fixed", "none", (1, 0, 0), (0, 0, 0), True)}
    result = _check(rows, laws=motor)
    assert not _target(result) and "not a position or velocity target" in result.not_judged[0].why
    report = committed("AdroitHandRelocateSparse-v1")
    act = report.action
    mixed = dataclasses.replace(act.rows[8], mapping="mixed")
    report = dataclasses.replace(
        report, action=dataclasses.replace(act, rows=act.rows[:8] + (mixed,) + act.rows[9:])
    )
    result = _check(rows, report=report)
    assert not _target(result) and "mapping is 'mixed'" in result.not_judged[0].why


def test_adroit_relocate_s_real_table():
    """Read from the env: Relocate's XML gives A_ARTx gainprm 500, biasprm (0, −200, 0),
    ctrlrange and joint range ±0.25 (ARTy 0…0.2, ARRx–z ±0.75); `step` maps a ∈ [−1, 1] to
    act_mean + a·act_rng over the ctrlrange; A_THJ4 takes the default ctrlrange ±1 while THJ4's
    range is ±1.047. The docstring's −0.3/0.5 (m), −0.4/0.25, ±0.3, −1/2 (rad) are Door's and
    Hammer's arm, ±1.047 the joint's range."""
    use_package("gymnasium_robotics")
    result = audit_of(committed("AdroitHandRelocateSparse-v1"))
    found = {f.indices: f for f in _target(result)}
    assert sorted(found) == [(0, 1), (3,), (4,), (5,), (25,)]
    assert found[(0, 1)].docs == "Angle Min -0.3 (m), Angle Max 0.5 (m)"
    assert "to 0…0.2 m (action[1])" in found[(0, 1)].truth
    assert "is the joint's range, which the action does not command" in found[(25,)].truth
    # ARTz (−0.3…0.5 m) and the wrist and finger rows 6–24 are right
    assert not [f for f in result.findings if f.kind == FindingKind.ACTION_UNIT]


def test_adroit_door_s_right_arm_rows_give_no_finding():
    use_package("gymnasium_robotics")
    result = audit_of(committed("AdroitHandDoorSparse-v1"))
    assert sorted(f.indices for f in _target(result)) == [(1,), (2,), (23,)]


def test_shadow_hand_s_table_agrees():
    """Shadow Hand: every actuator a true servo (kp = −bias), ctrl = centre + a·half-range of
    the ctrlrange (`MujocoHandEnv._set_action`), and the docstring's Angle Min/Max are the
    ctrlranges: no finding, every row judged."""
    use_package("gymnasium_robotics")
    try:
        result = audit_of(committed("HandManipulateBlockFull-v1"))
    except Exception as exc:  # noqa: BLE001 - Hand builds in the mujoco 3.3 venv only
        pytest.skip(f"HandManipulateBlockFull-v1 does not build here: {exc}")
    if any("raised" in n.why for n in result.not_judged):
        pytest.skip("HandManipulateBlockFull-v1 does not build here")
    assert not _target(result) and not [
        f for f in result.findings if f.kind == FindingKind.ACTION_UNIT
    ]
    assert not [n for n in result.not_judged if n.docs.startswith("Angle Min")]


MOCAP = (
    "| Num | Action | Control Min | Control Max | Name (in corresponding XML file) | Joint "
    "| Unit |\n| --- | --- | --- | --- | --- | --- | --- |\n"
    "| 0 | Displacement of the end effector in the x direction dx | -1 | 1 | robot0:mocap "
    "| {joint} | position (m) |\n"
)


@pytest.mark.parametrize("joint", ["hinge", "-"])
def test_a_joint_type_said_of_the_mocap_body_an_action_moves(joint: str) -> None:
    """Fetch's rows name the mocap body robot0:mocap, which no joint moves: the action adds
    0.05 × action m to its mocap_pos (the committed FetchPush-v4 report's delta mapping)."""
    text = "## Action Space\n\n" + MOCAP.format(joint=joint)
    result = check_claims(
        committed("FetchPush-v4"), ds.read_doc(text), text, defaults=None, version=None
    )
    found = [f for f in result.findings if f.kind == FindingKind.JOINT_TYPE]
    if joint == "-":  # no type said, nothing to judge
        assert found == []
        return
    (f,) = found
    assert f.docs == "hinge" and f.indices == (0,) and f.space == "action"
    assert f.truth == (
        "robot0:mocap is a mocap body, not a joint: action 0 moves its mocap_pos x by 0.05 × "
        "action m per step, from the xpos of robot0:gripper_link"
    )
