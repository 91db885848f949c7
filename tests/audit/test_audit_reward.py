"""The reward section's claims (audit/reward.py, audit/check/reward.py): a term's weight and
sign, the total's formula, frame_skip/frametime/dt, a goal reward's values, threshold and form.

Synthetic docstrings are held against committed reports; the real docstrings' findings were
checked by hand against the envs' code (Humanoid's and HumanoidStandup's XML timestep 0.003,
Reacher-v5's ``reward_control_weight: float = 1``, Maze's ``distance <= 0.45``)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from mjinspect.audit import Documentation, FindingKind, audit_of, audit_report
from mjinspect.audit.docstring import read_doc
from mjinspect.audit.reward import number, read_reward
from mjinspect.introspect.report import EnvReport, GoalForm, GoalKind, from_jsonable

REPORTS = Path(__file__).resolve().parents[2] / "site" / "reports"
REWARD_KINDS = {
    FindingKind.REWARD_FORMULA,
    FindingKind.REWARD_SIGN,
    FindingKind.REWARD_WEIGHT,
    FindingKind.REWARD_VALUE,
    FindingKind.TIMESTEP,
    FindingKind.GOAL_REWARD,
}


def committed(env_id: str) -> EnvReport:
    (path,) = REPORTS.glob(f"*/{env_id}.json")
    return from_jsonable(EnvReport, json.loads(path.read_text()))


HOPPER_REWARD = """Hopper.

    ## Rewards
    The total reward is: ***reward*** *=* *healthy_reward + forward_reward - ctrl_cost*.

    - *healthy_reward*:
    Every timestep that the Hopper is healthy,
    it gets a reward of fixed value `healthy_reward` (default is $1$).
    - *forward_reward*:
    A reward for moving forward,
    $dt$ is the time between actions, which depends on the `frame_skip` parameter (default is $4$),
    and `frametime` which is $0.002$ - so the default is $dt = 4 \\times 0.002 = 0.008$,
    $w_{forward}$ is the `forward_reward_weight` (default is $1$).
    - *ctrl_cost*:
    A negative reward to penalize the Hopper for taking actions that are too large.
    where $w_{control}$ is `ctrl_cost_weight` (default is $10^{-3}$).
"""

MAZE_REWARD = """Maze.

    ### Rewards

    The reward can be initialized as `sparse` or `dense`:
    - *sparse*: the returned reward can have two values: `0` if the ball hasn't reached its final target position, and `1` if the ball is in the final target position (the ball is considered to have reached the goal if the Euclidean distance between both is lower than 0.45 m).
    - *dense*: the returned reward is the exponential negative Euclidean distance between the achieved goal position and the desired goal.
"""


def _audit(env_id: str, text: str, version: str = "v5"):
    report = committed(env_id)
    docs = Documentation(text, "tests.Synthetic", None, dict(report.constructor), version)
    return audit_report(report, docs)


def _reward_findings(result):
    """The reward section's findings (a control frequency in the description is a timestep
    finding of another section: `mjinspect.audit.check.timing`)."""
    return [f for f in result.findings if f.kind in REWARD_KINDS and f.space == "reward"]


def test_numbers_as_the_docstrings_write_them():
    assert number("$5\\times10^{-4}$") == pytest.approx(5e-4)
    assert number("$10^{-3}$") == pytest.approx(1e-3)
    assert number("`0.1`") == 0.1
    assert number("$x$") is None


def test_a_right_reward_section_has_no_finding_and_is_counted():
    result = _audit("Hopper-v5", HOPPER_REWARD)
    assert _reward_findings(result) == []
    # formula, 3 weights, fixed value, sign, timing
    assert result.claims_checked >= 7


@pytest.mark.parametrize(
    ("old", "new", "kind", "truth"),
    [
        ("- ctrl_cost*", "*", FindingKind.REWARD_FORMULA, "it also adds reward_ctrl"),
        ("(default is $10^{-3}$)", "(default is $0.1$)", FindingKind.REWARD_WEIGHT, "is 0.001"),
        ("which is $0.002$", "which is $0.01$", FindingKind.TIMESTEP, "timestep (frametime)"),
        (
            "value `healthy_reward` (default is $1$)",
            "value `healthy_reward` (default is $1$) ",
            None,
            None,
        ),
    ],
)
def test_planted_reward_errors_are_found(old, new, kind, truth):
    assert old in HOPPER_REWARD
    result = _audit("Hopper-v5", HOPPER_REWARD.replace(old, new, 1))
    found = _reward_findings(result)
    if kind is None:
        assert found == []
        return
    (f,) = found
    assert f.kind is kind and truth in f.truth, f
    # the formula's line, the weight's, or (a timing claim over two lines) the frametime's
    assert f.line == {FindingKind.TIMESTEP: 12}.get(kind, f.line) and f.line in {4, 12, 16}


def test_a_penalty_whose_values_are_positive_is_a_sign_finding():
    text = HOPPER_REWARD.replace(
        "- *forward_reward*:\n    A reward for moving forward,",
        "- *forward_reward*:\n    A negative reward for moving forward,",
    )
    (f,) = _reward_findings(_audit("Hopper-v5", text))
    assert f.kind is FindingKind.REWARD_SIGN and "reward_forward" in f.truth and f.line == 10


def test_maze_threshold_is_read_and_compared():
    assert _reward_findings(_audit("PointMaze_UMaze-v3", MAZE_REWARD, "v3")) == []
    wrong = MAZE_REWARD.replace("lower than 0.45 m", "lower than 0.5 m").replace(
        "`0` if the ball hasn't", "`-1` if the ball hasn't"
    )
    (f,) = _reward_findings(_audit("PointMaze_UMaze-v3", wrong, "v3"))
    assert f.kind is FindingKind.GOAL_REWARD and f.line == 6
    assert "not reached: 0" in f.truth and "≤ 0.45, not 0.5" in f.truth


def test_a_dense_claim_is_judged_on_a_dense_reward_only():
    report = committed("PointMaze_UMaze-v3")
    docs = Documentation(MAZE_REWARD, "tests.Synthetic", None, {}, "v3")
    sparse = audit_report(report, docs)
    assert any("`dense` reward variant" in n.why for n in sparse.not_judged)
    # the same report, as a dense exp(−d) reward would be measured
    goal = report.reward.goal
    part = dataclasses.replace(
        goal.parts[0], kind=GoalKind.DENSE, form=GoalForm.EXP_NEGATIVE_DISTANCE, scale=1.0
    )
    dense_report = dataclasses.replace(
        report,
        target=dataclasses.replace(report.target, kwargs={"reward_type": "dense"}),
        reward=dataclasses.replace(report.reward, goal=dataclasses.replace(goal, parts=(part,))),
    )
    dense = audit_report(dense_report, docs)
    assert not any("`dense` reward variant" in n.why for n in dense.not_judged)
    assert any("`sparse` reward variant" in n.why for n in dense.not_judged)
    assert _reward_findings(dense) == []
    wrong = MAZE_REWARD.replace("exponential negative Euclidean", "negative Euclidean")
    (f,) = _reward_findings(audit_report(dense_report, dataclasses.replace(docs, doc=wrong)))
    assert f.kind is FindingKind.GOAL_REWARD and "exp(−d)" in f.truth


# --------------------------------------------------------------------------- real docstrings


def test_humanoid_s_frametime_is_not_its_timestep():
    (f,) = [f for f in audit_of(committed("Humanoid-v5")).findings if f.kind in REWARD_KINDS]
    # line 182 says frame_skip (default is 5), right; line 183 "`frametime` which is $0.001$"
    assert f.kind is FindingKind.TIMESTEP and f.line == 183
    assert f.truth == "the model's timestep (frametime) is 0.003"


def test_humanoid_standup_s_dt_is_not_0_05():
    (f,) = [f for f in audit_of(committed("HumanoidStandup-v5")).findings if f.kind in REWARD_KINDS]
    assert f.kind is FindingKind.TIMESTEP and "dt = 5 × 0.003 = 0.015" in f.truth
    assert f.line == 181  # "and `frametime`, which is $0.01$ - so … $dt = 5 \times 0.01 = 0.05$"


def test_reacher_v5_reward_weights():
    found = _reward_findings(audit_of(committed("Reacher-v5")))
    assert {(f.line, f.truth) for f in found} == {
        (65, "info['reward_dist'] is weighted by reward_dist_weight"),
        (69, "reward_control_weight is 1 in the env"),
    }


@pytest.mark.parametrize(
    "env_id",
    [
        "Ant-v5",
        "Hopper-v5",
        "HalfCheetah-v5",
        "Pusher-v5",
        "Walker2d-v5",
        "InvertedDoublePendulum-v5",
        "Ant-v4",
    ],
)
def test_right_reward_sections_have_no_reward_finding(env_id):
    result = audit_of(committed(env_id))
    assert _reward_findings(result) == []


def test_ant_v4_reads_the_formula_said_for_v4():
    result = audit_of(committed("Ant-v4"))
    assert any(n.line == 105 and "line 131" in n.why for n in result.not_judged)
    v5 = audit_of(committed("Ant-v5"))
    assert any(n.line == 131 and "use_contact_forces=False on v4" in n.why for n in v5.not_judged)


def test_a_later_version_s_reward_is_not_judged_on_v4():
    result = audit_of(committed("Humanoid-v4"))
    (formula,) = [n for n in result.not_judged if n.line == 172]
    assert "Restored `contact_cost`" in formula.why


def test_maze_s_sparse_threshold_is_0_45():
    pytest.importorskip("gymnasium_robotics")
    for env_id, line in (("PointMaze_UMaze-v3", 223), ("AntMaze_UMaze-v5", 125)):
        # AntMaze's dense form (line 126) is judged on its dense id: test_audit_dense.py
        (f,) = [f for f in _reward_findings(audit_of(committed(env_id))) if f.line != 126]
        assert f.kind is FindingKind.GOAL_REWARD and f.line == line
        assert f.truth == "the goal is reached at ‖achieved − desired‖ ≤ 0.45, not 0.5"


def test_adroit_sparse_values():
    pytest.importorskip("gymnasium_robotics")
    result = audit_of(committed("AdroitHandDoorSparse-v1"))
    # the sparse values agree; the dense bullets are judged on AdroitHandDoor-v1 (their findings:
    # test_audit_dense.py), those its probes do not isolate stay not judged
    assert [f for f in _reward_findings(result) if f.line not in (100, 104)] == []
    assert any(n.line == 108 and "success is not measured" in n.why for n in result.not_judged)
    assert any(n.line == 105 and "`dense` reward variant" in n.why for n in result.not_judged)


def test_the_readers_claims_of_every_gymnasium_reward_section():
    from gymnasium.envs.mujoco.ant_v5 import AntEnv

    c = read_reward(read_doc(AntEnv.__doc__))
    assert [f.line for f in c.formulas] == [105, 131]
    assert c.formulas[1].condition == {"use_contact_forces": "False"}
    assert {t.name: t.weight.kwarg for t in c.terms if t.weight} == {
        "healthy_reward": "healthy_reward",
        "forward_reward": "forward_reward_weight",
        "ctrl_cost": "ctrl_cost_weight",
        "contact_cost": "contact_cost_weight",
    }
