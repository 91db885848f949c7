"""The Q tables of the runs trained together, stacked in one float32 array (`Tables`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from mjinspect.agents.tabular.config import TabularConfig
from mjinspect.agents.tabular.discretize import Discretization
from mjinspect.agents.tabular.td import (
    factored_select,
    factored_td_step,
    joint_select,
    joint_td_step,
)


class Tables:
    """Stacked float32 Q tables, joint or factored: run ``i`` owns rows ``i * n_rows …``.

    Args:
        disc: the discretization (its layout gives the shape).
        cfgs: one config per run (``q_init`` fills each run's rows; ``algo`` is shared).
    """

    def __init__(self, disc: Discretization, cfgs: Sequence[TabularConfig]) -> None:
        self.disc = disc
        n = len(cfgs)
        lay, grid = disc.layout, disc.grid
        self.n_rows = lay.n_rows
        self.joint = lay.action_table == "joint"
        shape = (n * lay.n_rows, lay.n_cols) if self.joint else (n * lay.n_rows, grid.dim, grid.k)
        # Written in full now rather than left to lazily zeroed pages: one sequential pass is
        # cheap, while first touches scattered over training cost a page fault each (on the VM
        # where this was measured, 62 instead of 24 µs per lockstep step of 10 HalfCheetah runs).
        self.q = np.empty(shape, dtype=np.float32)
        for i, cfg in enumerate(cfgs):
            self.q[i * lay.n_rows : (i + 1) * lay.n_rows] = cfg.q_init
        self.action_table = grid.joint_table() if self.joint else None
        self.radix = grid.radix
        self.sarsa = cfgs[0].algo == "sarsa"
        self._dims = np.arange(grid.dim)

    def rand_actions(self, rand_buckets: np.ndarray) -> np.ndarray:
        """Random draws in this table's action form: joint index ``(...)`` or buckets."""
        return rand_buckets @ self.radix if self.joint else rand_buckets

    def env_actions(self, actions: np.ndarray) -> np.ndarray:
        """``(n,)`` joint or ``(n x m)`` bucket actions → ``(n x m)`` float64 env actions."""
        if self.joint:
            return self.action_table[actions]
        return self.disc.grid.values[self._dims, actions]

    def greedy_of(self, base: int) -> Callable[[int], np.ndarray]:
        """Row of one run (offset ``base``) → its greedy env action."""
        q, grid = self.q, self.disc.grid
        if self.joint:
            table = self.action_table
            return lambda row: table[int(q[base + row].argmax())]
        dims = self._dims
        return lambda row: grid.values[dims, q[base + row].argmax(axis=1)]

    def select(self, rows: np.ndarray, explore: np.ndarray, rand: np.ndarray) -> np.ndarray:
        """`joint_select` or `factored_select` on these tables."""
        if self.joint:
            return joint_select(self.q, rows, explore, rand)
        return factored_select(self.q, rows, explore, rand)

    @property
    def td_step(self) -> Callable[..., np.ndarray]:
        """`joint_td_step` or `factored_td_step`, whichever fits these tables."""
        return joint_td_step if self.joint else factored_td_step
