"""Ring replay buffer of transitions in preallocated float32 arrays, sampled with the run's RNG.

Stores ``(obs, action, reward, next_obs, terminated)``. Only ``terminated`` (the env ended the
episode) is kept as a done flag: a time-limit truncation is not an end of the task, so its
``next_obs`` is bootstrapped like any other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Batch:
    """A sampled mini-batch: column views of a buffer reused by the next ``sample`` of this size."""

    obs: np.ndarray  # (batch x obs_dim)
    actions: np.ndarray  # (batch x act_dim)
    rewards: np.ndarray  # (batch x 1)
    next_obs: np.ndarray  # (batch x obs_dim)
    terminated: np.ndarray  # (batch x 1), 1.0 where the env terminated the episode, else 0.0


class ReplayBuffer:
    """Fixed-capacity ring buffer; once full, each ``add`` overwrites the oldest transition.

    Args:
        capacity: maximum number of transitions kept.
        obs_dim: observation size.
        act_dim: action size.
        dtype: storage dtype.

    Attributes:
        data: all transitions, ``(capacity x 2·obs_dim + act_dim + 2)``.
        obs, actions, rewards, next_obs, terminated: column views of ``data``, shapes
            ``(capacity x obs_dim)``, ``(capacity x act_dim)``, ``(capacity x 1)``,
            ``(capacity x obs_dim)``, ``(capacity x 1)``; rows ``[0, size)`` are valid.
    """

    def __init__(
        self, capacity: int, obs_dim: int, act_dim: int, *, dtype: type[np.floating] = np.float32
    ) -> None:
        if capacity <= 0:
            raise ValueError(f"capacity must be positive, got {capacity}")
        self.capacity = int(capacity)
        self.dtype = np.dtype(dtype)
        # One row per transition, [obs | action | reward | next_obs | terminated], so that sampling
        # is a single np.take; the named fields are column views of it.
        # np.zeros maps pages lazily, so a large capacity costs memory only as it fills.
        edges = np.cumsum([0, obs_dim, act_dim, 1, obs_dim, 1])
        self._columns = [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]
        self.data = np.zeros((self.capacity, int(edges[-1])), dtype=self.dtype)
        self.obs, self.actions, self.rewards, self.next_obs, self.terminated = (
            self.data[:, c] for c in self._columns
        )
        self.pos = 0  # index the next add writes to
        self.size = 0  # number of valid transitions
        self._batches: dict[int, tuple[np.ndarray, Batch]] = {}

    def __len__(self) -> int:
        return self.size

    def add(
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: float,
        next_obs: np.ndarray,
        terminated: bool,
    ) -> None:
        """Store one transition (copied, cast to the storage dtype).

        Args:
            obs: shape ``(obs_dim,)``.
            action: shape ``(act_dim,)``, as the learner sees it (DDPG: in [-1, 1]).
            reward: scalar reward.
            next_obs: shape ``(obs_dim,)``; the real final observation on truncation.
            terminated: whether the env ended the episode at ``next_obs``.
        """
        i = self.pos
        row = self.data[i]
        c_obs, c_act, c_rew, c_next, c_term = self._columns
        row[c_obs] = obs
        row[c_act] = action
        row[c_rew] = reward
        row[c_next] = next_obs
        row[c_term] = 1.0 if terminated else 0.0
        self.pos = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> Batch:
        """Draw ``batch_size`` transitions uniformly, with replacement.

        Args:
            batch_size: number of rows.
            rng: the run's generator.

        Returns:
            A ``Batch`` whose arrays are reused (overwritten) by the next call of the same size.

        Raises:
            ValueError: if the buffer is empty.
        """
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        cached = self._batches.get(batch_size)
        if cached is None:
            rows = np.zeros((batch_size, self.data.shape[1]), dtype=self.dtype)
            cached = (rows, Batch(*(rows[:, c] for c in self._columns)))
            self._batches[batch_size] = cached
        rows, batch = cached
        np.take(self.data, rng.integers(0, self.size, size=batch_size), axis=0, out=rows)
        return batch
