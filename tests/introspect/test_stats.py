"""Tests of mjinspect.introspect.rollout: seeded random-policy rollout statistics."""

from __future__ import annotations

import dataclasses
import warnings

import gymnasium as gym
import numpy as np
import pytest

from mjinspect.introspect.rollout import (
    episode_bounds,
    is_real_scalar,
    random_actions,
    random_policy_return,
    random_rollout,
    rollout_stats,
)


def _make(env_id: str, **kwargs) -> gym.Env:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return gym.make(env_id, **kwargs)


def _without_speed(stats) -> dict:
    return {**dataclasses.asdict(stats), "steps_per_second": None}


def test_same_seed_same_numbers_other_seed_other_numbers() -> None:
    env = _make("Hopper-v5")
    a = rollout_stats(env, steps=400, seed=3)
    b = rollout_stats(_make("Hopper-v5"), steps=400, seed=3)
    assert _without_speed(a) == _without_speed(b)
    c = rollout_stats(env, steps=400, seed=4)
    assert c.mean != a.mean and c.episode_returns != a.episode_returns


@pytest.mark.parametrize("env_id", ["HalfCheetah-v5", "Hopper-v4", "Reacher-v5"])
def test_shapes_and_order(env_id: str) -> None:
    env = _make(env_id)
    stats = rollout_stats(env, steps=300, seed=0)
    n = env.observation_space.shape[0]
    assert stats.steps == 300 and stats.seed == 0
    assert len(stats.mean) == len(stats.std) == len(stats.min) == len(stats.max) == n
    lo, mean, hi = np.array(stats.min), np.array(stats.mean), np.array(stats.max)
    assert np.all(lo <= mean) and np.all(mean <= hi)
    assert np.all(np.array(stats.std) >= 0)
    assert stats.steps_per_second > 0
    assert len(stats.episode_lengths) == len(stats.episode_returns)
    assert sum(stats.episode_lengths) <= 300
    assert all(1 <= n_ <= env.spec.max_episode_steps for n_ in stats.episode_lengths)


def test_matches_a_plain_loop() -> None:
    # The documented policy, written out naively: uniform actions from default_rng(seed), reset
    # on terminated or truncated, statistics over reset and step observations.
    env = _make("Hopper-v5")
    steps, seed = 250, 5
    stats = rollout_stats(env, steps=steps, seed=seed)
    rng = np.random.default_rng(seed)
    space = env.action_space
    actions = rng.uniform(space.low, space.high, size=(steps, space.shape[0])).astype(space.dtype)
    obs, _ = env.reset(seed=seed)
    seen, lengths, returns = [obs], [], []
    length, total = 0, 0.0
    for t in range(steps):
        obs, reward, terminated, truncated, _ = env.step(actions[t])
        seen.append(obs)
        length, total = length + 1, total + reward
        if terminated or truncated:
            lengths.append(length)
            returns.append(total)
            length, total = 0, 0.0
            if t < steps - 1:
                seen.append(env.reset()[0])
    seen = np.array(seen)
    assert stats.episode_lengths == tuple(lengths)
    np.testing.assert_allclose(stats.episode_returns, returns, rtol=1e-12)
    np.testing.assert_allclose(stats.mean, seen.mean(axis=0), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(stats.std, seen.std(axis=0), rtol=1e-9, atol=1e-12)
    assert stats.min == tuple(seen.min(axis=0)) and stats.max == tuple(seen.max(axis=0))


def test_dead_dimensions_show_as_min_equals_max() -> None:
    # Humanoid-v4 keeps the world body's cinert/cvel/cfrc_ext rows: always zero.
    stats = rollout_stats(_make("Humanoid-v4"), steps=60, seed=0)
    dead = np.flatnonzero(np.array(stats.min) == np.array(stats.max))
    assert dead.size >= 10
    assert np.all(np.array(stats.std)[dead] == 0)
    assert np.all(np.array(stats.mean)[dead] == np.array(stats.min)[dead])


def test_random_policy_return() -> None:
    stats = rollout_stats(_make("InvertedPendulum-v5"), steps=300, seed=0)
    summary = random_policy_return(stats)
    returns = np.array(stats.episode_returns)
    assert summary is not None and returns.size > 1
    assert summary.mean == pytest.approx(returns.mean())
    assert summary.std == pytest.approx(returns.std())
    assert (summary.min, summary.max) == (returns.min(), returns.max())
    assert random_policy_return(rollout_stats(_make("HalfCheetah-v5"), steps=20)) is None


def test_rollout_records_info_and_non_box_fallback() -> None:
    data = random_rollout(_make("HalfCheetah-v5"), steps=30, seed=0, record_info=True)
    assert "reward_ctrl" in data.info_keys and data.info_values.shape == (30, len(data.info_keys))
    # A discrete action space falls back to the seeded action_space.sample().
    env = gym.make("CartPole-v1")
    assert random_actions(env, 5, np.random.default_rng(0)) is None
    a = rollout_stats(env, steps=200, seed=1)
    b = rollout_stats(gym.make("CartPole-v1"), steps=200, seed=1)
    assert _without_speed(a) == _without_speed(b)


def test_episode_bounds() -> None:
    done = np.array([False, True, False, False, True, False])
    starts, lengths = episode_bounds(done)
    assert starts.tolist() == [0, 2] and lengths.tolist() == [2, 3]
    starts, lengths = episode_bounds(np.zeros(4, dtype=bool))
    assert starts.size == 0 and lengths.size == 0


def test_steps_checked() -> None:
    with pytest.raises(ValueError, match="steps"):
        rollout_stats(_make("InvertedPendulum-v5"), steps=0)


# --------------------------------------------------------------------------- Dict observations


class _NestedDictEnv(gym.Env):
    """A nested Dict observation whose returned dicts list their keys in another order than the
    space: the space (Gymnasium sorts a plain dict's keys) holds ``a/c`` (3,), ``a/d`` (1,),
    ``b`` (2,); the env returns ``b`` first and ``d`` before ``c``."""

    def __init__(self) -> None:
        self.observation_space = gym.spaces.Dict(
            {
                "b": gym.spaces.Box(-10, 10, shape=(2,)),
                "a": gym.spaces.Dict(
                    {
                        "d": gym.spaces.Box(-200, 200, shape=(1,)),
                        "c": gym.spaces.Box(-200, 200, shape=(3,)),
                    }
                ),
            }
        )
        self.action_space = gym.spaces.Box(-1, 1, shape=(1,))
        self._t = 0

    def _obs(self) -> dict:
        t = float(self._t)
        return {
            "b": np.array([t, -t]),
            "a": {"d": np.array([100 + t]), "c": np.array([10 + t, 20 + t, 30 + t])},
        }

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._t = 0
        return self._obs(), {}

    def step(self, action):
        self._t += 1
        return self._obs(), float(action[0]), False, self._t >= 4, {}


def test_dict_observation_flattened_in_space_order() -> None:
    env = _NestedDictEnv()
    assert list(env.observation_space.spaces) == ["a", "b"]
    stats = rollout_stats(env, steps=8, seed=0)
    assert stats.key == ("a/c", "a/c", "a/c", "a/d", "b", "b")
    assert stats.key_index == (0, 1, 2, 0, 0, 1)
    # two episodes of 4 steps: t = 0..4 twice, each reset observation included
    t = np.array([0, 1, 2, 3, 4, 0, 1, 2, 3, 4], dtype=np.float64)
    seen = np.column_stack((10 + t, 20 + t, 30 + t, 100 + t, t, -t))
    np.testing.assert_allclose(stats.mean, seen.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(stats.std, seen.std(axis=0), rtol=1e-12)
    assert stats.min == tuple(seen.min(axis=0)) and stats.max == tuple(seen.max(axis=0))
    assert stats.episode_lengths == (4, 4)


def test_box_statistics_name_no_keys() -> None:
    stats = rollout_stats(_make("Reacher-v5"), steps=20, seed=0)
    assert stats.key == () and stats.key_index == ()


def test_dict_with_a_non_box_leaf_says_which_key() -> None:
    env = _NestedDictEnv()
    env.observation_space = gym.spaces.Dict({"n": gym.spaces.Discrete(3)})
    with pytest.raises(TypeError, match="key 'n' is a Discrete space"):
        rollout_stats(env, steps=3, seed=0)


def test_real_scalars_are_numbers_not_labels() -> None:
    import enum

    class StepType(enum.IntEnum):  # dm_env's, as shimmy puts it in info
        FIRST = 0
        MID = 1

    assert is_real_scalar(1.5) and is_real_scalar(np.float32(2.0)) and is_real_scalar(3)
    assert not any(map(is_real_scalar, [True, np.bool_(False), StepType.MID, np.zeros(2)]))


class _FailsAtStep(_NestedDictEnv):
    """Raises in its sixth step since construction, as env code can (a simulation that went
    unstable)."""

    steps_made = 0

    def step(self, action):
        if self.steps_made == 5:
            raise RuntimeError("simulation unstable")
        self.steps_made += 1
        return super().step(action)


def test_env_that_raises_keeps_the_steps_made() -> None:
    env = _FailsAtStep()
    stats = rollout_stats(env, steps=10, seed=0)
    # 5 steps made: an episode of 4 (truncated, then reset) and one more
    assert stats.steps == 5 and stats.episode_lengths == (4,)
    assert stats.stopped == "the env raised RuntimeError after 5 of 10 steps: simulation unstable"
    assert stats.max[-2] == 4.0 and stats.min[-2] == 0.0  # b[0]: t of each observation seen
    assert len(stats.mean) == 6
    with pytest.raises(RuntimeError, match="unstable"):  # nothing made: nothing to report
        random_rollout(env, steps=3, seed=0)


class _Holder:
    def __init__(self, stats) -> None:
        self.stats = stats


def test_markdown_names_keys_only_for_a_dict() -> None:
    from mjinspect.render.markdown import render

    box = render("partials/stats.md.j2", r=_Holder(rollout_stats(_make("Reacher-v5"), steps=5)))
    assert "env steps per second" in box and ".\n\n| index | mean | std | min | max |\n" in box
    text = render("partials/stats.md.j2", r=_Holder(rollout_stats(_NestedDictEnv(), steps=4)))
    assert "| index | key | index in key | mean | std | min | max |" in text
    assert "| 4 | b | 0 |" in text and "| 3 | a/d | 0 |" in text
    stopped = render("partials/stats.md.j2", r=_Holder(rollout_stats(_FailsAtStep(), steps=9)))
    assert "The rollout stopped early: the env raised RuntimeError after 5 of 9 steps" in stopped
