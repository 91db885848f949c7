"""`mjinspect.introspect.constructor`: an env's constructor kwargs in use, and its time limit."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import TimeLimit

from mjinspect.introspect.constructor import (
    constructor_arguments,
    constructor_kwargs,
    max_episode_steps,
    plain,
    task_classes,
)


def _make(env_id: str, **kwargs) -> gym.Env:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kwargs)


def test_values_in_use_not_the_defaults():
    kw = constructor_kwargs(_make("Hopper-v5", ctrl_cost_weight=0.5, healthy_z_range=(0.5, 9.0)))
    assert kw["ctrl_cost_weight"] == 0.5
    assert tuple(kw["healthy_z_range"]) == (0.5, 9.0)
    assert kw["forward_reward_weight"] == 1.0  # the default, read from the instance
    assert "frame_skip" in kw and "xml_file" in kw


def test_each_argument_names_the_attribute_that_stores_it():
    env = _make("Ant-v5")
    args = constructor_arguments(env)
    inner = env.unwrapped
    for kw in args.values():
        if kw.attribute is not None:
            assert vars(inner)[kw.attribute] is kw.value
    assert args["ctrl_cost_weight"].attribute == "_ctrl_cost_weight"


def test_plain_values_are_json_ready():
    assert plain(np.float32(0.5)) == 0.5 and type(plain(np.float32(0.5))) is float
    assert plain(np.arange(3)) == [0, 1, 2]
    assert plain((np.int64(1), [np.float64(2.0)])) == (1, [2.0])


def test_time_limit_from_the_spec_or_the_wrapper():
    assert max_episode_steps(_make("Hopper-v5")) == 1000
    assert max_episode_steps(_make("Hopper-v5", max_episode_steps=77)) == 77
    bare = _make("Hopper-v5").unwrapped
    assert max_episode_steps(TimeLimit(bare, max_episode_steps=12)) == 12


def test_the_tasks_own_classes_not_the_frameworks():
    assert [c.__name__ for c in task_classes(_make("Reacher-v5").unwrapped)] == ["ReacherEnv"]
    # any env: CartPole's own parameters (render_mode, sutton_barto_reward)
    assert set(constructor_kwargs(gym.make("CartPole-v1"))) == {
        "render_mode",
        "sutton_barto_reward",
    }


def test_objects_among_the_kwargs_are_named_by_type():
    assert plain({"env": object(), "w": np.float32(0.5), "v": np.arange(2)}) == {
        "env": "<object>",
        "w": 0.5,
        "v": [0, 1],
    }
