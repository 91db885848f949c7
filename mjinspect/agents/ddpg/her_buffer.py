"""Hindsight experience replay: a buffer of whole episodes whose goals are relabelled when sampled.

`EpisodeReplay` stores each finished episode's transitions in one preallocated float32 array, a
row per transition: ``[obs | achieved_goal | next_obs | next_achieved_goal | desired_goal |
action | terminated | episode start | step in episode | episode length | valid]``. Sampling draws
transitions uniformly from the stored episodes and relabels each, with probability
``future_p = 1 − 1/(1 + k)``, with the *future* strategy (Andrychowicz et al. 2017, Sec. 4.5): the
goal becomes the ``next_achieved_goal`` of a step ``t'`` drawn uniformly from ``[t, T − 1]`` of
the same episode, i.e. what was achieved after a later or the same step, as baselines'
``her/her_sampler.py`` (``future_offset``) and stable-baselines3's ``HerReplayBuffer`` both do.
Every sampled transition's reward is then recomputed from its ``next_achieved_goal`` and its
(possibly new) goal with the env's vectorised ``compute_reward``.

The in-progress episode is not in the buffer: it is added whole at its end, so every stored
transition has its episode's future. When an episode would overwrite older ones (the ring is
full), the episodes it overwrites become invalid as a whole and are no longer sampled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mjinspect.agents.ddpg.config import RelabelSplit
from mjinspect.agents.ddpg.goalenv import GoalSpaces


@dataclass(frozen=True)
class GoalSample:
    """Sampled, relabelled transitions: arrays reused by the next ``sample`` of the same size.

    Attributes:
        obs, next_obs: ``(n x obs_dim)``.
        achieved, next_achieved: the achieved goals at ``obs`` and ``next_obs``, ``(n x goal_dim)``.
        goals: the desired goal after relabelling, ``(n x goal_dim)``.
        actions: ``(n x act_dim)``.
        rewards: ``compute_reward(next_achieved, goals)``, ``(n x 1)``.
        terminated: ``(n x 1)``.
        rows: the sampled rows of the buffer, ``(n,)``.
        relabelled: where the goal was replaced, ``(n,)`` bool.
        future_rows: the rows whose ``next_achieved`` became the goal (``rows`` where not
            relabelled), ``(n,)``.
    """

    obs: np.ndarray
    next_obs: np.ndarray
    achieved: np.ndarray
    next_achieved: np.ndarray
    goals: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    rows: np.ndarray
    relabelled: np.ndarray
    future_rows: np.ndarray


class EpisodeReplay:
    """Ring buffer of whole episodes with *future* goal relabelling.

    Args:
        capacity: transitions kept.
        spaces: the goal env's sizes and reward function.
        act_dim: action size.
        n_sampled_goal: k; a sampled transition is relabelled with probability ``1 − 1/(1 + k)``.
        split: ``"random"``: each sampled transition is relabelled with that probability, as
            baselines' ``her_sampler.py`` does; ``"fixed"``: the first ``int(future_p · n)`` rows
            of a batch of ``n`` are, as stable-baselines3 2.x's ``HerReplayBuffer.sample``
            (``nb_virtual = int(self.her_ratio * batch_size)``).

    Attributes:
        data: ``(capacity x width)`` float32, a row per transition (see the module docstring);
            the episode start, step and length columns hold integers exactly (capacity < 2²⁴).
        pos: the row the next episode starts at.
        size: rows written so far, at most ``capacity`` (some may be invalid).
    """

    def __init__(
        self,
        capacity: int,
        spaces: GoalSpaces,
        act_dim: int,
        *,
        n_sampled_goal: int,
        split: RelabelSplit = "random",
    ) -> None:
        self.split = split
        if capacity <= 0 or capacity >= 2**24:
            raise ValueError(f"capacity must be in [1, 2**24), got {capacity}")
        self.capacity = int(capacity)
        self.spaces = spaces
        self.future_p = 1.0 - 1.0 / (1.0 + n_sampled_goal)
        o, g, a = spaces.obs_dim, spaces.goal_dim, int(act_dim)
        widths = {"obs": o, "ag": g, "next_obs": o, "next_ag": g, "goal": g, "action": a}
        widths.update({"terminated": 1, "start": 1, "t": 1, "length": 1, "valid": 1})
        edges = np.cumsum([0, *widths.values()])
        self.columns = {
            name: slice(int(lo), int(hi))
            for name, lo, hi in zip(widths, edges[:-1], edges[1:], strict=True)
        }
        self.data = np.zeros((self.capacity, int(edges[-1])), dtype=np.float32)
        self.pos = 0
        self.size = 0
        self.last_episode = slice(0, 0)  # the rows of the episode added last
        self.episodes_added = 0
        self._valid = np.zeros(0, dtype=np.int64)
        self._valid_key: tuple[int, int, int] = (0, 0, 0)
        self._samples: dict[int, tuple[np.ndarray, GoalSample]] = {}

    def column(self, name: str) -> np.ndarray:
        """The column view ``name`` of ``data`` (``(capacity x width)``)."""
        return self.data[:, self.columns[name]]

    def __len__(self) -> int:
        return self.size

    @property
    def n_valid(self) -> int:
        """Transitions that may be sampled."""
        return int(self.valid_rows().size)

    def valid_rows(self) -> np.ndarray:
        """The rows that may be sampled, ascending; found again only after the buffer changed
        (an episode added, or ``data``, ``pos`` and ``size`` restored from a checkpoint)."""
        key = (self.size, self.pos, self.episodes_added)
        if self._valid_key != key:
            self._valid = np.flatnonzero(self.column("valid")[: self.size, 0])
            self._valid_key = key
        return self._valid

    def add_episode(
        self,
        obs: np.ndarray,
        achieved: np.ndarray,
        goals: np.ndarray,
        actions: np.ndarray,
        terminated: np.ndarray,
    ) -> None:
        """Store one finished episode of ``T`` steps.

        Args:
            obs: ``(T + 1 x obs_dim)``, the observations before each step and after the last.
            achieved: ``(T + 1 x goal_dim)``, the achieved goals at those observations.
            goals: ``(T x goal_dim)``, the desired goal at each step.
            actions: ``(T x act_dim)``, as the learner sees them ([-1, 1]).
            terminated: ``(T,)``, whether the env terminated at each step.

        Raises:
            ValueError: the episode is empty or longer than the buffer.
        """
        n = actions.shape[0]
        if n == 0 or n > self.capacity:
            raise ValueError(f"an episode must have 1 to {self.capacity} steps, got {n}")
        start = self.pos if self.pos + n <= self.capacity else 0
        rows = np.arange(start, start + n)
        self._invalidate(rows)
        block = self.data[start : start + n]
        c = self.columns
        block[:, c["obs"]] = obs[:-1]
        block[:, c["next_obs"]] = obs[1:]
        block[:, c["ag"]] = achieved[:-1]
        block[:, c["next_ag"]] = achieved[1:]
        block[:, c["goal"]] = goals
        block[:, c["action"]] = actions
        block[:, c["terminated"]] = np.asarray(terminated, dtype=np.float32).reshape(n, 1)
        block[:, c["start"]] = start
        block[:, c["t"]] = np.arange(n, dtype=np.float32).reshape(n, 1)
        block[:, c["length"]] = n
        block[:, c["valid"]] = 1.0
        self.pos = (start + n) % self.capacity
        self.size = max(self.size, start + n)
        self.last_episode = slice(start, start + n)
        self.episodes_added += 1

    def _invalidate(self, rows: np.ndarray) -> None:
        """Mark invalid every stored episode with a row in ``rows`` (about to be overwritten)."""
        rows = rows[rows < self.size]
        if rows.size == 0:
            return
        starts = np.unique(self.column("start")[rows, 0].astype(np.int64))
        lengths = self.column("length")[starts, 0].astype(np.int64)
        valid = self.column("valid")
        for s, n in zip(starts, lengths, strict=True):
            valid[s : s + n] = 0.0

    def sample(
        self, batch_size: int, rng: np.random.Generator, *, within: slice | None = None
    ) -> GoalSample:
        """Draw ``batch_size`` valid transitions uniformly (with replacement) and relabel them.

        Draws from ``rng`` in this order: the rows, then whether each is relabelled (one uniform
        per row; none with the ``"fixed"`` split), then each row's future step (one integer per
        row).

        Args:
            batch_size: rows to draw.
            rng: the run's generator.
            within: draw from these rows only (one episode's, for the normaliser's update).

        Raises:
            ValueError: if no episode is stored.
        """
        valid = self.valid_rows() if within is None else np.arange(self.size)[within]
        if valid.size == 0:
            raise ValueError("cannot sample from an empty episode buffer")
        rows = valid[rng.integers(0, valid.size, size=batch_size)]
        if self.split == "fixed":
            relabelled = np.arange(batch_size) < int(self.future_p * batch_size)
        else:
            relabelled = rng.random(batch_size) < self.future_p
        t = self.column("t")[rows, 0].astype(np.int64)
        length = self.column("length")[rows, 0].astype(np.int64)
        start = self.column("start")[rows, 0].astype(np.int64)
        future_t = rng.integers(t, length)  # uniform in [t, T - 1]
        future_rows = np.where(relabelled, start + future_t, rows)
        return self._fill(batch_size, rows, relabelled, future_rows)

    def _fill(
        self, n: int, rows: np.ndarray, relabelled: np.ndarray, future_rows: np.ndarray
    ) -> GoalSample:
        cached = self._samples.get(n)
        if cached is None:
            table = np.zeros((n, self.data.shape[1]), dtype=np.float32)
            c = self.columns
            sample = GoalSample(
                obs=table[:, c["obs"]],
                next_obs=table[:, c["next_obs"]],
                achieved=table[:, c["ag"]],
                next_achieved=table[:, c["next_ag"]],
                goals=table[:, c["goal"]],
                actions=table[:, c["action"]],
                rewards=table[:, c["valid"]],  # the valid column, all 1, holds the reward
                terminated=table[:, c["terminated"]],
                rows=np.zeros(n, dtype=np.int64),
                relabelled=np.zeros(n, dtype=bool),
                future_rows=np.zeros(n, dtype=np.int64),
            )
            cached = (table, sample)
            self._samples[n] = cached
        table, sample = cached
        np.take(self.data, rows, axis=0, out=table)
        goal_cols = self.columns["goal"]
        future_goals = self.column("next_ag")[future_rows]
        table[:, goal_cols] = np.where(relabelled[:, None], future_goals, table[:, goal_cols])
        sample.rewards[:, 0] = self.spaces.rewards(sample.next_achieved, sample.goals)
        sample.rows[:], sample.relabelled[:], sample.future_rows[:] = rows, relabelled, future_rows
        return sample
