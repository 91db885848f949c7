"""Findings that are literally true but would mislead: an argument the Arguments table leaves out
but the Version History names, info keys a sentence documents as "the individual reward terms",
and indices without a table row that a prose part or sentence documents.

Each is tested on a copy of Hopper-v5's docstring with the claim planted or removed, and on the
real docstrings that have it (Ant-v5, Humanoid-v5, AntMaze_UMaze-v5), against the committed
site reports.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

from gymnasium.envs.registration import registry

from mjinspect.audit import FindingKind, audit_of, audit_report, documentation
from mjinspect.introspect.report import EnvReport, from_jsonable

REPORTS = Path(__file__).resolve().parents[2] / "site" / "reports"
HOPPER = "Hopper-v5"


@cache
def committed(env_id: str) -> EnvReport:
    (path,) = REPORTS.glob(f"*/{env_id}.json")
    return from_jsonable(EnvReport, json.loads(path.read_text()))


def _hopper_doc() -> str:
    return documentation(registry[HOPPER].entry_point, HOPPER).doc


def _audit_text(text: str):
    docs = documentation(registry[HOPPER].entry_point, HOPPER)
    return audit_report(committed(HOPPER), type(docs)(text, docs.owner, None, docs.defaults, "v5"))


def _kinds(result, kind):
    return [f for f in result.findings if f.kind is kind]


def _without(text: str, *needles: str) -> str:
    lines = text.splitlines()
    kept = [ln for ln in lines if not any(n in ln for n in needles)]
    assert len(kept) < len(lines), needles
    return "\n".join(kept)


def _without_rows(text: str, nums: range) -> str:
    def is_row(ln: str) -> bool:
        cells = [c.strip() for c in ln.strip().strip("|").split("|")]
        return ln.strip().startswith("|") and cells[0] in {str(n) for n in nums}

    return "\n".join(ln for ln in text.splitlines() if not is_row(ln))


# --------------------------------------------------------------------------- arguments


def test_an_argument_named_only_in_the_version_history_is_said_so():
    (f,) = _kinds(_audit_text(_hopper_doc()), FindingKind.ARGUMENT_UNDOCUMENTED)
    assert f.truth.startswith("the Arguments table does not list frame_skip (default 4; named ")
    assert "named only in the Rewards, line 63 and the Version History, line 125" in f.truth
    assert "default_camera_config (default {'trackbodyid': 2" in f.truth
    assert f.truth.endswith("named only in the Version History, line 122)")
    # its row in the table: only the other argument is left out, and it is named nowhere else
    # once its note is gone
    row = "    | `frame_skip` | **int** | `4` | Number of MuJoCo steps per step |"
    text = _hopper_doc().replace(
        "    | `forward_reward_weight`", row + "\n    | `forward_reward_weight`", 1
    )
    text = _without(text, "Added `default_camera_config` argument")
    result = _audit_text(text)
    (g,) = _kinds(result, FindingKind.ARGUMENT_UNDOCUMENTED)
    assert g.truth.startswith("the Arguments table does not list default_camera_config (default")
    assert "named only" not in g.truth and "frame_skip" not in g.truth
    assert not _kinds(result, FindingKind.ARGUMENT_DEFAULT)  # its default, 4, is right


def test_ant_v5_frame_skip_and_camera_are_said_where_they_are_named():
    (f,) = _kinds(audit_of(committed("Ant-v5")), FindingKind.ARGUMENT_UNDOCUMENTED)
    assert f.line == 164 and f.docs == "(not in the table)"
    assert f.truth == (
        "the Arguments table does not list frame_skip (default 5; named only in the Rewards, "
        "line 115 and the Version History, line 187) or default_camera_config (default "
        "{'distance': 4.0}; named only in the Version History, line 184)"
    )


# --------------------------------------------------------------------------- info


def test_reward_terms_are_documented_by_the_reward_terms_sentence():
    # Hopper-v5 names its reward terms in the Version History: only x_velocity is unnamed
    (f,) = _kinds(_audit_text(_hopper_doc()), FindingKind.INFO_UNDOCUMENTED)
    assert f.truth == "info also has x_velocity"
    # with the terms' names gone, the sentence "`info` contains the individual reward terms."
    # still documents them; x_velocity (equal to reward_forward, but no term) is still unnamed
    text = _without(_hopper_doc(), 'info["reward_', '`info["reward_survive"]`')
    (g,) = _kinds(_audit_text(text), FindingKind.INFO_UNDOCUMENTED)
    assert g.truth.startswith("info also has x_velocity, which no line names; ")
    assert g.truth.endswith(
        "; reward_forward, reward_ctrl, reward_survive are reward terms: line 71 says info holds "
        "the reward terms ('`info` contains the individual reward terms.') but no line names "
        "these keys"
    )
    # without that sentence as well, they are undocumented like x_velocity
    bare = _without(text, "`info` contains the individual reward terms")
    (h,) = _kinds(_audit_text(bare), FindingKind.INFO_UNDOCUMENTED)
    assert h.truth == "info also has x_velocity, reward_forward, reward_ctrl, reward_survive"


def test_ant_v5_reward_contact_is_a_documented_reward_term():
    (f,) = _kinds(audit_of(committed("Ant-v5")), FindingKind.INFO_UNDOCUMENTED)
    assert f.truth.startswith("info also has x_velocity, y_velocity, which no line names; ")
    assert "; reward_contact is a reward term: line 128 says info holds the reward terms" in f.truth
    # every key of HumanoidStandup-v5's info that the docstring does not name is a reward term:
    # the sentence says they are in info, not under which keys (the docs call the terms uph_cost,
    # quad_ctrl_cost, quad_impact_cost; info names them reward_linup, reward_quadctrl, …)
    (g,) = _kinds(audit_of(committed("HumanoidStandup-v5")), FindingKind.INFO_UNDOCUMENTED)
    assert g.truth.startswith(
        "reward_linup, reward_quadctrl, reward_impact are reward terms: line "
    ) and g.truth.endswith("but no line names these keys")


# --------------------------------------------------------------------------- rows in prose


def test_a_part_without_rows_documents_its_indices():
    # Hopper-v5's table rows obs[5–10] (qvel), which the part "qvel (6 elements)" also names
    no_rows = _without_rows(_hopper_doc(), range(5, 11))
    assert not _kinds(_audit_text(no_rows), FindingKind.MISSING_ROWS)
    # without the part as well, they are missing, and said to be qvel
    bare = _without(no_rows, "*qvel (")
    (f,) = _kinds(_audit_text(bare), FindingKind.MISSING_ROWS)
    assert f.indices == tuple(range(5, 11)) and f.truth == "obs[5–10] (qvel) have no row"
    # a table that rows some of a field's indices is meant to row them all: a gap is missing
    (g,) = _kinds(_audit_text(_without_rows(_hopper_doc(), range(7, 10))), FindingKind.MISSING_ROWS)
    assert g.indices == (7, 8, 9)


def test_real_partial_tables_whose_prose_documents_the_rest():
    # Ant-v5: the part "- *cfrc_ext (78 elements):*" (line 33) documents obs[27–104]
    assert not _kinds(audit_of(committed("Ant-v5")), FindingKind.MISSING_ROWS)
    # AntMaze: "The remaining 14*6 = 84 elements of the observation are contact forces" (line
    # 104) documents observation[27–104]; its count (84, of use_contact_forces=True) is not judged
    maze = audit_of(committed("AntMaze_UMaze-v5"))
    assert not _kinds(maze, FindingKind.MISSING_ROWS)
    (nj,) = [n for n in maze.not_judged if n.docs.startswith("remaining")]
    assert nj.line == 104 and nj.docs == "remaining 14*6 = 84 elements"
    assert "78 indices follow the table (observation[27–104], cfrc_ext)" in nj.why


# --------------------------------------------------------------------------- names


def test_an_unknown_name_says_what_the_index_is_and_the_name_without_its_prefix():
    from test_audit import _replace_in_row

    text = _replace_in_row(_hopper_doc(), 2, "thigh_joint", "robot:thigh_joint")
    (f,) = _kinds(_audit_text(text), FindingKind.NAME)
    assert f.docs == "robot:thigh_joint" and f.indices == (2,)
    assert f.truth == (
        "no element of the model has this name (the model's joint thigh_joint has it without "
        "the prefix); the index is qpos.angle of joint thigh_joint"
    )
    # a name of no element at all: only what the index is
    (g,) = _kinds(
        _audit_text(_replace_in_row(_hopper_doc(), 2, "thigh_joint", "thigh_jont ")),
        FindingKind.NAME,
    )
    assert (
        g.truth
        == "no element of the model has this name; the index is qpos.angle of joint thigh_joint"
    )
