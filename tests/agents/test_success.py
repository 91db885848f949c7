"""Success as a metric: `SuccessRule`'s protocols, and DDPG's and the tabular agents' evaluations
recording ``successes`` by the rule they are handed (and None without one)."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

from mjinspect.agents import ddpg, tabular
from mjinspect.agents.common import SuccessRule


@pytest.mark.parametrize(
    ("rule", "flags", "expected"),
    [
        (SuccessRule("is_success", "last"), [1.0, 0.0], 0.0),
        (SuccessRule("is_success", "last"), [0.0, 1.0], 1.0),
        (SuccessRule("success", "any"), [0.0, 1.0, 0.0], 1.0),
        (SuccessRule("success", "any"), [0.0, 0.0, 0.0], 0.0),
        (SuccessRule("success", "more_steps_than", 2), [1.0, 1.0, 0.0], 0.0),
        (SuccessRule("success", "more_steps_than", 2), [1.0, 1.0, 1.0], 1.0),
    ],
)
def test_each_protocol_judges_an_episode_from_its_infos(rule, flags, expected):
    assert rule.episode({rule.key: f} for f in flags) == expected


def test_none_left_is_success_when_no_task_is_left_at_the_last_step():
    rule = SuccessRule("tasks_to_complete", "none_left")
    assert rule.episode([{"tasks_to_complete": ["kettle"]}, {"tasks_to_complete": []}]) == 1.0
    assert rule.episode([{"tasks_to_complete": []}, {"tasks_to_complete": ["kettle"]}]) == 0.0


def test_a_missing_key_is_an_error_not_a_zero():
    with pytest.raises(KeyError, match="info has no 'is_success'"):
        SuccessRule("is_success", "last").value({"success": 1.0})
    with pytest.raises(ValueError, match="unknown success protocol"):
        SuccessRule("x", "sometimes")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="more_steps_than"):
        SuccessRule("x", "more_steps_than")


class _Goal(gym.Env):
    """1-D: the action moves x; info["is_success"] is x > 0.5 after the step. 5 steps."""

    observation_space = gym.spaces.Box(-10.0, 10.0, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x, self.t = 0.0, 0
        return np.array([self.x], np.float32), {}

    def step(self, action):
        self.x += float(action[0])
        self.t += 1
        info = {"is_success": float(self.x > 0.5)}
        return np.array([self.x], np.float32), -abs(1 - self.x), False, self.t >= 5, info


class _Always:
    """An actor that always pushes +1: x ends at 5, a success by the last step."""

    def act(self, obs):
        return np.array([1.0], np.float32)


def test_ddpg_evaluate_records_each_episode_s_success_by_the_rule():
    scale = ddpg.agent.ActionScale(_Goal.action_space)
    env = _Goal()
    last = SuccessRule("is_success", "last")
    point = ddpg.evaluate(_Always(), env, episodes=2, scale=scale, env_steps=7, success=last)
    assert point.successes == [1.0, 1.0]
    unjudged = ddpg.evaluate(_Always(), env, episodes=2, scale=scale, env_steps=7)
    assert unjudged.successes is None
    assert unjudged.returns == point.returns


def test_ddpg_train_hands_the_rule_to_its_evaluations():
    cfg = dataclasses.replace(
        ddpg.PRESETS["default"], learning_starts=5, batch_size=4, eval_episodes=3, eval_interval=10
    )
    rule = SuccessRule("is_success", "any")
    result = ddpg.train(_Goal(), cfg, seed=0, steps=20, success=rule)
    assert [len(p.successes) for p in result.evals] == [3, 3]
    assert all(s in (0.0, 1.0) for p in result.evals for s in p.successes)
    plain = ddpg.train(_Goal(), cfg, seed=0, steps=20)
    assert all(p.successes is None for p in plain.evals)
    assert [p.returns for p in plain.evals] == [p.returns for p in result.evals]


@pytest.mark.parametrize("lockstep", [False, True])
def test_tabular_runs_record_training_and_evaluation_success(lockstep):
    cfg = dataclasses.replace(tabular.PRESETS["default"], eval_episodes=2, stats_steps=50)
    rule = SuccessRule("is_success", "last")
    if lockstep:
        envs = [gym.wrappers.TimeLimit(_Goal(), 5) for _ in range(2)]
        results = tabular.train_lockstep(envs, [cfg, cfg], [0, 1], episodes=4, success=rule)
    else:
        results = [tabular.train(gym.wrappers.TimeLimit(_Goal(), 5), cfg, seed=0, episodes=4,
                                 success=rule)]  # fmt: skip
    for result in results:
        assert len(result.episodes) == 4
        assert all(e.success in (0.0, 1.0) for e in result.episodes)
        assert len(result.evals[-1].successes) == 2
    plain = tabular.train(gym.wrappers.TimeLimit(_Goal(), 5), cfg, seed=0, episodes=4)
    assert all(e.success is None for e in plain.episodes)
    assert plain.evals[-1].successes is None
