"""The overview page's facts, from real reports of a few tasks and from reports edited so that a
fact turns false (or true), and its escaping of names that are markup.

Reports are described once per module with a short rollout (``STEPS``); Gymnasium-Robotics' and
shimmy's ids skip when their package is not installed, Meta-World's and Fetch's when they do not
build on the installed MuJoCo (they do in CI's second venv).
"""

from __future__ import annotations

import dataclasses
import importlib
import sys
import warnings

import gymnasium as gym
import pytest
from conftest import describe

from mjinspect.errors import UserError
from mjinspect.introspect.report import ActionEffect, EnvReport, ObsRow
from mjinspect.render.markdown import render
from mjinspect.site.described import Described
from mjinspect.site.overview import ALL_TASKS, NO_FAMILY, Overview, overview
from mjinspect.site.tasks import Task, task_for
from tests.conftest import use_package

STEPS = 400
PACKAGES = {"PointMaze": "gymnasium_robotics", "Adroit": "gymnasium_robotics", "Fetch": "gymnasium_robotics", "dm_control/": "shimmy", "Meta-World/": "metaworld"}  # fmt: skip
# one id each package registers, to see whether its ids are in the registry
REGISTERS = {"gymnasium_robotics": "PointMaze_UMaze-v3", "shimmy": "dm_control/walker-walk-v0", "metaworld": "Meta-World/MT1"}  # fmt: skip
EVIL = "<script>alert(1)</script>|*x*"
_REPORTS: dict[tuple[str, tuple], EnvReport] = {}


def use_registered(package: str) -> None:
    """Register ``package``'s ids until the end of the test module (conftest's `use_package`),
    or skip when it is not installed. When another test module imported it first (a site build
    does), its import here registered nothing for conftest to record: run it again."""
    use_package(package)
    if REGISTERS[package] not in gym.registry:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            importlib.reload(sys.modules[package])
    assert REGISTERS[package] in gym.registry, f"{package} registered nothing"


def _report(target: str, **kwargs) -> EnvReport:
    key = (target, tuple(sorted(kwargs.items())))
    if key not in _REPORTS:
        for prefix, package in PACKAGES.items():
            if target.startswith(prefix):
                use_registered(package)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                _REPORTS[key] = describe(target, kwargs, steps=STEPS, seed=0)
            except UserError as exc:
                if "unknown env id" in str(exc):
                    raise
                pytest.skip(f"{target} does not build here: {exc}")  # another MuJoCo's family
    return _REPORTS[key]


def _one(target: str, report: EnvReport, family: str | None = None) -> Overview:
    task = task_for(target)
    return overview(
        [Described(task, report)], family_of=None if family is None else {task.slug: family}
    )


def _slugs(rows) -> list[str]:
    return [row.task.slug for row in rows]


# --------------------------------------------------------------------------- real reports


def test_ant_v4_observes_cfrc_ext_only_with_use_contact_forces():
    default = _one("Ant-v4", _report("Ant-v4"))
    assert default.cfrc == () and default.families[0].rows[0].obs_size == 27
    (contact,) = default.contact  # not observed, but its kwargs say how to get it
    assert contact.fields == () and ("use_contact_forces", "False") in contact.kwargs

    report = _report("Ant-v4", use_contact_forces=True)
    (row,) = _one("Ant-v4", report).cfrc
    assert (row.indices, row.bodies) == (84, 14)  # six per body, the world body included
    assert ("use_contact_forces", "True") in row.kwargs
    # proved dead: the world body's six, which MuJoCo never writes; every other body can touch
    # the floor, so those that stayed at zero are idle, not dead
    assert row.dead == 6 and row.dead_bodies == ("world",)
    assert 0 < row.idle < row.indices - row.dead and row.zero <= row.dead + row.idle
    cfrc_rows = [r for r in report.observation.rows if r.field == "cfrc_ext"]
    assert row.dead == sum(r.dead for r in cfrc_rows) and row.idle == sum(r.idle for r in cfrc_rows)


def test_ant_v5_observes_cfrc_ext_by_default_and_rewards_contacts():
    report = _report("Ant-v5")
    ov = _one("Ant-v5", report)
    (row,) = ov.cfrc
    assert (row.indices, row.bodies) == (78, 13)  # v5 leaves the world body out
    assert ("include_cfrc_ext_in_observation", "True") in row.kwargs
    assert row.dead == 0 < row.idle < row.indices  # every body can touch; some did not
    (contact,) = ov.contact
    assert [(c.name, c.n) for c in contact.fields] == [("cfrc_ext", 78)]
    assert contact.terms == ("reward_contact",)
    (size,) = ov.families[0].rows
    assert (size.obs_size, size.action_size, size.action_kind) == (105, 8, "ctrl")
    assert (size.substeps, size.dt, size.max_episode_steps) == (5, 0.05, 1000)
    assert size.time_limit == pytest.approx(50.0) and size.physics == "env.unwrapped.model"
    assert ov.mocap == () and ov.dicts == () and ov.stacks == ()
    assert [(d.dead, d.idle) for d in ov.dead] == [(0, report.observation.idle)]


def test_point_maze_has_a_dict_observation_with_goal_keys():
    ov = _one("PointMaze_UMaze-v3", _report("PointMaze_UMaze-v3"))
    (row,) = ov.dicts
    assert row.goal_reward
    keys = {k.name: k for k in row.keys}
    assert [(k.name, k.size, k.goal) for k in row.keys] == [
        ("achieved_goal", 2, True),
        ("desired_goal", 2, True),
        ("observation", 4, False),
    ]
    (attribute,) = keys["desired_goal"].sources
    assert (attribute.kind, attribute.names) == ("env attribute", ("goal[0]", "goal[1]"))
    assert [(s.kind, s.names) for s in keys["achieved_goal"].sources] == [
        ("qpos", ("ball_x", "ball_y"))
    ]
    assert [(a.key, a.attributes, a.goal) for a in ov.attributes] == [
        ("desired_goal", ("goal[0]", "goal[1]"), True)
    ]
    (size,) = ov.families[0].rows
    assert [(c.name, c.n) for c in size.obs_keys] == [
        ("achieved_goal", 2),
        ("desired_goal", 2),
        ("observation", 4),
    ]
    assert (size.obs_size, size.action_kind, size.substeps, size.dt) == (8, "ctrl", 1, 0.01)
    assert ov.cfrc == () and ov.mocap == () and ov.stacks == () and ov.unattributed == ()


def test_dm_control_walker_keys_and_its_own_time_limit():
    ov = _one("dm_control/walker-walk-v0", _report("dm_control/walker-walk-v0"))
    (row,) = ov.dicts
    assert not row.goal_reward and not any(k.goal for k in row.keys)
    assert [(k.name, k.size) for k in row.keys] == [
        ("height", 1),
        ("orientations", 14),
        ("velocity", 9),
    ]
    orientations = {k.name: k for k in row.keys}["orientations"]
    assert [s.kind for s in orientations.sources] == ["xmat"]
    assert "torso" in orientations.sources[0].names
    (size,) = ov.families[0].rows
    # no TimeLimit wrapper: the suite ends its episodes itself, at its time limit (25 s) over its
    # control timestep (0.025 s), read from the dm_control Environment shimmy holds
    assert size.max_episode_steps == 1000 and size.time_limit == 25.0
    assert (size.substeps, size.dt, size.action_kind) == (10, 0.025, "ctrl")
    assert "_physics" in size.physics


def test_adroit_door_scales_its_actions_into_ctrlrange():
    ov = _one("AdroitHandDoor-v1", _report("AdroitHandDoor-v1"))
    (size,) = ov.families[0].rows
    assert size.action_kind == "scaled ctrl"
    assert [(c.name, c.n) for c in size.action_parts] == [("scaled ctrl", 27), ("ctrl", 1)]
    assert ov.mocap == () and ov.dicts == ()
    (attribute,) = ov.attributes  # a Box observation that reads two sites
    assert attribute.key is None and attribute.attributes == ()
    assert set(attribute.sites) == {"S_grasp", "S_handle"}


def test_meta_world_moves_a_mocap_body_and_stacks_the_previous_step():
    report = _report("Meta-World/MT1", env_name="reach-v3")
    ov = _one("Meta-World/MT1", report)
    (mocap,) = ov.mocap
    assert mocap.indices == (0, 1, 2) and mocap.fields == ("mocap_pos",)
    assert mocap.set_each_step and ov.families[0].rows[0].action_kind == "mocap"
    (stack,) = ov.stacks
    assert stack.key is None and stack.indices == sum(
        r.transform == "previous" for r in report.observation.rows
    )


def test_fetch_moves_a_mocap_body_welded_to_the_gripper():
    ov = _one("FetchReach-v4", _report("FetchReach-v4"))
    (mocap,) = ov.mocap
    assert mocap.indices == (0, 1, 2) and mocap.welded
    (row,) = ov.dicts
    assert {k.name: k.goal for k in row.keys} == {
        "achieved_goal": True,
        "desired_goal": True,
        "observation": False,
    }


def test_families_group_tasks_in_the_order_of_their_first_task():
    ant, maze = _report("Ant-v5"), _report("PointMaze_UMaze-v3")
    described = [
        Described(task_for("Ant-v5"), ant),
        Described(task_for("PointMaze_UMaze-v3"), maze),
        Described(task_for("Ant-v4"), _report("Ant-v4")),
    ]
    ov = overview(described, family_of={"Ant-v5": "Gymnasium", "Ant-v4": "Gymnasium"})
    assert [(f.family, [r.task.slug for r in f.rows]) for f in ov.families] == [
        ("Gymnasium", ["Ant-v5", "Ant-v4"]),
        (NO_FAMILY, ["PointMaze_UMaze-v3"]),
    ]
    assert _slugs(ov.cfrc) == ["Ant-v5"]  # fact tables follow the same order
    text = render("site/overview.md.j2", ov=ov)
    assert "### Gymnasium" in text and f"### {NO_FAMILY}" in text
    assert "| [Ant-v5](tasks/Ant-v5.md) | Gymnasium | 78 |" in text  # the family column
    flat = overview(described)
    assert [f.family for f in flat.families] == [ALL_TASKS] and not flat.grouped
    assert "| [Ant-v5](tasks/Ant-v5.md) | 78 |" in render("site/overview.md.j2", ov=flat)


# --------------------------------------------------------------------------- edited reports


def test_facts_turn_false_and_true_with_the_report():
    report = _report("Ant-v5")
    obs = report.observation
    alive = tuple(dataclasses.replace(r, dead=False, idle=False) for r in obs.rows)
    edited = dataclasses.replace(
        report, observation=dataclasses.replace(obs, rows=alive, dead=0, idle=0)
    )
    ov = _one("Ant-v5", edited)
    (row,) = ov.cfrc
    assert (row.dead, row.zero, row.dead_bodies) == (0, 0, ())
    assert ov.dead == ()

    # a previous-step copy, an unattributed index and a mocap action make the other facts true
    rows = list(obs.rows)
    rows[0] = ObsRow(
        0, None, None, None, "the previous step", None, "previous", "-", False, source="obs[1]"
    )
    rows[1] = ObsRow(1, None, None, None, None, None, "unattributed", "-", False, note="no idea")
    act = report.action
    mocap = ActionEffect("mocap_pos", 0, "hand", "body", "x", "m", 0.01, 0.0)
    arows = (dataclasses.replace(act.rows[0], mapping="delta", effects=(mocap,)), *act.rows[1:])
    edited = dataclasses.replace(
        report,
        observation=dataclasses.replace(obs, rows=tuple(rows), unattributed=1),
        action=dataclasses.replace(act, rows=arows),
    )
    ov = _one("Ant-v5", edited)
    assert [(s.indices, s.of) for s in ov.stacks] == [(1, ("obs[1]",))]
    assert [(u.unattributed, u.notes) for u in ov.unattributed] == [(1, ("no idea",))]
    (m,) = ov.mocap
    assert (m.indices, m.bodies, m.welded) == ((0,), ("hand",), ())
    assert [(c.name, c.n) for c in m.other] == [("ctrl", 7)]
    assert ov.families[0].rows[0].action_kind == "mocap"


def test_a_task_without_layouts_is_sized_from_its_rollout():
    report = _report("PointMaze_UMaze-v3")
    ov = _one("PointMaze_UMaze-v3", dataclasses.replace(report, observation=None, action=None))
    (size,) = ov.families[0].rows
    assert size.obs_size == 8 and not size.layout and size.action_kind is None
    assert [c.n for c in size.obs_keys] == [2, 2, 4]
    assert ov.observed == 0 and ov.dicts == () and ov.dead == ()


# --------------------------------------------------------------------------- rendering


def test_the_page_renders_every_question_with_links_to_the_tasks():
    described = [Described(task_for(t), _report(t)) for t in ("Ant-v5", "InvertedPendulum-v5")]
    text = render("site/overview.md.j2", ov=overview(described))
    for heading in ("## Sizes and control rates", "`cfrc_ext`", "mocap", "`Dict`", "dead"):
        assert heading in text
    assert "[Ant-v5](tasks/Ant-v5.md)" in text and "(tasks/InvertedPendulum-v5.md)" in text
    assert "No task of this site moves a mocap body" in text


def test_names_that_are_markup_are_escaped():
    report = _report("PointMaze_UMaze-v3")
    obs = report.observation
    keys = tuple(dataclasses.replace(k, name=EVIL + k.name) for k in obs.keys)
    rows = tuple(
        dataclasses.replace(r, key=EVIL + r.key, entity=EVIL, source=EVIL if r.source else None)
        for r in obs.rows
    )
    evil = dataclasses.replace(report, observation=dataclasses.replace(obs, keys=keys, rows=rows))
    task = Task(EVIL, "evil", EVIL, "env")
    ov = overview([Described(task, evil)], family_of={"evil": EVIL})
    text = render("site/overview.md.j2", ov=ov)
    assert "<script>" not in text and "&lt;script&gt;" in text
    assert "|*x*" not in text and r"\|\*x\*" in text
    names = render("site/names.md.j2", m=dataclasses.replace(
        report.model, bodies=tuple(dataclasses.replace(b, label=EVIL) for b in report.model.bodies)
    ))  # fmt: skip
    assert "<script>" not in names and r"&lt;script&gt;alert(1)&lt;/script&gt;\|\*x\*" in names
