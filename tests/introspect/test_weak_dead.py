"""Custom envs that defeat a weak meaning of *dead* ("min == max over a rollout").

Each column of `WeakDeadEnv` is built so that a rollout-only rule gets it wrong, or so that a
proof must hold: a goal re-drawn at reset (live), a goal never re-drawn (idle: no proof), a
movable body that a random policy never moves (idle), ``cfrc_ext`` of a body no geom can touch
(dead, ``untouchable_body``) beside one that can be touched but was not (idle), the world body's
``cfrc_ext`` (dead, ``world_body``), ``qfrc_actuator`` of an unactuated dof (dead,
``unactuated_dof``), padding (dead, ``constant``) and a value set at reset that no probe sees
(not dead: the ``constant`` attribution is refuted by the rollout). The ``cfrc_ext`` and
``qfrc_actuator`` conditions of `mjinspect.introspect.observation.liveness` are also checked
against MuJoCo itself: every source the docstring names does write ``cfrc_ext``.
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from gymnasium.spaces import Box

from mjinspect.introspect.observation import observation_report
from mjinspect.introspect.observation.liveness import (
    actuated_dofs,
    decide,
    reachable_bodies,
    rollout_resets,
)
from mjinspect.introspect.report import RolloutStats, Transform
from mjinspect.introspect.rollout import rollout_stats

WEAK_XML = """
<mujoco model="weak_dead">
  <option timestep="0.01" gravity="0 0 0"/>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="pusher" pos="0 0 0.5">
      <joint name="px" type="slide" axis="1 0 0" range="-1 1" limited="true"/>
      <joint name="py" type="slide" axis="0 1 0" range="-1 1" limited="true"/>
      <geom type="sphere" size="0.1" mass="1"/>
    </body>
    <body name="ghost" pos="0 0 0.5">
      <joint name="gz" type="slide" axis="0 0 1"/>
      <geom type="sphere" size="0.2" mass="1" contype="0" conaffinity="0"/>
    </body>
    <body name="ball" pos="3 3 0.5">
      <freejoint name="ball"/>
      <geom type="sphere" size="0.1" mass="0.3"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="px" gear="5" ctrlrange="-1 1"/>
    <motor joint="py" gear="5" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
"""

# Something the env sets at reset that no attribute holds: the probes cannot see it move.
_HIDDEN = [0.0]

# (what the column is, whether it is dead, its rule, whether it is idle); transform where it matters
EXPECTED = [
    ("pusher x", False, None, False),
    ("pusher y", False, None, False),
    ("cfrc_ext world force_z", True, "world_body", False),
    ("cfrc_ext ghost force_z", True, "untouchable_body", False),
    ("cfrc_ext ball force_z", False, None, True),  # can collide, touched nothing
    ("cfrc_ext pusher force_z", False, None, True),
    ("qfrc_actuator px", False, None, False),
    ("qfrc_actuator gz", True, "unactuated_dof", False),
    ("ball x", False, None, True),  # movable, but the random policy never reaches it
    ("padding", True, "constant", False),
    ("goal re-drawn at reset", False, None, False),
    ("goal never re-drawn", False, None, True),  # no proof the env never re-draws it
    ("set at reset, no attribute", False, None, False),
]


class WeakDeadEnv(MujocoEnv):
    """Bodies: world 0, pusher 1, ghost 2, ball 3; dofs: px 0, py 1, gz 2, ball 3..8."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, xml_path: str) -> None:
        space = Box(-np.inf, np.inf, shape=(len(EXPECTED),), dtype=np.float64)
        self.goal = np.zeros(2)
        self.fixed_goal = np.array([0.7, -0.4])
        super().__init__(xml_path, 2, observation_space=space)

    def _get_obs(self) -> np.ndarray:
        d = self.data
        return np.array(
            [
                d.qpos[0],
                d.qpos[1],
                d.cfrc_ext[0, 5],
                d.cfrc_ext[2, 5],
                d.cfrc_ext[3, 5],
                d.cfrc_ext[1, 5],
                d.qfrc_actuator[0],
                d.qfrc_actuator[2],
                d.qpos[3],
                0.0,
                self.goal[0],
                self.fixed_goal[0],
                _HIDDEN[0],
            ]
        )

    def step(self, action: np.ndarray) -> tuple:
        self.do_simulation(action, self.frame_skip)
        mujoco.mj_rnePostConstraint(self.model, self.data)
        return self._get_obs(), 0.0, False, False, {}

    def reset_model(self) -> np.ndarray:
        self.set_state(self.init_qpos, self.init_qvel)
        self.goal = self.np_random.uniform(-1, 1, size=2)
        _HIDDEN[0] = float(self.np_random.uniform(2, 3))
        return self._get_obs()


@pytest.fixture(scope="module")
def weak(tmp_path_factory):
    path = tmp_path_factory.mktemp("weak") / "weak.xml"
    path.write_text(WEAK_XML)
    env = gym.wrappers.TimeLimit(WeakDeadEnv(str(path)), 25)
    stats = rollout_stats(env, steps=200, seed=0)  # 8 episodes: 8 resets, the first included
    env.reset(seed=0)
    report = observation_report(env, stats=stats, states=10)
    return env, stats, report


def test_each_column_is_dead_by_its_rule_idle_or_live(weak):
    _, stats, report = weak
    assert report.verification.ok
    got = [(r.dead, None if r.dead_rule is None else str(r.dead_rule), r.idle) for r in report.rows]
    assert got == [(dead, rule, idle) for _, dead, rule, idle in EXPECTED]
    assert (report.dead, report.idle) == (4, 4)
    assert (report.idle_steps, report.idle_resets) == (200, 8) and rollout_resets(stats) == 8


def test_a_goal_redrawn_at_reset_is_live_and_one_never_redrawn_is_idle_not_dead(weak):
    _, stats, report = weak
    redrawn, fixed = report.rows[10], report.rows[11]
    assert redrawn.transform == fixed.transform == Transform.ATTRIBUTE
    assert redrawn.source == "goal[0]" and fixed.source == "fixed_goal[0]"
    assert stats.min[10] < stats.max[10]  # it moved between resets only: no step moves it
    assert not redrawn.dead and not redrawn.idle
    assert fixed.idle and not fixed.dead and stats.min[11] == stats.max[11] == 0.7


def test_a_constant_the_rollout_refutes_is_unattributed_not_dead(weak):
    _, stats, report = weak
    row = report.rows[12]
    assert stats.min[12] < stats.max[12]
    assert row.transform == Transform.UNATTRIBUTED and not row.dead and not row.idle
    assert "varied along the 200-step rollout (8 resets)" in (row.note or "")
    # without a rollout the probes' constant stands, proved by the same rule
    assert report.rows[9].transform == Transform.CONSTANT and report.rows[9].offset == 0.0


def test_idle_columns_are_movable_the_dead_ones_are_not(weak):
    env, _, report = weak
    model, data = env.unwrapped.model, env.unwrapped.data
    # the ball and the pusher can be made to touch the floor: their cfrc_ext moves
    data.qpos[:] = env.unwrapped.init_qpos
    data.qpos[3:6] = (0.0, 0.0, 0.05)  # the ball sinks into the floor
    data.qpos[0] = 0.0
    data.xfrc_applied[:] = 0.0
    mujoco.mj_forward(model, data)
    mujoco.mj_rnePostConstraint(model, data)
    obs = env.unwrapped._get_obs()
    assert obs[4] != 0.0  # the ball's cfrc_ext: idle, and it does move
    assert obs[3] == 0.0 and obs[2] == 0.0  # ghost and world: dead, overlapping or not
    assert report.rows[4].idle and report.rows[3].dead


def test_dead_columns_stay_exactly_constant_on_a_long_rollout_with_resets(weak):
    env, _, report = weak
    stats = rollout_stats(env, steps=2000, seed=3)
    still = np.asarray(stats.min) == np.asarray(stats.max)
    assert all(still[i] for i, r in enumerate(report.rows) if r.dead)


def test_decide_rejects_stats_of_another_size(weak):
    env, stats, report = weak
    short = RolloutStats(**{**stats.__dict__, "min": (0.0,), "max": (0.0,)})
    with pytest.raises(ValueError, match="stats: covers 1 observation indices"):
        decide(report.rows, env.unwrapped.model, env.unwrapped.data, short)


# ------------------------------------------------------- the cfrc_ext conditions, against MuJoCo

SOURCE_XML = """
<mujoco>
  <option timestep="0.005"/>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="a" pos="0 0 0.05">
      <freejoint/>
      <geom name="ga" type="sphere" size="0.1" mass="1"/>
    </body>
    <body name="b" pos="1 0 0.05">
      <freejoint/>
      <geom name="gb" type="sphere" size="0.1" mass="1" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  {extra}
</mujoco>
"""


def _cfrc_after_a_step(extra: str = "", push: bool = False) -> tuple[np.ndarray, np.ndarray]:
    model = mujoco.MjModel.from_xml_string(SOURCE_XML.format(extra=extra))
    data = mujoco.MjData(model)
    if push:
        data.xfrc_applied[2, 2] = 5.0
    reach = reachable_bodies(model, data)
    for _ in range(3):
        mujoco.mj_step(model, data)
    mujoco.mj_rnePostConstraint(model, data)
    force = np.abs(data.cfrc_ext).sum(axis=1)
    return reach, force


@pytest.mark.parametrize(
    ("extra", "push", "b_reached"),
    [
        ("", False, False),  # contype 0 / conaffinity 0: no contact can touch b
        ('<contact><pair geom1="gb" geom2="floor"/></contact>', False, True),  # an explicit pair
        ('<equality><connect body1="b" anchor="0 0 0.3"/></equality>', False, True),  # connect
        ('<equality><weld body1="b"/></equality>', False, True),  # weld
        ("", True, True),  # xfrc_applied
    ],
)
def test_every_source_the_rule_names_writes_cfrc_ext_and_nothing_else_does(extra, push, b_reached):
    reach, force = _cfrc_after_a_step(extra, push)
    assert not reach[0] and force[0] == 0.0  # the world body: never written
    assert reach[1] and force[1] > 0.0  # a collides with the floor, and is pushed
    assert bool(reach[2]) is b_reached
    assert bool(force[2] > 0.0) is b_reached  # b is written exactly when the rule says it can be


def test_qfrc_actuator_is_zero_exactly_at_the_dofs_no_actuator_reaches():
    xml = """
    <mujoco>
      <worldbody>
        <body><joint name="j0" type="hinge"/><geom size=".1" mass="1"/>
          <body pos="0 0 .3"><joint name="j1" type="hinge"/><geom size=".1" mass="1"/>
            <body pos="0 0 .3"><joint name="j2" type="slide"/><geom size=".1" mass="1"/>
              <body pos="0 0 .3"><joint name="j3" type="hinge"/><geom size=".1" mass="1"/>
              </body></body></body></body>
      </worldbody>
      <tendon><fixed name="t"><joint joint="j1" coef="1"/><joint joint="j2" coef="-2"/></fixed>
      </tendon>
      <actuator><motor joint="j0"/><motor tendon="t"/></actuator>
    </mujoco>
    """
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    assert actuated_dofs(model).tolist() == [True, True, True, False]
    data.ctrl[:] = (0.7, -0.4)
    mujoco.mj_forward(model, data)
    assert data.qfrc_actuator[3] == 0.0 and np.all(data.qfrc_actuator[:3] != 0.0)
    site = xml.replace('<motor tendon="t"/>', '<motor tendon="t"/><general site="s" gear="1"/>')
    site = site.replace('<joint name="j3" type="hinge"/>', '<joint name="j3" type="hinge"/>'
                        '<site name="s"/>')  # fmt: skip
    assert actuated_dofs(mujoco.MjModel.from_xml_string(site)).all()  # any other: every dof
