"""Warnings derived from the layouts they warn about, and episode limits from every layer.

Each custom env is built to defeat one weak check:

- `MocapEnv`: actuators out of their joints' qpos order, but the actions move a mocap body and
  one index drives both actuators, so no action drives a joint alone: the model's ctrl order
  must not become an action-order warning (Fetch's case);
- `PathLimitEnv`: no ``TimeLimit``; the env truncates itself at its own ``max_path_length``;
- `DecoyLimitEnv`: keeps a ``max_path_length`` it never reads (it truncates at another
  count), so the limit read must not be confirmed;
- shimmy's dm_control envs: the suite's own time limit, read from the dm_control
  ``Environment`` shimmy holds.
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from conftest import use_package
from gymnasium import Env
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from gymnasium.spaces import Box
from gymnasium.wrappers import TimeLimit

from mjinspect.introspect.action import action_report
from mjinspect.introspect.action.order import action_order, driven_joints
from mjinspect.introspect.describe import describe_loaded
from mjinspect.introspect.limits import episode_limits, limit_steps
from mjinspect.introspect.model import model_report
from mjinspect.introspect.report import ActionEffect, ActionRow, EnvReport, Target
from mjinspect.introspect.targets import load
from mjinspect.render.markdown import describe_markdown

# --------------------------------------------------------------------------- action order

_NONE = dict.fromkeys(
    ("actuator", "control", "target_type", "target", "qpos_adr", "dof_adr", "gear"), None
) | dict.fromkeys(("ctrlrange", "generalized_force_range", "force_unit"), None)


def _row(index: int, effects, **actuator) -> ActionRow:
    fields = _NONE | {"actuator_named": True} | actuator
    return ActionRow(index, -1.0, 1.0, "ctrl", tuple(effects), (), **fields)


def _ctrl(element: int, actuator: str) -> ActionEffect:
    return ActionEffect("ctrl", element, actuator, "actuator", None, "-", 1.0, 0.0)


def _joint(index: int, element: int, joint: str, qpos: int) -> ActionRow:
    return _row(
        index,
        [_ctrl(element, f"{joint}_motor")],
        actuator=f"{joint}_motor",
        target_type="joint",
        target=joint,
        qpos_adr=qpos,
    )


def test_order_warning_lists_the_joints_the_actions_drive_alone():
    rows = [_joint(0, 1, "knee", 8), _joint(1, 0, "hip", 7)]
    assert action_order(rows) == (
        True,
        "action order differs from the joints' qpos order: action 0 → knee (qpos 8), "
        "action 1 → hip (qpos 7)",
    )
    assert action_order(rows[::-1]) == (False, None)


def test_mocap_and_shared_actions_name_no_joint_and_give_no_warning():
    mocap = ActionEffect("mocap_pos", 0, "target", "body", "x", "m", 0.05, 0.0)
    rows = [
        _row(0, [mocap]),
        # one index driving two actuators (a gripper): no joint of its own
        _row(1, [_ctrl(0, "right"), _ctrl(1, "left")]),
        _joint(2, 2, "wrist", 3),
    ]
    assert driven_joints(rows) == ((2, "wrist", 3),)
    assert action_order(rows) == (False, None)


MOCAP_XML = """
<mujoco>
  <option timestep="0.01" gravity="0 0 0"/>
  <worldbody>
    <body name="target" mocap="true" pos="0 0 0.5"><geom type="sphere" size="0.02"
        contype="0" conaffinity="0"/></body>
    <body name="finger_a"><joint name="a" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.01 0.01 0.01"/></body>
    <body name="finger_b" pos="0 0.1 0"><joint name="b" type="slide" axis="1 0 0"/>
      <geom type="box" size="0.01 0.01 0.01"/></body>
  </worldbody>
  <actuator>
    <position name="b_servo" joint="b" kp="10" ctrlrange="-1 1"/>
    <position name="a_servo" joint="a" kp="10" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
"""


class MocapEnv(Env):
    """Actions 0-2 move the mocap body by 0.05·a; action 3 drives both servos at once."""

    def __init__(self):
        self.model = mujoco.MjModel.from_xml_string(MOCAP_XML)
        self.data = mujoco.MjData(self.model)
        self.action_space = Box(-1.0, 1.0, (4,), np.float64)
        self.observation_space = Box(-np.inf, np.inf, (2,), np.float64)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
        return self.data.qpos.copy(), {}

    def step(self, action):
        self.data.mocap_pos[0] += 0.05 * np.asarray(action[:3])
        self.data.ctrl[:] = action[3]
        mujoco.mj_step(self.model, self.data)
        return self.data.qpos.copy(), 0.0, False, False, {}


def test_a_mocap_env_with_actuators_out_of_joint_order_has_no_action_order_warning():
    env = MocapEnv()
    model = model_report(env.model)
    assert model.action_order_differs  # ctrl 0 drives b (qpos 1), ctrl 1 drives a (qpos 0)
    report = action_report(env, model)
    assert [r.effects[0].field for r in report.rows] == ["mocap_pos"] * 3 + ["ctrl"]
    assert [e.entity for e in report.rows[3].effects] == ["b_servo", "a_servo"]
    assert not report.order_differs and report.order_note is None
    page = describe_markdown(EnvReport(Target("env", "Mocap"), {}, model, action=report))
    assert "Action order differs" not in page and "ctrl 0 → " not in page


def test_the_page_of_an_env_warns_from_its_action_layout_not_its_ctrl_order():
    loaded = load("Ant-v5")
    try:
        report = describe_loaded(loaded, steps=50, sections=("action",))
    finally:
        loaded.close()
    assert report.model.action_order_differs and report.action.order_differs
    text = describe_markdown(report)
    assert text.count("Action order differs from joint order") == 1  # once: the action layout
    assert "action 0 → hip\\_4 (qpos 13)" in text  # the layout's note, names escaped


def test_fetch_pick_and_place_warns_about_no_action_order():
    use_package("gymnasium_robotics")
    try:
        loaded = load("FetchPickAndPlace-v4")
    except Exception as exc:  # noqa: BLE001 - Fetch builds on mujoco < 3.12 only
        pytest.skip(str(exc))
    try:
        report = describe_loaded(loaded, steps=50, sections=("action",))
    finally:
        loaded.close()
    # ctrl 0 is the left finger (qpos 14), ctrl 1 the right (qpos 13) ...
    assert report.model.action_order_differs
    # ... but action 0 moves the mocap body, and action 3 drives both fingers
    assert report.action.rows[0].effects[0].field == "mocap_pos"
    assert len(report.action.rows[3].effects) == 2
    assert not report.action.order_differs
    assert "Action order differs" not in describe_markdown(report)


# --------------------------------------------------------------------------- episode limits

LIMIT_XML = """
<mujoco><worldbody><body><joint name="x" type="slide" axis="1 0 0"/>
<geom type="sphere" size="0.1"/></body></worldbody>
<actuator><motor joint="x"/></actuator></mujoco>
"""


class PathLimitEnv(MujocoEnv):
    """Truncates itself after ``max_path_length`` steps; no TimeLimit wrapper."""

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 500}
    max_path_length = 7

    def __init__(self, **kwargs):
        import tempfile
        from pathlib import Path

        path = Path(tempfile.gettempdir()) / "mjinspect-test-weak-warnings.xml"
        path.write_text(LIMIT_XML)
        space = Box(-np.inf, np.inf, (2,), np.float64)
        MujocoEnv.__init__(self, str(path), 1, observation_space=space, **kwargs)
        self.steps = 0

    def counted(self) -> int:
        return self.max_path_length

    def step(self, action):
        self.do_simulation(action, self.frame_skip)
        self.steps += 1
        obs = np.concatenate([self.data.qpos, self.data.qvel])
        return obs, 0.0, False, self.steps >= self.counted(), {}

    def reset_model(self):
        self.steps = 0
        return np.concatenate([self.data.qpos, self.data.qvel])


class DecoyLimitEnv(PathLimitEnv):
    """Keeps ``max_path_length`` = 7 but truncates after 9 steps: the attribute is a decoy."""

    def counted(self) -> int:
        return 9


def test_an_envs_own_path_length_is_its_limit_confirmed_by_setting_it():
    env = PathLimitEnv()
    (limit,) = episode_limits(env)
    assert limit.source.endswith("PathLimitEnv.max_path_length")
    assert (limit.steps, limit.confirmed) == (7, True)
    assert env.max_path_length == 7  # put back after the probe
    _, _, _, truncated, _ = [env.reset(seed=0), *(env.step(np.zeros(1)) for _ in range(7))][-1]
    assert truncated


def test_an_attribute_the_env_does_not_truncate_at_is_not_confirmed():
    (limit,) = episode_limits(DecoyLimitEnv())
    assert (limit.steps, limit.confirmed) == (7, False)


def test_a_decoy_limit_the_rollout_outlasts_is_named_and_does_not_decide():
    gym.register("WeakDecoyLimit-v0", entry_point=DecoyLimitEnv)  # no TimeLimit
    try:
        loaded = load("WeakDecoyLimit-v0")
        try:
            report = describe_loaded(loaded, steps=40, sections=("stats", "reward"))
        finally:
            loaded.close()
    finally:
        gym.registry.pop("WeakDecoyLimit-v0")
    assert report.stats.episode_lengths == (9, 9, 9, 9)  # the env's own count, 9
    (limit,) = report.model.options.episode_limits
    assert (limit.steps, limit.confirmed, limit.ended_there, limit.longer) == (7, False, 0, 4)
    assert report.model.options.max_episode_steps is None  # 7 is not the limit; none read is
    assert report.reward.termination.max_episode_steps is None  # the same limit on the page
    assert "4 longer: it does not decide" in describe_markdown(report)


def test_a_time_limit_and_the_envs_own_are_both_named_and_the_smaller_decides():
    env = TimeLimit(PathLimitEnv(), max_episode_steps=5)
    limits = episode_limits(env)
    assert [(x.source.rsplit(".", 1)[-1], x.steps, x.confirmed) for x in limits] == [
        ("_max_episode_steps", 5, True),
        ("max_path_length", 7, True),
    ]
    assert limit_steps(env) == 5


def test_dm_control_episodes_end_at_the_suites_own_time_limit():
    use_package("shimmy")
    loaded = load("dm_control/cartpole-balance-v0")
    try:
        env = loaded.env
        physics = env.unwrapped._env
        expected = 1000  # the suite's 10 s over its 0.01 s control timestep, read below
        assert physics._step_limit == pytest.approx(10 / physics.control_timestep()) == expected
        report = describe_loaded(loaded, steps=2000, sections=("stats",))
    finally:
        loaded.close()
    options = report.model.options
    (limit,) = options.episode_limits
    assert limit.source == "dm_control.rl.control.Environment._step_limit"
    assert (limit.steps, limit.confirmed) == (expected, True)
    assert options.max_episode_steps == expected
    # the rollout measured it: its two 1000-step episodes ended there (none ended earlier)
    assert report.stats.episode_lengths == (expected, expected)
    assert (limit.ended_there, limit.longer) == (2, 0)
    assert "1000 steps (confirmed" in describe_markdown(report)


def test_a_dm_control_composer_task_ends_at_its_time_limit_over_its_control_timestep():
    use_package("shimmy")
    loaded = load("dm_control/CmuHumanoidRunWalls-v0")
    try:
        inner = loaded.env.unwrapped._env
        steps = round(inner._time_limit / inner.control_timestep())
        (limit,) = episode_limits(loaded.env)
    finally:
        loaded.close()
    assert steps == 1000  # 30 s over 0.03 s
    assert limit.source == (
        "dm_control.composer.environment.Environment._time_limit / control_timestep() "
        "(30 s / 0.03 s)"
    )
    assert (limit.steps, limit.confirmed) == (steps, True)
