"""A run's env as the agent takes it: Dicts of arrays flattened (and recorded), camera images
refused in one line, goal Dicts kept for DDPG and flattened for the tabular agents; the family's
success rule found; records with and without success."""

from __future__ import annotations

import dataclasses
import json

import gymnasium as gym
import numpy as np
import pytest
from benchtools import make_record
from typer.testing import CliRunner

from mjinspect.agents.common import SuccessRule
from mjinspect.bench.envs import ImageObservation, flatten_observation, prepare_env
from mjinspect.bench.record import Evaluation, RunRecord, SuccessInfo
from mjinspect.bench.summary import final_success_rate, summarize
from tests.conftest import use_package


class _DictEnv(gym.Env):
    """A Dict observation of the given spaces."""

    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self, spaces: dict) -> None:
        self.observation_space = gym.spaces.Dict(spaces)

    def reset(self, *, seed=None, options=None):
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}


@pytest.mark.parametrize(
    ("key", "space"),
    [
        ("pixels", gym.spaces.Box(0, 255, (8, 8, 3), np.uint8)),
        ("camera", gym.spaces.Box(0, 255, (8, 8), np.uint8)),
    ],
)
def test_a_dict_holding_a_camera_image_is_refused_naming_the_key(key, space):
    env = _DictEnv({"state": gym.spaces.Box(-1, 1, (3,)), key: space})
    with pytest.raises(ImageObservation) as caught:
        flatten_observation(env, "Some-v0", keep_goal_dict=True)
    assert str(caught.value).startswith(f"Some-v0: observation key '{key}' is a camera image")
    assert "\n" not in str(caught.value)


def test_dm_control_dict_is_flattened_in_its_key_order_and_the_slices_recorded():
    use_package("shimmy")
    prepared = prepare_env("dm_control/cartpole-swingup-v0", {})
    try:
        assert prepared.success is None  # dm_control is judged by return alone
        flat = prepared.flattening
        assert flat.wrapper == "gymnasium.wrappers.FlattenObservation"
        assert [(k.key, k.shape, k.start, k.stop) for k in flat.keys] == [
            ("position", (3,), 0, 3), ("velocity", (2,), 3, 5)
        ]  # fmt: skip
        obs, _ = prepared.env.reset(seed=0)
        assert obs.shape == (5,)
        raw = prepared.env.unwrapped._env.physics  # noqa: SLF001 - the cart's position is qpos[0]
        assert obs[0] == pytest.approx(raw.data.qpos[0])
        # the evaluation env DDPG makes from the spec is flattened the same way
        again = gym.make(prepared.env.spec)
        assert again.observation_space == prepared.env.observation_space
        again.close()
    finally:
        prepared.env.close()


def test_a_goal_dict_is_kept_for_ddpg_and_flattened_for_tabular_with_its_success_rule():
    use_package("gymnasium_robotics")
    kept = prepare_env("PointMaze_UMaze-v3", {}, keep_goal_dict=True)
    flat = prepare_env("PointMaze_UMaze-v3", {}, keep_goal_dict=False)
    try:
        assert isinstance(kept.env.observation_space, gym.spaces.Dict)
        assert kept.flattening is None
        assert [k.key for k in flat.flattening.keys] == [
            "achieved_goal", "desired_goal", "observation"
        ]  # fmt: skip
        assert flat.env.observation_space.shape == (8,)
        assert kept.success == flat.success == SuccessRule("success", "last")
    finally:
        kept.env.close()
        flat.env.close()


def test_adroit_pen_takes_its_own_step_count():
    use_package("gymnasium_robotics")
    door = prepare_env("AdroitHandDoor-v1", {})
    pen = prepare_env("AdroitHandPen-v1", {})
    try:
        assert door.success == SuccessRule("success", "more_steps_than", 25)
        assert pen.success == SuccessRule("success", "more_steps_than", 20)
        assert door.flattening is None  # a Box already
    finally:
        door.env.close()
        pen.env.close()


def test_a_record_without_success_means_not_measured_and_one_with_it_round_trips():
    plain = make_record(0, {100: [1.0, 2.0]})
    assert plain.success is None and final_success_rate(plain) is None
    assert "success" not in json.dumps(plain.to_json())
    (group,) = summarize([plain])
    assert group.final_success is None
    judged = dataclasses.replace(
        plain,
        success=SuccessInfo("is_success", "last"),
        evaluations=(Evaluation(100, (1.0, 2.0, 3.0, 4.0), (1, 1, 1, 1), (1.0, 0.0, 1.0, 1.0)),),
    )
    again = RunRecord.from_json(json.loads(judged.to_text()))
    assert again == judged
    assert final_success_rate(again) == 0.75
    assert again.evaluations[0].success_rate == 0.75


def test_bench_refuses_a_goal_dict_for_ddpg_without_her_in_one_line(tmp_path):
    """Until DDPG trains goal Dicts with HER, the refusal is one line and exit 2."""
    use_package("gymnasium_robotics")
    from mjinspect.cli import app

    out = CliRunner().invoke(
        app,
        [
            "bench",
            "--algo",
            "ddpg",
            "--env",
            "PointMaze_UMaze-v3",
            "--steps",
            "10",
            "--results",
            str(tmp_path),
        ],  # fmt: skip
    )
    if out.exit_code == 0:
        pytest.skip("DDPG trains goal Dicts here (HER)")
    assert out.exit_code == 2
    assert "Traceback" not in out.output
    assert "a goal Dict (observation, achieved_goal, desired_goal) needs HER" in out.output


class _GoalEnv(_DictEnv):
    def compute_reward(self, achieved_goal, desired_goal, info):
        return -np.ones(np.shape(achieved_goal)[:-1])


def test_a_goal_dict_of_boxes_is_kept_for_ddpg_and_nested_goals_are_flattened():
    box = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    flat_goals = _GoalEnv({"observation": box, "achieved_goal": box, "desired_goal": box})
    kept = flatten_observation(flat_goals, "Goal-v0", keep_goal_dict=True)
    assert kept.env is flat_goals and kept.flattening is None
    # Franka Kitchen's goals are Dicts of their own (one per task): HER cannot take them, so
    # DDPG gets the flattened observation
    nested = gym.spaces.Dict({"microwave": gym.spaces.Box(-1.0, 1.0, (1,), np.float32)})
    kitchen = _GoalEnv({"observation": box, "achieved_goal": nested, "desired_goal": nested})
    flat = flatten_observation(kitchen, "Kitchen-v0", keep_goal_dict=True)
    assert flat.flattening is not None
    assert flat.env.observation_space.shape == (5,)
