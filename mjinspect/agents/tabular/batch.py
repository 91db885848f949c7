"""The batch loop: runs in lockstep, each stepping its own env, the agents' work a few numpy calls
across runs on their stacked tables ``(n_runs * n_rows x n_cols)``: the observations' table rows
in one comparison and one product, the next rows' values in one gather, the greedy actions in one
``argmax``. It trains the runs of a `mjinspect.agents.tabular.lockstep.Lockstep` group, and a
lone run with a factored table. A lone run with a joint table takes the scalar loop instead
(`mjinspect.agents.tabular.scalar`). The loops do the same float operations in the same order, so
they give bit-identical tables and records; the tests check it. Episode returns and reward-term
sums are added in step order in both.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from mjinspect.agents.common import EpisodeLog
from mjinspect.agents.tabular.discretize import StateEncoder
from mjinspect.agents.tabular.run import BLOCK, RunState
from mjinspect.agents.tabular.tables import Tables

# Called after each training episode with (run position in the lockstep group, episode, log).
LockstepHook = Callable[[int, int, EpisodeLog], None]


def _ordered_sum(values: list[Any]) -> float:
    """``0.0 + v0 + v1 + …`` in order (what ``+=`` step by step gives), in one numpy call."""
    if not values:
        return 0.0
    kind = np.result_type(values[0])  # as the scalar loop's sum takes the values' own type
    array = np.fromiter(values, dtype=kind, count=len(values))
    return float(np.add.accumulate(array)[-1])


class _BatchRows:
    """Observations of the active runs → their table rows, in few numpy calls.

    Mixed radix: one comparison into ``above`` (whose right block is the identity) and one
    product with ``[weights, base]`` give ``key + base`` at once. Hashed: keys, then
    ``fmix64(key) mod rows + base``.
    """

    def __init__(self, enc: StateEncoder, base: np.ndarray) -> None:
        self.enc = enc
        self.base = base
        n, b = base.size, enc.buckets
        self.width = b.dim * (b.k - 1)
        self.mixed = enc.mode == "mixed_radix"
        self.edges = b.edges.reshape(-1) if b.k == 2 else b.edges
        self.above = np.zeros((n, self.width + (n if self.mixed else 0)), dtype=bool)
        if self.mixed:
            self.above[:, self.width :] = np.eye(n, dtype=bool)
            self.weights = np.concatenate((enc.weights, base.astype(np.int64)))
        else:
            self.weights = enc.weights
        view = self.above[:, : self.width]
        self.out = view if b.k == 2 else view.reshape(n, b.dim, b.k - 1)

    def rows(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(n,)`` rows of the stacked tables and ``(n,)`` keys to log (rows, for mixed radix)."""
        if self.enc.buckets.k == 2:
            np.greater_equal(obs, self.edges, out=self.out)
        else:
            np.greater_equal(obs[:, :, None], self.edges, out=self.out)
        if self.mixed:
            rows = self.above.dot(self.weights)
            return rows, rows
        keys = self.above.dot(self.weights)
        return self.enc.rows(keys) + self.base, keys

    def logged_keys(self, logged: np.ndarray, j: int) -> np.ndarray:
        """Run ``j``'s logged values → its state keys."""
        return logged - self.base[j] if self.mixed else logged


class BatchLoop:
    """Runs in lockstep: each steps its env, the TD arithmetic is one numpy call across runs.

    Every active run steps once per iteration, so one counter ``t`` is the env-step count of all
    of them and the draw blocks of all runs turn over together. Per-run state lives in lists and
    arrays indexed by the run's position among the active runs, compacted when a run finishes
    (`_drop`); ``origin`` maps a position back to the run's place in the group.

    Args:
        runs: the runs, in group order (run ``i`` owns rows ``i * n_rows …`` of the tables).
        tables: their stacked tables.
        steps, episodes: the budget of every run (exactly one of them).
        on_episode: called after each training episode with ``(run, episode, log)``.
    """

    def __init__(
        self,
        runs: Sequence[RunState],
        tables: Tables,
        *,
        steps: int | None,
        episodes: int | None,
        on_episode: LockstepHook | None,
    ) -> None:
        disc = runs[0].disc
        enc = disc.encoder
        n, m = len(runs), disc.grid.dim
        self.tables = tables
        self.td_step = tables.td_step
        self.enc = enc
        self.episodes = episodes
        self.max_steps = -1 if steps is None else steps
        self.on_episode = on_episode
        self.joint_rows = list(tables.action_table) if tables.joint else []  # one per joint action
        self.t = 0
        self.first = 1  # column 0 of the first block is never written (t starts at 1)
        # per active run, by position
        self.runs = list(runs)
        self.origin = list(range(n))  # position in the group, for table offsets and hooks
        self.base = np.arange(n, dtype=np.intp) * tables.n_rows
        alpha: Any = [r.cfg.alpha for r in runs]
        self.gamma = [r.cfg.gamma for r in runs]
        discount: Any = list(self.gamma)  # γ, or 0.0 after the step that terminated the episode
        if not tables.joint:  # the factored step is numpy throughout
            alpha, discount = np.array(alpha), np.array(discount)
        self.alpha, self.discount = alpha, discount
        self.eps = np.zeros(n, dtype=np.float64)
        self.uniforms = np.zeros((n, BLOCK), dtype=np.float64)
        self.explore = np.zeros((n, BLOCK), dtype=bool)  # uniforms < ε of the run's episode
        self.rand = np.zeros((n, BLOCK) if tables.joint else (n, BLOCK, m), dtype=np.int64)
        key_kind = np.intp if enc.mode == "mixed_radix" else np.uint64
        self.logged = np.zeros((n, BLOCK), dtype=key_kind)  # keys of the block's steps
        self.rows = np.zeros(n, dtype=np.intp)
        self.actions = np.zeros(n if tables.joint else (n, m), dtype=np.int64)
        self.greedy = [tables.greedy_of(j * tables.n_rows) for j in range(n)]
        self.started = [0] * n  # t at the episode's start
        self.step_fns = [run.env.step for run in runs]
        self.obs_list: list[Any] = [None] * n
        self.obs_now = np.zeros((n, enc.buckets.dim), dtype=np.float64)
        self.obs_flat = self.obs_now.reshape(-1)
        self.reward_list: list[float] = [0.0] * n
        # this episode's rewards and infos per run, summed in order when it ends (as the scalar
        # loop sums them step by step), which keeps the per-step Python work to two appends
        self.ep_rewards: list[list[float]] = [[] for _ in range(n)]
        self.ep_infos: list[list[dict[str, Any]]] = [[] for _ in range(n)]
        self.batch_rows = _BatchRows(enc, self.base)
        self.run_index = np.arange(n)

    def run(self) -> None:
        """Train every run to the end of the budget (once)."""
        for j in range(len(self.runs)):
            self._refill(j)
            self._begin(j)
        while self.runs:
            ended = self._step()
            if not ended and self.t != self.max_steps:
                continue
            finished = self._end_episodes(ended)
            if self.t == self.max_steps:  # the step budget ends every run here, mid-episode or not
                p = self.t % BLOCK
                for j in range(len(self.runs)):
                    if j not in finished:
                        self._settle(j)
                    self._flush(j, p + 1)
                return
            if finished:
                self._drop(finished)

    def _step(self) -> list[tuple[int, bool]]:
        """One env step of every active run, then the TD step of all of them at once.

        Returns:
            ``(position, terminated)`` of each run whose episode ended at this step.
        """
        if self.tables.joint:
            env_actions = [self.joint_rows[a] for a in self.actions.tolist()]
        else:
            env_actions = self.tables.env_actions(self.actions)
        ended: list[tuple[int, bool]] = []
        self.t += 1
        obs_list, reward_list, discount = self.obs_list, self.reward_list, self.discount
        ep_rewards, ep_infos = self.ep_rewards, self.ep_infos
        for j, env_step in enumerate(self.step_fns):
            obs_list[j], r, te, tr, info = env_step(env_actions[j])
            reward_list[j] = r = float(r)  # a Python float: cheap arithmetic in the TD step
            ep_rewards[j].append(r)
            ep_infos[j].append(info)
            if te or tr:
                ended.append((j, te))
                if te:
                    discount[j] = 0.0
        p = self.t % BLOCK
        if p == 0:
            for j in range(len(self.runs)):
                self._flush(j, BLOCK)
                self._refill(j)
            self.first = 0
        np.concatenate(obs_list, out=self.obs_flat)
        next_rows, keys = self.batch_rows.rows(self.obs_now)
        self.logged[:, p] = keys
        self.actions = self.td_step(
            self.tables.q, self.rows, self.actions, reward_list, discount, next_rows,
            self.explore[:, p], self.rand[:, p], self.alpha,
            sarsa=self.tables.sarsa, run_index=self.run_index,
        )  # fmt: skip
        self.rows = next_rows
        return ended

    def _end_episodes(self, ended: list[tuple[int, bool]]) -> list[int]:
        """Log the episodes that ended, evaluate where due, and start the runs' next episodes.

        Returns:
            The positions of the runs whose budget is spent.
        """
        finished: list[int] = []
        for j, terminated in ended:
            run = self.runs[j]
            self._settle(j)
            hook = None
            if self.on_episode is not None:
                hook = functools.partial(self.on_episode, self.origin[j], run.episode)
            run.end_episode(terminated, hook)
            if run.eval_due():
                run.evaluate(self.greedy[j])
            if run.episode == self.episodes or self.t == self.max_steps:
                finished.append(j)
            else:
                self._begin(j)
        return finished

    def _refill(self, j: int) -> None:
        """Draw run ``j``'s next block of uniforms and random actions."""
        u, rb = self.runs[j].new_block()
        self.uniforms[j] = u
        np.less(u, self.eps[j], out=self.explore[j])
        self.rand[j] = self.tables.rand_actions(rb)

    def _flush(self, j: int, upto: int) -> None:
        """Hand run ``j`` the state keys it logged in this block, up to column ``upto``."""
        self.runs[j].log_keys(self.batch_rows.logged_keys(self.logged[j, self.first : upto], j))

    def _begin(self, j: int) -> None:
        """Reset run ``j``'s env and choose the first action of its next episode."""
        run, enc, tables = self.runs[j], self.enc, self.tables
        obs, self.eps[j], u0, r0 = run.start_episode()
        p = self.t % BLOCK  # the episode's ε applies from the next block entry on
        np.less(self.uniforms[j, p + 1 :], self.eps[j], out=self.explore[j, p + 1 :])
        self.discount[j] = self.gamma[j]
        key = enc.key_one(obs)
        run.key_chunks.append(np.array([key], dtype=enc.key_dtype))
        self.rows[j] = self.base[j] + enc.row_one(key)
        explore = np.array([u0 < self.eps[j]])
        self.actions[j] = tables.select(
            self.rows[j : j + 1], explore, tables.rand_actions(r0[None])
        )[0]
        self.ep_rewards[j] = []
        self.ep_infos[j] = []
        self.started[j] = self.t

    def _settle(self, j: int) -> None:
        """Sum run ``j``'s episode so far into its return and reward terms.

        ``np.add.accumulate`` adds strictly in step order, as the scalar loop's ``+=`` does, so
        both give the same floats.
        """
        run = self.runs[j]
        infos = self.ep_infos[j]
        if run.term_keys is None and infos:
            run.first_info(infos[0])
        run.ret = _ordered_sum(self.ep_rewards[j])
        run.terms = {k: _ordered_sum([i[k] for i in infos]) for k in run.term_keys or ()}
        if run.success is not None:
            tally = 0.0
            for info in infos:
                tally = run.success.update(tally, info)
            run.tally = tally
        run.env_steps, run.length = self.t, self.t - self.started[j]

    def _drop(self, finished: list[int]) -> None:
        """Hand the finished runs their last keys and keep the per-run state of the others."""
        p = self.t % BLOCK
        for j in finished:
            self._flush(j, p + 1)
        keep = [j for j in range(len(self.runs)) if j not in finished]
        idx = np.array(keep, dtype=np.intp)

        def kept(values: list[Any]) -> list[Any]:
            return [values[j] for j in keep]

        self.runs = kept(self.runs)
        self.step_fns = kept(self.step_fns)
        self.obs_list = kept(self.obs_list)
        self.obs_now = self.obs_now[idx]
        self.obs_flat = self.obs_now.reshape(-1)
        self.reward_list = kept(self.reward_list)
        self.ep_rewards = kept(self.ep_rewards)
        self.ep_infos = kept(self.ep_infos)
        self.origin = kept(self.origin)
        self.greedy = kept(self.greedy)
        self.gamma = kept(self.gamma)
        self.started = kept(self.started)
        self.base, self.eps = self.base[idx], self.eps[idx]
        self.alpha = kept(self.alpha) if self.tables.joint else self.alpha[idx]
        self.discount = kept(self.discount) if self.tables.joint else self.discount[idx]
        self.rows, self.actions = self.rows[idx], self.actions[idx]
        self.uniforms, self.explore = self.uniforms[idx], self.explore[idx]
        self.rand, self.logged = self.rand[idx], self.logged[idx]
        self.batch_rows = _BatchRows(self.enc, self.base)
        self.run_index = np.arange(len(keep))
