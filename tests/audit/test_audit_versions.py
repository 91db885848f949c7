"""An older version audited against a newer version's docstring is judged for *that* version:
the docstring's Version History (`mjinspect.audit.history`) read per kind of note, built
docstrings that exercise each kind against committed v4 reports, and the issue's v4 examples
(Hopper-v4, Ant-v4, Reacher-v4) on their committed reports and one live audit.
"""

from __future__ import annotations

import json
import textwrap
from functools import cache
from pathlib import Path

import pytest
from gymnasium.envs.registration import registry

from mjinspect.audit import Documentation, FindingKind, audit, audit_of, audit_report, documentation
from mjinspect.audit import docstring as ds
from mjinspect.audit.history import read_history
from mjinspect.introspect.report import EnvReport, from_jsonable

REPORTS = Path(__file__).resolve().parents[2] / "site" / "reports"

HISTORY = """
    ## Version History
    * v5:
        - Minimum `mujoco` version is now 2.3.3.
        - Added `env.observation_structure`, a dictionary for specifying the observation space compose.
        - Restored the `xml_file` argument (was removed in `v4`).
        - Added `reward_dist_weight`, `reward_control_weight` arguments to configure the reward
          function (defaults are effectively the same as in `v4`).
        - Added `info["reward_survive"]` to the info.
        - Renamed `info["reward_run"]` to `info["reward_forward"]` to be consistent.
        - Removed `"z - position_fingertip"` from the observation space since it is always 0.
        - Fixed bug: `healthy_reward` was given on every step.
    * v4: All MuJoCo environments now use the MuJoCo bindings in mujoco >= 2.1.3.
    * v0: Initial versions release.
"""


@cache
def committed(env_id: str) -> EnvReport:
    (path,) = REPORTS.glob(f"*/{env_id}.json")
    return from_jsonable(EnvReport, json.loads(path.read_text()))


def test_the_history_is_read_per_version_and_kind():
    history = read_history(ds.read_doc(textwrap.dedent(HISTORY)))
    assert history.documents == 5
    by_kind = {(n.version, n.kind) for n in history.notes}
    for kind in ("added", "restored", "renamed", "removed", "fixed", "other"):
        assert (5, kind) in by_kind, kind
    (restored,) = [n for n in history.notes if n.kind == "restored"]
    assert restored.names == ("xml_file", "v4") and restored.line == 6
    weights = next(n for n in history.notes if "reward_dist_weight" in n.names)
    assert weights.names[:2] == ("reward_dist_weight", "reward_control_weight")
    assert "function (defaults" in weights.text  # its continuation line belongs to it
    renamed = next(n for n in history.notes if n.kind == "renamed")
    assert renamed.info_keys == ("reward_run", "reward_forward")
    # what changes the observation: "from the observation space", not observation_structure
    assert [n.kind for n in history.notes if n.observation] == ["removed"]
    (v4,) = [n for n in history.notes if n.version == 4]
    assert v4.kind == "other" and "mujoco >= 2.1.3" in v4.text
    assert [n.version for n in history.after("v4")] == [5] * 8
    assert history.after("v5") == [] and history.after(None) == [] and history.after("x") == []


def _doc(env_id: str, body: str, version: str) -> Documentation:
    docs = documentation(registry[env_id].entry_point, env_id)
    return Documentation(textwrap.dedent(body), docs.owner, None, docs.defaults, version)


ARGUMENTS = """
    Hopper.

    ## Arguments
    | Parameter         | Type  | Default  | Description |
    |-------------------|-------|----------|-------------|
    | `xml_file`        | str   | `"hopper.xml"` | the model |
    | `made_up_weight`  | float | `1`      | nothing |
    | `healthy_reward`  | float | `1`      | survive |
"""


@pytest.mark.parametrize("with_history", [True, False])
def test_an_argument_the_history_restored_is_not_judged_for_v4(with_history):
    body = ARGUMENTS + (HISTORY if with_history else "")
    result = audit_report(committed("Hopper-v4"), _doc("Hopper-v4", body, "v4"))
    unknown = {f.docs for f in result.findings if f.kind is FindingKind.ARGUMENT_UNKNOWN}
    # no note names made_up_weight: Hopper-v4 really takes no such argument
    assert "`made_up_weight`" in unknown
    assert ("`xml_file`" in unknown) is not with_history
    cited = [j for j in result.not_judged if j.docs == "xml_file"]
    assert bool(cited) is with_history
    if with_history:
        assert "line 15, v5" in cited[0].why and "Restored the `xml_file`" in cited[0].why
    # the Fixed note names healthy_reward, but fixing is not adding: it is judged (and right)
    assert not any("healthy_reward" in f.docs for f in result.findings)


def test_the_same_docstring_for_its_own_version_is_judged():
    """Version v5 of the docstring: no later note, so xml_file is judged against the
    constructor passed in (Hopper-v4's, which has none) — the history decides, nothing else."""
    result = audit_report(committed("Hopper-v4"), _doc("Hopper-v4", ARGUMENTS + HISTORY, "v5"))
    unknown = {f.docs for f in result.findings if f.kind is FindingKind.ARGUMENT_UNKNOWN}
    assert unknown == {"`xml_file`", "`made_up_weight`"}


OBSERVATION = """
    Reacher.

    ## Observation Space
    The observation space is a `Box(-Inf, Inf, (10,), float64)` where the elements are:

    - *xpos (2 elements):* the fingertip minus the target.
"""


@pytest.mark.parametrize(
    ("note", "judged"),
    [
        ('- Removed `"z - position_fingertip"` from the observation space.', False),
        ("- Excluded the `cfrc_ext` of `worldbody` from the observation space.", False),
        ("- Added the `include_cfrc_ext_in_observation` argument.", False),
        ("- Added `env.observation_structure`, for specifying the observation space.", True),
        ("- Added `default_camera_config` argument.", True),
    ],
)
def test_sizes_a_later_version_changed_are_not_judged(note, judged):
    body = OBSERVATION + f"\n    ## Version History\n    * v5:\n        {note}\n"
    result = audit_report(committed("Reacher-v4"), _doc("Reacher-v4", body, "v4"))
    sizes = [f for f in result.findings if f.kind is FindingKind.OBSERVATION_SIZE]
    parts = [f for f in result.findings if f.kind is FindingKind.PART_SIZE]
    assert committed("Reacher-v4").observation.size == 11
    assert bool(sizes) is judged and bool(parts) is judged
    if judged:
        assert sizes[0].truth == "the observation has 11 entries"
        assert parts[0].truth.startswith("3 indices are xpos")
    else:
        why = {j.docs: j.why for j in result.not_judged}
        assert "Box(-Inf, Inf, (10,), float64)" in why
        assert note[2:] in why["Box(-Inf, Inf, (10,), float64)"]


INFO = """
    Hopper.

    ## Rewards
    The `info` holds `"reward_survive"`, `"reward_forward"` and `"made_up_key"`: `info["x_position"]`.
"""


def test_info_keys_a_later_version_added_or_renamed_are_not_judged():
    result = audit_report(committed("Hopper-v4"), _doc("Hopper-v4", INFO + HISTORY, "v4"))
    missing = {f.truth.split("'")[1] for f in result.findings if f.kind is FindingKind.INFO_MISSING}
    assert missing == {"made_up_key"}  # x_position is Hopper-v4's; made_up_key no note names
    unjudged = {j.docs for j in result.not_judged}
    assert {"reward_survive", "reward_forward"} <= unjudged
    again = audit_report(committed("Hopper-v4"), _doc("Hopper-v4", INFO + HISTORY, "v5"))
    missing = {f.truth.split("'")[1] for f in again.findings if f.kind is FindingKind.INFO_MISSING}
    assert missing == {"made_up_key", "reward_survive", "reward_forward"}


# --------------------------------------------------------------------------- the v4 facts


def _why(result, docs):
    return [j.why for j in result.not_judged if j.docs == docs]


def test_hopper_v4_xml_file_is_not_unknown_and_its_real_findings_stay():
    result = audit_of(committed("Hopper-v4"))
    kinds = {(f.kind, f.docs) for f in result.findings}
    assert (FindingKind.ARGUMENT_UNKNOWN, "`xml_file`") not in kinds
    (why,) = _why(result, "xml_file")
    assert "Restored the `xml_file` argument (was removed in `v4`)" in why
    # kept: the docstring promises info["y_position"]; Hopper-v4's info has none, and no note
    # of the history says it was added later
    (y,) = [f for f in result.findings if f.kind is FindingKind.INFO_MISSING]
    assert "'y_position'" in y.truth and "x_position, x_velocity" in y.truth
    (clip,) = [f for f in result.findings if f.kind is FindingKind.TRANSFORM]
    assert clip.indices == tuple(range(5, 11)) and clip.truth == "clipped to [-10, 10]"


def test_ant_v4_sizes_and_v5_arguments_are_not_judged():
    result = audit_of(committed("Ant-v4"))
    kinds = {f.kind for f in result.findings}
    assert FindingKind.OBSERVATION_SIZE not in kinds and FindingKind.PART_SIZE not in kinds
    assert FindingKind.ARGUMENT_UNKNOWN not in kinds
    (size,) = _why(result, "Box(-Inf, Inf, (105,), float64)")
    assert "v5" in size and "observation" in size
    for name in ("main_body", "forward_reward_weight", "include_cfrc_ext_in_observation"):
        (why,) = _why(result, name)
        assert f"Added the `{name}` argument" in why, name
    # a size the later version did not change is still judged, and holds for v4
    assert not _why(result, "- *qpos (13 elements by default):*")
    assert not _why(result, "- *qvel (14 elements):*")
    # kept: the v5 table's names and units hold for v4's first 27 indices as well
    assert {FindingKind.NAME, FindingKind.UNIT, FindingKind.ACTION_UNIT} <= kinds


def test_reacher_v4_obs_10_and_healthy_reward():
    result = audit_of(committed("Reacher-v4"))
    assert not [f for f in result.findings if f.kind is FindingKind.MISSING_ROWS]
    (missing,) = _why(result, "the table describes 10 of 11 indices")
    assert "position_fingertip" in missing and "from the observation space" in missing
    idp = audit_of(committed("InvertedDoublePendulum-v4"))
    assert not [f for f in idp.findings if "healthy_reward" in f.docs]
    (why,) = _why(idp, "healthy_reward")
    assert "Added `healthy_reward` argument" in why


V4 = sorted(p.name[: -len(".json")] for p in REPORTS.glob("gymnasium/*-v4.json"))


@pytest.mark.parametrize(
    "env_id", [e for e in V4 if (REPORTS / "gymnasium" / f"{e}.json").exists()]
)
def test_no_v4_finding_contradicts_the_history(env_id):
    result = audit_of(committed(env_id))
    docs = documentation(registry[env_id].entry_point, env_id)
    later = read_history(ds.read_doc(docs.doc)).after("v4")
    assert later, env_id  # every Gymnasium v4 is audited against v5's docstring
    introduced = {n for note in later if note.kind in ("added", "restored") for n in note.names}
    for f in result.findings:
        if f.kind is FindingKind.ARGUMENT_UNKNOWN:
            assert f.docs.strip("`") not in introduced, (env_id, f)
    if any(n.observation for n in later):
        sized = {FindingKind.OBSERVATION_SIZE, FindingKind.PART_SIZE, FindingKind.MISSING_ROWS}
        assert not [f for f in result.findings if f.kind in sized], env_id


def test_live_hopper_v4():
    result = audit("Hopper-v4")
    assert not [f for f in result.findings if f.kind is FindingKind.ARGUMENT_UNKNOWN]
    assert _why(result, "xml_file")


ROBOTICS = """
    ## Version History
    - v5: Is now based on `Gymnasium/MuJoCoAnt-v5/`, and inherits all features from it such as the `xml_file` argument.
    - v4: Refactor compute_terminated (i.e. a pure function). Maze bug fix: Ant can no longer reset in MazeEnv. info['success'] key added.
    - v2 & v1: legacy versions.
    * v0: Add `rainy_probability` to the map.
"""


def test_gymnasium_robotics_history_wording():
    """Versions with their notes on one line (one note per sentence), a kind said after its
    object, a bullet naming two versions, a present-tense verb."""
    notes = read_history(ds.read_doc(textwrap.dedent(ROBOTICS))).notes
    assert [(n.version, n.kind) for n in notes] == [
        (5, "added"),
        (4, "other"),
        (4, "fixed"),
        (4, "added"),
        (2, "other"),
        (0, "added"),
    ]
    assert notes[0].names == ("xml_file",) and notes[3].info_keys == ("success",)
    assert notes[1].text == "Refactor compute_terminated (i.e. a pure function)"
