"""`mjinspect.introspect.source`: the source text of an env's observation, step, reset and reward code."""

from __future__ import annotations

import warnings

import gymnasium as gym

from mjinspect.introspect.source import env_source


def test_source_follows_reward_code() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make("Humanoid-v5")
    source = env_source(env)
    assert {"_get_obs", "step", "reset_model", "_get_rew", "control_cost", "contact_cost"} <= set(
        source
    )
    assert {"healthy_reward", "is_healthy", "mass_center"} <= set(source)
    assert "render" not in source and "close" not in source
    for name, text in source.items():
        assert f"def {name}(" in text


def test_any_env_has_its_own_classes_followed() -> None:
    sources = env_source(gym.make("CartPole-v1"))
    assert "step" in sources and "def step(" in sources["step"]
