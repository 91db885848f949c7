"""Table cells and prose the audit reads since issue 30's e4 branch: a goal table's values and
joint types (Franka Kitchen), the quaternion component order and the axis a row names, the
elements a row's name list names against the operands of its difference, the component order
of a "The remaining … elements" sentence, and control frequencies, timesteps and repeats in
prose.

Each is tested on a synthetic change of a real docstring (planted, and set right) and on the
real docstrings that have it, against the committed site reports; no env is made (the
documentation is read without live probes).
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

from mjinspect.audit import Documentation, FindingKind, audit_report, documentation
from mjinspect.introspect.report import EnvReport, from_jsonable

REPORTS = Path(__file__).resolve().parents[2] / "site" / "reports"
KITCHEN = "gymnasium_robotics.envs.franka_kitchen:KitchenEnv"


@cache
def committed(env_id: str) -> EnvReport:
    (path,) = REPORTS.glob(f"*/{env_id}.json")
    return from_jsonable(EnvReport, json.loads(path.read_text()))


def _audit(env_id: str, text: str | None = None, entry: str | None = None):
    report = committed(env_id)
    docs = documentation(entry or report.target.entry_point)  # no env id: no live probes
    version = env_id.rsplit("-", 1)[1]
    return audit_report(
        report, Documentation(text or docs.doc, docs.owner, None, docs.defaults, version)
    )


def _doc(env_id: str) -> str:
    return documentation(committed(env_id).target.entry_point).doc


def _of(result, kind, line=None):
    return [
        f
        for f in result.findings
        if f.kind is kind and (line is None or line == f.line or line in f.lines)
    ]


# --------------------------------------------------------------------------- goal table


def test_kitchen_goal_table_values_and_joint_types():
    r = _audit("FrankaKitchen-v1", entry=KITCHEN)
    (goal,) = _of(r, FindingKind.GOAL_VALUE)
    assert goal.line == 35 and "0.37" in goal.docs
    assert goal.truth.startswith("desired_goal['microwave'] is [-0.75]")
    assert goal.key == "desired_goal/microwave"
    # bottom/top burner (a hinge knob and a slide burner), light switch (hinge switch, slide
    # light): their goals read joints of two types; the others' type is right
    typed = {f.line: f for f in _of(r, FindingKind.JOINT_TYPE) if f.line in range(30, 37)}
    assert sorted(typed) == [30, 31, 32]
    assert "knob_Joint_2, a hinge joint" in typed[30].truth
    assert "bottom_left_burner, a slide joint" in typed[30].truth
    assert "light_switch, a hinge joint" in typed[32].truth
    goals = next(t for t in r.tables if t.line == 28)
    assert goals.kind == "goals" and goals.parsed == 7


def test_a_right_goal_value_and_type_are_not_found_a_wrong_one_is():
    text = documentation(KITCHEN).doc
    right = text.replace(
        "| hinge      | 0.37                                     |",
        "| hinge      | -0.75                                    |",
    )
    assert right != text
    assert not _of(_audit("FrankaKitchen-v1", right, KITCHEN), FindingKind.GOAL_VALUE)
    wrong = text.replace("[0.0, 1.45]", "[0.0, 1.5]").replace(
        '"hinge cabinet"  | Open the left hinge cabinet                                    | hinge',
        '"hinge cabinet"  | Open the left hinge cabinet                                    | slide',
    )
    assert wrong.count("1.5]") == 1 and "| slide      | [0.0" in wrong
    r = _audit("FrankaKitchen-v1", wrong, KITCHEN)
    assert {f.line for f in _of(r, FindingKind.GOAL_VALUE)} == {34, 35}
    assert 34 in {f.line for f in _of(r, FindingKind.JOINT_TYPE)}


# --------------------------------------------------------------------------- quaternions


def test_quaternion_rows_in_another_order_are_found():
    r = _audit("AntMaze_UMaze-v5")
    (f,) = _of(r, FindingKind.COMPONENT_ORDER, 77)
    assert f.lines == (77, 78, 79, 80) and f.indices == (1, 2, 3, 4)
    assert "obs[1] is qw" in f.truth
    k = _audit("FrankaKitchen-v1", entry=KITCHEN)
    (f,) = _of(k, FindingKind.COMPONENT_ORDER, 103)
    assert f.indices == (35, 36, 37, 38) and f.key == "observation"


def test_quaternion_rows_in_mujoco_order_are_not_found_and_a_swap_is():
    text = _doc("Ant-v5")
    assert not _of(_audit("Ant-v5"), FindingKind.COMPONENT_ORDER, 47)
    swapped = text.replace("| w-orientation of the torso", "| W").replace(
        "| x-orientation of the torso", "| w-orientation of the torso"
    )
    swapped = swapped.replace("| W", "| x-orientation of the torso")
    (f,) = _of(_audit("Ant-v5", swapped), FindingKind.COMPONENT_ORDER, 47)
    assert f.docs.startswith("obs[1–4]: x, w, y, z")


def test_antmaze_remaining_sentence_says_force_first():
    r = _audit("AntMaze_UMaze-v5")
    (f,) = _of(r, FindingKind.COMPONENT_ORDER, 104)
    assert "torque_x, torque_y, torque_z, force_x" in f.truth
    text = _doc("AntMaze_UMaze-v5").replace(
        "force x, y, z and torque x, y, z) applied", "torque x, y, z and force x, y, z) applied"
    )
    assert not _of(_audit("AntMaze_UMaze-v5", text), FindingKind.COMPONENT_ORDER, 104)


# --------------------------------------------------------------------------- axes, operands


def test_pen_rotational_distance_rows_name_the_x_axis_for_y_and_z():
    r = _audit("AdroitHandPenSparse-v1")
    (f,) = _of(r, FindingKind.COMPONENT)
    assert f.lines == (92, 93) and f.indices == (43, 44)
    assert "the index is the y component" in f.truth and "the index is the z component" in f.truth
    text = _doc("AdroitHandPenSparse-v1")
    lines = text.splitlines()
    for n, axis in ((92, "y"), (93, "z")):
        lines[n - 1] = lines[n - 1].replace("the x axis", f"the {axis} axis")
    assert not _of(_audit("AdroitHandPenSparse-v1", "\n".join(lines)), FindingKind.COMPONENT)


def test_relocate_name_list_against_the_difference_operands():
    r = _audit("AdroitHandRelocateSparse-v1")
    (f,) = [f for f in _of(r, FindingKind.ENTITY) if f.docs == "Object,target"]
    assert f.line == 89 and f.indices == (33, 34, 35)
    assert "Object is not an operand" in f.truth and "S_grasp is not named" in f.truth
    assert not {u.line for u in r.unparsed} & set(range(86, 95))  # the lists are read
    lines = _doc("AdroitHandRelocateSparse-v1").splitlines()
    for n in (89, 90, 91):
        lines[n - 1] = lines[n - 1].replace("Object,target ", "S_grasp,target")
    fixed = _audit("AdroitHandRelocateSparse-v1", "\n".join(lines))
    assert not [f for f in _of(fixed, FindingKind.ENTITY) if "," in f.docs]


# --------------------------------------------------------------------------- timing


def test_control_frequency_is_held_against_timestep_and_substeps():
    (f,) = _of(_audit("PointMaze_UMaze-v3"), FindingKind.TIMESTEP, 11)
    assert f.truth.endswith("100 Hz") and "10 Hz" in f.docs
    assert not _of(_audit("AntMaze_UMaze-v5"), FindingKind.TIMESTEP)  # 20 Hz, dt 0.01, 5 steps
    text = _doc("Hopper-v5").replace(
        "## Action Space",
        "The control frequency of the hopper is of `f = 100 Hz`.\n\n## Action Space",
        1,
    )
    (f,) = _of(_audit("Hopper-v5", text), FindingKind.TIMESTEP)
    assert f.truth.endswith("125 Hz")  # 4 × 0.002 s
    right = text.replace("`f = 100 Hz`", "`f = 125 Hz`")
    assert not _of(_audit("Hopper-v5", right), FindingKind.TIMESTEP)
