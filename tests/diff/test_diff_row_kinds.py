"""`mjinspect diff` aligns every observation row kind by what it reads.

An MjData element by field and entity, a derivation by its kind, entities (by name), component,
reference and axes, an env attribute by its path, a constant by its value, a linear row by its
terms, a previous-step row by what the index it copies reads, all within their ``Dict`` key.
Identical observation code gives no observation change; the real changes are still reported.
Built from hand-made rows, from custom envs (`GoalEnv`: the same code on two models; `TargetEnv`:
the goal read from another attribute; `LeadEnv`: every index moved by a constant written first),
and live per family where it builds.
"""

from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from conftest import use_package
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from gymnasium.spaces import Box

from mjinspect.diff import Status, align_rows, diff, observation_changes
from mjinspect.errors import UserError
from mjinspect.introspect.report import (
    Derivation,
    DerivationKind,
    ObsRow,
    Term,
    Transform,
)
from mjinspect.render.diff import diff_report

# --------------------------------------------------------------------------- hand-made rows


def _special(index: int, transform: Transform, **fields) -> ObsRow:
    """A row that reads no MjData element (derived, attribute, constant, previous, linear)."""
    row = ObsRow(index, None, None, None, None, None, transform, "-", False)
    return dataclasses.replace(row, **fields)


def _field(index: int, field: str, entity: str, key: str | None = None) -> ObsRow:
    return ObsRow(
        index, field, index, entity, "joint", "x", Transform.IDENTITY, "m", False, key=key
    )


def _velocity(index: int, obj: int, label: str, component: int, **fields) -> ObsRow:
    d = Derivation(DerivationKind.VELOCITY, "site", obj, label, component)
    return _special(index, Transform.DERIVED, derivation=d, scale=0.04, **fields)


def _statuses(a, b) -> list[tuple[Status, int | None, int | None]]:
    return [
        (p.status, p.a.index if p.a else None, p.b.index if p.b else None) for p in align_rows(a, b)
    ]


def test_derived_rows_match_by_entities_named_not_by_their_ids():
    """Two models number their sites differently; the same velocity of the same site matches."""
    a = [_velocity(0, 1, "grip", 3), _velocity(1, 2, "object", 0)]
    b = [_velocity(0, 7, "grip", 3), _velocity(1, 9, "object", 0)]
    assert _statuses(a, b) == [(Status.SAME, 0, 0), (Status.SAME, 1, 1)]
    assert observation_changes(align_rows(a, b)) == ()


def test_derived_rows_of_another_entity_component_or_subtrahend_do_not_match():
    minus = Derivation(DerivationKind.VELOCITY, "site", 2, "object", 3)
    a = [_velocity(0, 1, "grip", 3), _velocity(1, 1, "grip", 4), _velocity(2, 1, "grip", 5)]
    b = [
        _velocity(0, 1, "finger", 3),  # another site
        _velocity(1, 1, "grip", 2),  # another component
        _velocity(2, 1, "grip", 5, derivation_minus=minus),  # less another velocity
    ]
    assert {s for s, _, _ in _statuses(a, b)} == {Status.REMOVED, Status.ADDED}
    assert len(_statuses(a, b)) == 6


def test_a_derived_row_scaled_otherwise_is_changed_not_removed():
    a = [_velocity(0, 1, "grip", 3)]
    b = [dataclasses.replace(_velocity(0, 1, "grip", 3), scale=-0.04)]
    (pair,) = align_rows(a, b)
    assert pair.status is Status.CHANGED and (pair.a.scale, pair.b.scale) == (0.04, -0.04)


def test_attribute_rows_match_by_path_and_constants_by_value():
    a = [
        _special(0, Transform.ATTRIBUTE, source="goal[0]", entity="goal[0]"),
        _special(1, Transform.ATTRIBUTE, source="goal[1]", entity="goal[1]"),
        _special(2, Transform.CONSTANT, offset=0.5),
    ]
    same = [dataclasses.replace(r) for r in a]
    assert _statuses(a, same) == [(Status.SAME, i, i) for i in range(3)]
    other = [
        _special(0, Transform.ATTRIBUTE, source="_target_pos[0]", entity="_target_pos[0]"),
        a[1],
        _special(2, Transform.CONSTANT, offset=1.0),
    ]
    assert _statuses(a, other) == [
        (Status.REMOVED, 0, None),
        (Status.ADDED, None, 0),
        (Status.SAME, 1, 1),
        (Status.REMOVED, 2, None),
        (Status.ADDED, None, 2),
    ]


def test_a_previous_step_row_matches_by_what_the_index_it_copies_reads():
    """``obs[0]`` copies qpos of x; in ``b`` that element sits at ``obs[1]``: still a match."""
    a = [_field(0, "qpos", "x"), _special(1, Transform.PREVIOUS, source="obs[0]")]
    b = [
        _special(0, Transform.CONSTANT, offset=0.5),
        _field(1, "qpos", "x"),
        _special(2, Transform.PREVIOUS, source="obs[1]"),
    ]
    changes = observation_changes(align_rows(a, b))
    assert [(p.status, p.a.index if p.a else None, p.b.index) for p in changes] == [
        (Status.ADDED, None, 0),
        (Status.MOVED, 0, 1),
        (Status.MOVED, 1, 2),
    ]
    # a copy of another element is another row, even at the same index
    c = [_field(0, "qpos", "y"), _special(1, Transform.PREVIOUS, source="obs[0]")]
    assert {s for s, _, _ in _statuses(a, c)} == {Status.REMOVED, Status.ADDED}


def test_linear_rows_match_by_their_terms_and_change_with_their_weights():
    terms = (Term("qpos", 0, "x", "position", 1.0), Term("qpos", 1, "y", "position", -1.0))
    a = [_special(0, Transform.LINEAR, terms=terms)]
    b = [_special(0, Transform.LINEAR, terms=(terms[0], dataclasses.replace(terms[1], weight=-2)))]
    assert _statuses(a, a) == [(Status.SAME, 0, 0)]
    assert _statuses(a, b) == [(Status.CHANGED, 0, 0)]


def test_the_same_element_under_another_dict_key_is_another_row():
    a = [_field(0, "qpos", "x", key="achieved_goal")]
    b = [_field(0, "qpos", "x", key="observation")]
    assert _statuses(a, b) == [(Status.REMOVED, 0, None), (Status.ADDED, None, 0)]
    # a Box layout against a Dict one: the keys only one side has do not part them
    assert _statuses(a, [_field(0, "qpos", "x")]) == [(Status.SAME, 0, 0)]


# --------------------------------------------------------------------------- custom envs

XML = """
<mujoco>
  <option timestep="0.01"/>
  <worldbody>
    <body name="cart" pos="0 0 0.1">
      <joint name="slide" type="slide" axis="1 0 0"/>
      <geom name="cart_geom" type="box" size="0.1 0.1 0.1" mass="{mass}"/>
      <body name="pole" pos="0 0 0.1">
        <joint name="hinge" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.02"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor name="push" joint="slide" gear="10" ctrlrange="-1 1"/></actuator>
</mujoco>
"""


class GoalEnv(MujocoEnv):
    """``[lead…, qpos, qvel, goal attribute, the previous read's qpos[0]]``."""

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 50}
    goal_attribute = "goal"
    lead: tuple[float, ...] = ()

    def __init__(self, mass: float = 1.0, **kwargs):
        path = Path(tempfile.gettempdir()) / f"mjinspect-test-row-kinds-{mass}.xml"
        path.write_text(XML.format(mass=mass))
        setattr(self, self.goal_attribute, np.zeros(2))
        self._previous = 0.0
        space = Box(-np.inf, np.inf, (7 + len(self.lead),), np.float64)
        MujocoEnv.__init__(self, str(path), 2, observation_space=space, **kwargs)

    def _get_obs(self):
        d = self.data
        goal = getattr(self, self.goal_attribute)
        out = np.concatenate([self.lead, d.qpos, d.qvel, goal, [self._previous]])
        self._previous = float(d.qpos[0])
        return out

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        return self._get_obs(), 0.0, False, False, {}

    def reset_model(self):
        self.set_state(self.init_qpos + self.np_random.uniform(-0.1, 0.1, 2), self.init_qvel)
        setattr(self, self.goal_attribute, self.np_random.uniform(-1, 1, 2))
        self._previous = float(self.data.qpos[0])
        return self._get_obs()


class TargetEnv(GoalEnv):
    """The same code, the goal read from another attribute."""

    goal_attribute = "target"


class LeadEnv(GoalEnv):
    """The same code after a constant written first: every other index moves by one."""

    lead = (0.5,)


@pytest.fixture(scope="module")
def custom_ids():
    ids = {"goal": "RowKindsGoal-v0", "target": "RowKindsTarget-v0", "lead": "RowKindsLead-v0"}
    for cls, env_id in zip((GoalEnv, TargetEnv, LeadEnv), ids.values(), strict=True):
        gym.register(env_id, entry_point=cls, max_episode_steps=40)
    yield ids
    for env_id in ids.values():
        gym.registry.pop(env_id, None)


def test_the_same_code_on_two_models_gives_no_observation_change(custom_ids):
    c = diff(custom_ids["goal"], custom_ids["goal"], kwargs_b={"mass": 2.0}, steps=200)
    kinds = [p.a.transform for p in c.pairs]
    assert kinds == [Transform.IDENTITY] * 4 + [Transform.ATTRIBUTE] * 2 + [Transform.PREVIOUS]
    assert c.observation == () and c.status_count(Status.SAME) == 7
    # the model's real change is still reported
    assert ("body", "cart", "mass", 1.0, 2.0) in [dataclasses.astuple(x) for x in c.changes]


def test_a_goal_read_from_another_attribute_is_removed_and_added(custom_ids):
    d = diff_report(diff(custom_ids["goal"], custom_ids["target"], steps=200))
    assert [(o.status, o.a_index, o.b_index, o.entity, o.kind) for o in d.observation] == [
        (Status.REMOVED, 4, None, "goal[0]", "attribute"),
        (Status.REMOVED, 5, None, "goal[1]", "attribute"),
        (Status.ADDED, None, 4, "target[0]", "attribute"),
        (Status.ADDED, None, 5, "target[1]", "attribute"),
    ]


def test_every_row_kind_moved_by_a_leading_constant_is_moved(custom_ids):
    c = diff(custom_ids["goal"], custom_ids["lead"], steps=200)
    got = [(p.status, p.a.index if p.a else None, p.b.index) for p in c.observation]
    assert got == [(Status.ADDED, None, 0)] + [(Status.MOVED, i, i + 1) for i in range(7)]
    assert c.observation[0].b.transform is Transform.CONSTANT and c.observation[0].b.offset == 0.5
    previous = c.observation[-1]
    assert (previous.a.source, previous.b.source) == ("obs[0]", "obs[1]")


# --------------------------------------------------------------------------- live, per family


def _live(package: str, a: str, b: str, **kwargs):
    """`diff` of two ids ``package`` registers, skipped where it is not installed or they do not
    build on this MuJoCo."""
    use_package(package)
    try:
        return diff(a, b, steps=200, **kwargs)
    except UserError as exc:
        if "does not build here" in str(exc):
            pytest.skip(str(exc))
        raise


LIVE = [
    pytest.param("gymnasium_robotics", "FetchPush-v4", "FetchPickAndPlace-v4", {}, id="fetch"),
    pytest.param("gymnasium_robotics", "PointMaze_UMaze-v3", "PointMaze_Open-v3", {}, id="maze"),
    pytest.param(
        "gymnasium_robotics",
        "HandManipulateBlockRotateZ-v1",
        "HandManipulateBlockRotateXYZ-v1",
        {},
        id="hand",
    ),
    pytest.param(
        "metaworld",
        "Meta-World/MT1",
        "Meta-World/MT1",
        {
            "kwargs_a": {"env_name": "reach-v3", "seed": 0},
            "kwargs_b": {"env_name": "reach-wall-v3", "seed": 0},
        },
        id="metaworld",
    ),
    pytest.param(
        "shimmy", "dm_control/cartpole-swingup-v0", "dm_control/cartpole-balance-v0", {}, id="dmc"
    ),
]


@pytest.mark.parametrize(("package", "a", "b", "kwargs"), LIVE)
def test_two_ids_of_one_family_with_the_same_observation_code_differ_in_no_observation(
    package, a, b, kwargs
):
    c = _live(package, a, b, **kwargs)
    assert c.obs_size_a == c.obs_size_b and c.pairs
    assert c.observation == (), [(p.status, p.a, p.b) for p in c.observation]
    assert c.status_count(Status.SAME) == len(c.pairs) == c.obs_size_a


def test_fetch_pick_and_place_adds_the_gripper_action_nothing_else_in_the_actions():
    c = _live("gymnasium_robotics", "FetchPush-v4", "FetchPickAndPlace-v4")
    actions = {(x.item, x.attribute): (x.a, x.b) for x in c.changes if x.section == "action"}
    # actions 0-2 move the mocap body on both; only the gripper index drives actuators here
    assert actions[("action 3", "mapping")] == ("none", "delta")
    assert actions[("action 3", "drives")] == (
        (),
        ("ctrl robot0:l_gripper_finger_joint", "ctrl robot0:r_gripper_finger_joint"),
    )
    assert {item for item, _ in actions} == {"action 3"}  # no order change: no joint driven alone
    added = {x.item for x in c.changes if x.section == "actuator" and x.attribute == "present"}
    assert added == {"robot0:l_gripper_finger_joint", "robot0:r_gripper_finger_joint"}
