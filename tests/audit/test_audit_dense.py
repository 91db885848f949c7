"""Reward claims said of the dense variant, judged on the dense env (introspect/probes/variant.py,
audit/check/dense.py): a distance term's sign and scale, a velocity penalty's norm or squares,
a goal reward's dense form.

The real findings were checked by hand against the envs' code: adroit_door.step adds
``0.1 * norm(palm_pos - handle_pos)`` and ``-1e-5 * sum(qvel**2)``; adroit_hammer.step adds
``0.1 * norm(palm_pos - hamm_pos)`` and ``-1e-2 * norm(qvel)``; adroit_pen.step has
``-goal_distance`` (weight 1); maze_v4.MazeEnv.compute_reward returns ``exp(-distance)``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mjinspect.audit import Documentation, FindingKind, audit_of, audit_report
from mjinspect.introspect.probes.variant import make_variants, variant_target
from mjinspect.introspect.report import EnvReport, from_jsonable

REPORTS = Path(__file__).resolve().parents[2] / "site" / "reports"
DENSE_KINDS = {
    FindingKind.REWARD_SIGN,
    FindingKind.REWARD_WEIGHT,
    FindingKind.REWARD_FORM,
    FindingKind.GOAL_REWARD,
}


def committed(env_id: str) -> EnvReport:
    (path,) = REPORTS.glob(f"*/{env_id}.json")
    return from_jsonable(EnvReport, json.loads(path.read_text()))


@pytest.fixture(autouse=True)
def _registered():
    # imported in the test, not at collection: an import while collecting would register its ids
    # before the session records what each package registers (tests/conftest.py), and into the
    # registry other modules' parametrisations read
    from conftest import use_package

    use_package("gymnasium_robotics")


DOOR = """Door.

    ## Rewards

    In the `dense` reward setting, the environment returns a `dense` reward function that consists of the following parts:
    - `get_to_handle`: increasing negative reward the further away the palm of the hand is from the door handle. This is computed as the 3 dimensional Euclidean distance between both body frames.
        This penalty is scaled by a factor of `0.1` in the final reward.
    - `velocity_penalty`: Minor velocity penalty.
        It equals the norm of all the joint velocities. This penalty is scaled by a factor of `0.00001` in the final reward.
"""


def _audit(env_id: str, text: str) -> list:
    report = committed(env_id)
    docs = Documentation(
        text,
        "tests.Synthetic",
        None,
        dict(report.constructor),
        "v1",
        variants=make_variants(env_id),
    )
    result = audit_report(report, docs)
    return [f for f in result.findings if f.kind in DENSE_KINDS], result


def test_the_dense_variant_is_found_from_the_registry_kwargs():
    assert variant_target("AdroitHandDoorSparse-v1", "dense") == ("AdroitHandDoor-v1", {})
    assert variant_target("AntMaze_UMaze-v5", "dense") == ("AntMaze_UMazeDense-v5", {})


def test_a_distance_term_s_sign_and_a_norm_said_of_squares_are_found():
    found, _ = _audit("AdroitHandDoorSparse-v1", DOOR)
    by_kind = {f.kind: f for f in found}
    assert set(by_kind) == {FindingKind.REWARD_SIGN, FindingKind.REWARD_FORM}
    sign = by_kind[FindingKind.REWARD_SIGN]
    assert sign.line == 6 and "0.1 × ‖site S_grasp − site S_handle‖" in sign.truth
    form = by_kind[FindingKind.REWARD_FORM]
    assert form.line == 9 and "-1e-05 × Σ qvel²" in form.truth


def test_right_dense_claims_have_no_finding_and_are_counted():
    right = DOOR.replace("increasing negative reward", "a reward that grows").replace(
        "the norm of all the joint velocities", "the sum of squares of all the joint velocities"
    )
    found, result = _audit("AdroitHandDoorSparse-v1", right)
    assert found == []
    assert not any(
        "velocity_penalty" in n.docs or "get_to_handle" in n.docs for n in result.not_judged
    )


def test_a_wrong_scale_is_found():
    wrong = DOOR.replace("`0.1`", "`0.5`")
    found, _ = _audit("AdroitHandDoorSparse-v1", wrong)
    (f,) = [f for f in found if f.kind is FindingKind.REWARD_WEIGHT]
    assert f.line == 7 and "weight is 0.1, not 0.5" in f.truth


def _real(env_id: str):
    result = audit_of(committed(env_id))
    return {(f.kind, f.line) for f in result.findings if f.kind in DENSE_KINDS}, result


def test_adroit_door_real_docstring():
    found, _ = _real("AdroitHandDoorSparse-v1")
    assert found == {(FindingKind.REWARD_SIGN, 100), (FindingKind.REWARD_FORM, 104)}


def test_adroit_hammer_real_docstring_norm_is_right():
    found, result = _real("AdroitHandHammerSparse-v1")
    assert found == {(FindingKind.REWARD_SIGN, 104)}  # the velocity's norm × 0.01 is right
    assert not any(n.line == 110 for n in result.not_judged)


def test_adroit_pen_real_docstring_scale():
    found, _ = _real("AdroitHandPenSparse-v1")
    assert found == {(FindingKind.REWARD_WEIGHT, 101)}


def test_adroit_relocate_ambiguous_distance_is_not_judged():
    found, result = _real("AdroitHandRelocateSparse-v1")
    assert found == set()
    (n,) = [n for n in result.not_judged if n.line == 101]
    assert "named by another distance bullet" in n.why


def test_maze_dense_forms_on_the_dense_ids():
    found, _ = _real("AntMaze_UMaze-v5")
    assert (FindingKind.GOAL_REWARD, 126) in found
    found, result = _real("PointMaze_UMaze-v3")
    assert (FindingKind.GOAL_REWARD, 224) not in found  # "exponential negative" is right
    assert not any(n.line == 224 for n in result.not_judged)
