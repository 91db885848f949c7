"""A tiny goal env for the HER tests: a point in 2-D that must reach a goal, in pure numpy."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


class PointGoalEnv(gym.Env):
    """A point in [-1, 1]² moved by ``0.2 · action`` per step (clipped to the square) toward a
    goal drawn uniformly in the square; sparse reward −1, 0 within ``threshold`` of the goal
    (Fetch's convention, Gymnasium-Robotics ``fetch.py``); 20 steps per episode by its TimeLimit.

    Observation: a Dict of ``observation`` (the position and the last action, 4), ``achieved_goal``
    (the position, 2) and ``desired_goal`` (2); ``compute_reward`` is vectorised over rows.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, threshold: float = 0.1) -> None:
        self.threshold = threshold
        box = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float64)
        self.observation_space = gym.spaces.Dict(
            {
                "observation": gym.spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float64),
                "achieved_goal": box,
                "desired_goal": box,
            }
        )
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.pos = np.zeros(2)
        self.goal = np.zeros(2)
        self.last = np.zeros(2)

    def _obs(self) -> dict[str, np.ndarray]:
        return {
            "observation": np.concatenate([self.pos, self.last]),
            "achieved_goal": self.pos.copy(),
            "desired_goal": self.goal.copy(),
        }

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> np.ndarray:
        d = np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)
        return -(d > self.threshold).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        super().reset(seed=seed)
        self.pos = self.np_random.uniform(-1.0, 1.0, size=2)
        self.goal = self.np_random.uniform(-1.0, 1.0, size=2)
        self.last = np.zeros(2)
        return self._obs(), {}

    def step(self, action: Any) -> Any:
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        self.pos = np.clip(self.pos + 0.2 * a, -1.0, 1.0)
        self.last = a
        reward = float(self.compute_reward(self.pos, self.goal, None))
        return self._obs(), reward, False, False, {"is_success": float(reward == 0.0)}


ENV_ID = "mjinspect-test/PointGoal-v0"


def make_point_goal() -> gym.Env:
    """The registered `PointGoalEnv` with its 20-step TimeLimit (registered on first use)."""
    if ENV_ID not in gym.registry:
        gym.register(ENV_ID, entry_point=PointGoalEnv, max_episode_steps=20)
    return gym.make(ENV_ID)
