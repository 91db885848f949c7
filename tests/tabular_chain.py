"""A tiny chain env with its exact Q*, and the config and stats to train tabular agents on it.

Shared by the tabular and the lockstep tests.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium.spaces import Box

from mjinspect.agents import tabular
from mjinspect.introspect.report import RolloutStats


class Chain(gym.Env):
    """States 0 … n-1 on a line, start at 0; action > 0.5 moves right, else left (not below 0).

    Every step pays -0.1 except the one reaching n-1, which pays +1 and terminates.
    """

    def __init__(self, n: int = 5) -> None:
        self.n = n
        self.observation_space = Box(0.0, n - 1.0, shape=(1,), dtype=np.float64)
        self.action_space = Box(-0.5, 1.5, shape=(1,), dtype=np.float64)  # k_act=2 → 0 and 1
        self.s = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.s = 0
        return np.array([0.0]), {}

    def step(self, action):
        self.s = self.s + 1 if float(action[0]) > 0.5 else max(self.s - 1, 0)
        done = self.s == self.n - 1
        reward = 1.0 if done else -0.1
        return np.array([float(self.s)]), reward, done, False, {"reward_step": reward}

    def exact(self, gamma: float) -> np.ndarray:
        """Q* of the non-terminal states (n-1 x 2) by value iteration."""
        q = np.zeros((self.n, 2))
        for _ in range(1000):
            v = q.max(axis=1)
            v[self.n - 1] = 0.0  # terminal
            new = np.zeros_like(q)
            for s in range(self.n - 1):
                for a, s2 in ((0, max(s - 1, 0)), (1, s + 1)):
                    r = 1.0 if s2 == self.n - 1 else -0.1
                    new[s, a] = r + gamma * v[s2]
            q = new
        return q[: self.n - 1]


def chain_stats(n: int) -> RolloutStats:
    return RolloutStats(
        steps=0,
        seed=0,
        mean=((n - 1) / 2,),
        std=(1.0,),
        min=(0.0,),
        max=(n - 1.0,),
        episode_lengths=(),
        episode_returns=(),
        steps_per_second=0.0,
    )


def chain_cfg(**kw) -> tabular.TabularConfig:
    base = dict(
        k_obs=5,
        obs_bounds="minmax",
        alpha=0.5,
        gamma=0.9,
        epsilon_schedule="constant",
        epsilon_start=1.0,
        epsilon_min=0.0,
        eval_interval=0,
        eval_episodes=1,
    )
    return tabular.TabularConfig(**{**base, **kw})


def timed(env: gym.Env, steps: int = 50) -> gym.Env:
    return gym.wrappers.TimeLimit(env, max_episode_steps=steps)
