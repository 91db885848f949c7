"""Numbers stated in prose (episode step limits, "never terminates", goal thresholds, reset
distributions, argument defaults) are read with their line and held against the report, the
constructor and the env's measured resets; conditional sentences are not judged."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from mjinspect.audit import FindingKind, audit_of
from mjinspect.audit import docstring as ds
from mjinspect.audit.check import check_claims
from mjinspect.audit.prose import read_prose, sentences
from mjinspect.introspect.probes.resets import ResetSample
from mjinspect.introspect.report import EnvReport, from_jsonable

REPORTS = Path(__file__).resolve().parents[2] / "site" / "reports"
NEW = {
    FindingKind.EPISODE_STEPS,
    FindingKind.TERMINATION,
    FindingKind.GOAL_THRESHOLD,
    FindingKind.RESET_RANGE,
}


def committed(path: str) -> EnvReport:
    return from_jsonable(EnvReport, json.loads((REPORTS / path).read_text(encoding="utf-8")))


def run(report: EnvReport, text: str, defaults=None, resets=None):  # noqa: ANN001, ANN201
    doc = ds.read_doc(text)
    return check_claims(report, doc, text, defaults=defaults, version="v5", resets=resets)


def new_findings(checked):  # noqa: ANN001, ANN201
    return [f for f in checked.findings if f.kind in NEW or f.kind == FindingKind.ARGUMENT_DEFAULT]


STEPS_DOC = """A test env.

## Episode End
### Termination
The Hopper never terminates.

### Truncation
The default duration of an episode is {steps} timesteps.
"""


def test_a_wrong_step_limit_and_never_terminates_are_findings_at_their_lines():
    hopper = committed("gymnasium/Hopper-v5.json")  # 1000 steps; its episodes terminate
    found = new_findings(run(hopper, STEPS_DOC.format(steps=999)))
    kinds = {(f.kind, f.line) for f in found}
    assert kinds == {(FindingKind.TERMINATION, 5), (FindingKind.EPISODE_STEPS, 8)}
    steps = next(f for f in found if f.kind == FindingKind.EPISODE_STEPS)
    assert "truncated at 1000 steps" in steps.truth


def test_a_right_step_limit_and_a_true_never_are_no_findings():
    cheetah = committed("gymnasium/HalfCheetah-v5.json")
    checked = run(cheetah, STEPS_DOC.format(steps=1000))
    assert not new_findings(checked)
    assert checked.checked == 2


def test_a_default_stated_in_a_later_sentence_is_read_for_the_argument_named_before():
    text = (
        "## Arguments\nThe `max_episode_steps` argument can be set at initialization.\n"
        "The default value is 50. For example, to use 400 steps:\n"
    )
    (claim,) = read_prose(ds.read_doc(text))
    assert (claim.kind, claim.value, claim.line) == ("steps", 50, 3)


def test_a_conditional_sentence_is_not_judged():
    maze = committed("maze/PointMaze_UMaze-v3.json")  # goal threshold 0.45
    text = (
        "### Episode End\nIf the task is set not to be continuing the episode will be "
        "terminated when the Euclidean distance to the goal is less or equal to 0.5.\n"
    )
    checked = run(maze, text)
    assert not new_findings(checked)
    assert [n.why for n in checked.not_judged] == ["said of another setting"]


@pytest.mark.parametrize(("value", "wrong"), [("0.5", True), ("0.45", False)])
def test_a_termination_threshold_tied_to_the_goal_is_the_measured_one(value, wrong):  # noqa: ANN001
    maze = committed("maze/PointMaze_UMaze-v3.json")
    text = (
        "### Episode End\nThe episode is terminated when the Euclidean distance to the goal "
        f"is less or equal to {value}.\n"
    )
    found = new_findings(run(maze, text))
    assert [f.kind for f in found] == ([FindingKind.GOAL_THRESHOLD] if wrong else [])
    if wrong:
        assert "≤ 0.45" in found[0].truth


def test_a_prose_default_is_held_against_the_constructor_unless_a_table_documents_it():
    hopper = committed("gymnasium/Hopper-v5.json")
    text = (
        "## Episode End\nThe height is not in the interval given by the `healthy_z_range` "
        "argument (default is $[0.5, +\\infty]$).\n"
    )
    defaults = {"healthy_z_range": (0.7, float("inf"))}
    (f,) = new_findings(run(hopper, text, defaults))
    assert (f.kind, f.line) == (FindingKind.ARGUMENT_DEFAULT, 2)
    right = text.replace("0.5", "0.7")
    assert not new_findings(run(hopper, right, defaults))
    tabled = text + (
        "\n## Arguments\n\n| Parameter | Type | Default | Description |\n|---|---|---|---|\n"
        '| `healthy_z_range` | **tuple** | `(0.7, float("inf"))` | z |\n'
    )
    assert not new_findings(run(hopper, tabled, defaults))  # check_arguments' claim, not ours


RESET_DOC = """A test env.

## Starting State
The initial position state is $[0, 1.25] + \\mathcal{{U}}_{{[-{s} \\times I_{{{n}}}, {s}]}}$.
The initial velocity state is $\\mathcal{{N}}(0_{{{n}}}, {s}^2 \\times I_{{{n}}})$.
"""


def sample(half: float, sigma: float, n: int = 100, size: int = 2) -> ResetSample:
    return ResetSample(
        n,
        "Env.init_qpos/init_qvel",
        {"qpos": (-half,) * size, "qvel": (-3 * sigma,) * size},
        {"qpos": (half,) * size, "qvel": (3 * sigma,) * size},
        {"qpos": (half / 3**0.5,) * size, "qvel": (sigma,) * size},
    )


def test_reset_claims_against_measured_resets():
    report = committed("gymnasium/Hopper-v5.json")
    report = dataclasses.replace(report, target=dataclasses.replace(report.target, kwargs={}))
    good = RESET_DOC.format(s="reset\\_noise\\_scale", n=2)
    measured = sample(0.0995, 0.1)
    checked = run(report, good, {"reset_noise_scale": 0.1}, lambda: measured)
    assert not new_findings(checked)
    # the claimed half-width is exceeded by the resets: wrong
    half = sample(0.0995, 0.05)
    (f,) = new_findings(run(report, good, {"reset_noise_scale": 0.05}, lambda: half))
    assert (f.kind, f.line) == (FindingKind.RESET_RANGE, 4)
    assert "outside the claimed ±0.05" in f.truth
    # much narrower than claimed over 100 resets: wrong; over 5 it is not improbable
    wide = RESET_DOC.format(s="0.2", n=2)
    (f,) = new_findings(run(report, wide, None, lambda: sample(0.0995, 0.2)))
    assert f.line == 4 and "much narrower" in f.truth
    assert not new_findings(run(report, wide, None, lambda: sample(0.0995, 0.2, n=5)))
    # a normal claim whose spread is not the measured one
    (f,) = new_findings(run(report, wide, None, lambda: sample(0.2, 0.1)))
    assert f.line == 5 and "standard deviation 0.2" in f.truth
    # a wrong element count; no probe: not judged
    sized = new_findings(run(report, RESET_DOC.format(s="0.1", n=3), None, lambda: measured))
    assert [f.truth for f in sized] == ["qpos has 2 elements", "qvel has 2 elements"]
    assert {n.line for n in run(report, good, {"reset_noise_scale": 0.1}).not_judged} == {4, 5}


def test_adroit_says_50_steps_where_its_episodes_run_200():
    audit = audit_of(committed("adroit/AdroitHandDoorSparse-v1.json"))
    steps = [f for f in audit.findings if f.kind == FindingKind.EPISODE_STEPS]
    assert [(f.line, f.docs) for f in steps] == [(133, "The default value is 50.")]
    assert "truncated at 200 steps" in steps[0].truth  # line 128's "200 timesteps" holds
    assert not [f for f in audit.findings if f.kind == FindingKind.TERMINATION]


def test_hopper_v5_prose_holds_under_its_live_resets():
    audit = audit_of(committed("gymnasium/Hopper-v5.json"))
    assert not [f for f in audit.findings if f.kind in NEW]
    judged = {n.line for n in audit.not_judged}
    assert not {75, 76, 93} & judged  # the reset claims and the step limit were judged


def test_v4_reset_claims_a_later_version_explains_are_not_judged():
    audit = audit_of(committed("gymnasium/InvertedPendulum-v4.json"))
    why = {n.line: n.why for n in audit.not_judged}
    assert "Added `reset_noise_scale`" in why[46] and "Added `reset_noise_scale`" in why[47]


def test_sentences_keep_their_lines_and_headings_are_told_apart():
    doc = ds.read_doc(
        "Env.\n\n    ## Starting State\n\n    The target is here. It is\n"
        "    initialized at zero.\n"
    )
    found = [(s.text, s.line_at(0), s.section) for s in sentences(doc)]
    assert found == [
        ("The target is here.", 5, "Starting State"),
        ("It is initialized at zero.", 5, "Starting State"),
    ]
    assert [s.line_at(len("It is ")) for s in sentences(doc)][1] == 6
    assert ds.is_heading("## Starting State") and ds.is_heading("   ### Rewards ##")
    assert not ds.is_heading("#hashtag") and not ds.is_heading("The ## sign")
