"""Several tabular runs of one env and algorithm, trained together (seeds and grid points of a
sweep): `Lockstep` and `train_lockstep`.

The group's runs step in lockstep on the batch loop (`mjinspect.agents.tabular.batch`); a group
of one run with a joint action table takes the scalar loop (`mjinspect.agents.tabular.scalar`).
Both give a run the same tables and record.

The runs of one group share the env id, the algorithm and everything that shapes the tables
(`group_key`); they may differ in `LOCKSTEP_FIELDS`. Each keeps its own generator, so a run's
numbers do not depend on which runs share its group (see `mjinspect.agents.tabular`).
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import Env

from mjinspect.agents.common import SuccessRule, TrainResult
from mjinspect.agents.tabular.batch import BatchLoop, LockstepHook
from mjinspect.agents.tabular.config import TabularConfig
from mjinspect.agents.tabular.discretize import (
    ObsStats,
    TableTooLarge,
    discretization,
    format_bytes,
)
from mjinspect.agents.tabular.run import RunState, check_budget, longest_episode
from mjinspect.agents.tabular.scalar import scalar_loop
from mjinspect.agents.tabular.tables import Tables
from mjinspect.introspect.report import RolloutStats

# Config fields that may differ between the runs of one lockstep group.
LOCKSTEP_FIELDS: frozenset[str] = frozenset(
    {
        "alpha",
        "gamma",
        "epsilon_schedule",
        "epsilon_start",
        "epsilon_min",
        "epsilon_divisor",
        "q_init",
        "eval_interval",
        "eval_episodes",
    }
)


def group_key(cfg: TabularConfig) -> tuple[Any, ...]:
    """Config values that all runs of one lockstep group must share."""
    return tuple(
        (f.name, getattr(cfg, f.name))
        for f in dataclasses.fields(cfg)
        if f.name not in LOCKSTEP_FIELDS
    )


class Lockstep:
    """Several runs of one env id and algorithm, trained together (see the module docstring).

    Args:
        envs: one env per run, all built from the same id and kwargs.
        cfgs: one config per run; they may differ only in `LOCKSTEP_FIELDS`.
        seeds: one seed per run.
        stats: observation statistics for the bounds (default: a rollout of ``envs[0]`` with
            the config's ``stats_steps``/``stats_seed``).
        success: how episodes' success is read from ``info`` (`SuccessRule`, handed in by
            `mjinspect.bench`); None: not measured.

    Raises:
        TableTooLarge: the group's tables do not fit ``max_table_bytes``.
        ValueError: mismatched arguments or configs.
    """

    def __init__(
        self,
        envs: Sequence[Env],
        cfgs: Sequence[TabularConfig],
        seeds: Sequence[int],
        *,
        stats: RolloutStats | ObsStats | None = None,
        success: SuccessRule | None = None,
    ) -> None:
        n = len(envs)
        if n == 0 or len(cfgs) != n or len(seeds) != n:
            raise ValueError("give one env, one config and one seed per run")
        key = group_key(cfgs[0])
        for cfg in cfgs[1:]:
            if group_key(cfg) != key:
                raise ValueError(
                    "runs of one lockstep group may differ only in "
                    + ", ".join(sorted(LOCKSTEP_FIELDS))
                )
        self.discretization = discretization(envs[0], cfgs[0], stats=stats)
        layout = self.discretization.layout
        total = n * layout.table_bytes
        if total > cfgs[0].max_table_bytes:
            raise TableTooLarge(
                f"{n} runs in one process need {format_bytes(total)} of Q tables "
                f"({format_bytes(layout.table_bytes)} each) but max_table_bytes is "
                f"{format_bytes(cfgs[0].max_table_bytes)}; run fewer runs per process or raise it"
            )
        longest = longest_episode(envs[0])
        self._runs = [
            RunState(env, cfg, seed, self.discretization, longest, success)
            for env, cfg, seed in zip(envs, cfgs, seeds, strict=True)
        ]
        self._tables = Tables(self.discretization, cfgs)
        self._trained = False

    def table(self, run: int) -> np.ndarray:
        """Run ``run``'s Q table: ``(n_rows x k**m)`` (joint) or ``(n_rows x m x k)``, a view."""
        rows = self._tables.n_rows
        return self._tables.q[run * rows : (run + 1) * rows]

    def train(
        self,
        *,
        steps: int | None = None,
        episodes: int | None = None,
        on_episode: LockstepHook | None = None,
        batch: bool | None = None,
    ) -> list[TrainResult]:
        """Train every run for the budget (once).

        Args:
            steps, episodes: the budget of every run (exactly one of them).
            on_episode: called after each training episode with ``(run, episode, log)``.
            batch: True forces the batch path even for a lone run (for comparisons); by default
                a lone run with a joint table takes the scalar path.

        Returns:
            One `TrainResult` per run, in order; ``notes`` holds the discretization and visits.
        """
        check_budget(steps, episodes)
        if self._trained:
            raise RuntimeError("a Lockstep group trains once; build a new one")
        self._trained = True
        runs, tables = self._runs, self._tables
        if len(runs) == 1 and tables.joint and not batch:
            hook = None if on_episode is None else functools.partial(on_episode, 0)
            scalar_loop(runs[0], tables, steps=steps, episodes=episodes, on_episode=hook)
        else:
            BatchLoop(runs, tables, steps=steps, episodes=episodes, on_episode=on_episode).run()
        return [run.finish(tables.greedy_of(j * tables.n_rows)) for j, run in enumerate(runs)]


def train_lockstep(
    envs: Sequence[Env],
    cfgs: Sequence[TabularConfig],
    seeds: Sequence[int],
    *,
    steps: int | None = None,
    episodes: int | None = None,
    on_episode: LockstepHook | None = None,
    stats: RolloutStats | ObsStats | None = None,
    success: SuccessRule | None = None,
    batch: bool | None = None,
) -> list[TrainResult]:
    """``Lockstep(envs, cfgs, seeds, stats=stats).train(...)``: see `Lockstep`."""
    check_budget(steps, episodes)
    group = Lockstep(envs, cfgs, seeds, stats=stats, success=success)
    return group.train(steps=steps, episodes=episodes, on_episode=on_episode, batch=batch)
