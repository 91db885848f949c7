"""What makes an env a goal env for HER, and what its observation Dict holds.

A goal env (Gymnasium-Robotics' ``GoalEnv``: Fetch, Shadow Hand, the Maze envs) observes a
``Dict`` with ``observation``, ``achieved_goal`` and ``desired_goal``, 1-D Boxes, and its
unwrapped env computes the reward of any achieved and desired goals, vectorised over rows:
``compute_reward(achieved_goal, desired_goal, info)`` (Gymnasium-Robotics ``core.py``). Its
success is ``info["is_success"]`` (Fetch, Hand) or ``info["success"]`` (Maze, Meta-World).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np

GOAL_KEYS: tuple[str, str, str] = ("observation", "achieved_goal", "desired_goal")
SUCCESS_KEYS: tuple[str, str] = ("is_success", "success")

RewardFn = Callable[[np.ndarray, np.ndarray, Any], Any]


def is_goal_env(env: gymnasium.Env) -> bool:
    """Whether ``env`` observes a Dict of 1-D Boxes with the three `GOAL_KEYS` and its unwrapped
    env has a callable ``compute_reward``."""
    space = env.observation_space
    if not isinstance(space, gymnasium.spaces.Dict):
        return False
    for key in GOAL_KEYS:
        sub = space.spaces.get(key)
        if not isinstance(sub, gymnasium.spaces.Box) or len(sub.shape) != 1:
            return False
    return callable(getattr(env.unwrapped, "compute_reward", None))


def success_of(info: Mapping[str, Any]) -> float | None:
    """The step's success as 0.0/1.0 from the first of `SUCCESS_KEYS` the info holds, else None."""
    for key in SUCCESS_KEYS:
        if key in info:
            return float(info[key])
    return None


@dataclass(frozen=True)
class GoalSpaces:
    """The sizes of a goal env's observation and goal, and its reward function.

    Attributes:
        obs_dim: size of ``observation``.
        goal_dim: size of ``achieved_goal`` (and of ``desired_goal``).
        compute_reward: the unwrapped env's ``compute_reward``.
    """

    obs_dim: int
    goal_dim: int
    compute_reward: RewardFn

    @classmethod
    def of(cls, env: gymnasium.Env) -> GoalSpaces:
        """The spaces of goal env ``env``.

        Raises:
            ValueError: ``env`` is not a goal env (`is_goal_env`), or its two goals differ in size.
        """
        if not is_goal_env(env):
            raise ValueError(
                "HER needs a Dict observation of 1-D Boxes with keys observation, achieved_goal "
                f"and desired_goal, and env.unwrapped.compute_reward; got {env.observation_space}"
            )
        spaces = env.observation_space.spaces
        goal_dim = spaces["achieved_goal"].shape[0]
        if spaces["desired_goal"].shape[0] != goal_dim:
            raise ValueError(
                f"HER needs achieved_goal and desired_goal of one size, got {goal_dim} and "
                f"{spaces['desired_goal'].shape[0]}"
            )
        return cls(spaces["observation"].shape[0], goal_dim, env.unwrapped.compute_reward)

    def rewards(self, achieved: np.ndarray, desired: np.ndarray) -> np.ndarray:
        """``compute_reward(achieved, desired, {})`` over rows, as float32, shape ``(n,)``.

        The info argument is an empty dict: the Fetch, Hand and Maze rewards read only the goals
        (Gymnasium-Robotics' ``fetch.py``, ``hand/reach.py``, ``maze/maze_v4.py``).
        """
        out = self.compute_reward(achieved, desired, {})
        return np.asarray(out, dtype=np.float32).reshape(achieved.shape[0])

    def reward_range(self, achieved: np.ndarray) -> tuple[float, float]:
        """The rewards of reaching and of missing a goal, lowest first: ``compute_reward`` of
        ``achieved`` against itself and against itself moved by 1e3 in every entry."""
        rows = np.asarray(achieved, dtype=np.float64).reshape(1, -1)
        reach = float(self.rewards(rows, rows)[0])
        miss = float(self.rewards(rows, rows + 1e3)[0])
        return min(reach, miss), max(reach, miss)
