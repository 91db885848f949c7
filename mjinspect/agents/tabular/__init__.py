"""Tabular Q-learning and SARSA on discretized observations and actions (the paper's baselines).

**One temporal-difference core.** Both algorithms make the same step: from the row of the next
state ``s'`` pick the next action ``a'`` ε-greedily, then move ``Q(s, a)`` toward
``r + γ · [not terminated] · B`` by the learning rate α, where the bootstrap ``B`` is
``max_a Q(s', a)`` (Q-learning, off-policy) or ``Q(s', a')`` (SARSA, on-policy). ``a'`` is chosen
*before* the update, as SARSA requires; Q-learning uses the same order (its target does not depend
on ``a'``, and any behaviour policy that keeps visiting every pair converges to Q*). Episodes cut
by the time limit (``truncated``) bootstrap as usual; only ``terminated`` ends the return. Ties in
the greedy choice go to the lowest index. With a factored action table (see
`mjinspect.agents.tabular.discretize`) every dimension's ``Q_i(s, a_i)`` moves toward the same
target, whose bootstrap is the mean over dimensions of ``max_k Q_i(s', k)`` or ``Q_i(s', a'_i)``.

**Exploration schedule.** The paper prints ``ε ← log10((e^ε + 1) / 25)`` starting at ε = 0.99,
which is negative after one update (log10(3.69 / 25) ≈ -0.83). It is a garbled copy of the
adaptive schedule of a widely copied CartPole Q-learning tutorial (M. Thiele, "CartPole with
Q-Learning", dev.to/n1try, with ``ada_divisor = 25``, ``min_epsilon = 0.1``):
``ε_e = max(ε_min, min(ε_start, 1 - log10((e + 1) / 25)))`` for episode ``e = 0, 1, …`` — the
``e`` is the episode number, not Euler's number, and the ``1 -`` was lost. That is what
``epsilon_schedule="log10"`` implements: ε stays at ``epsilon_start`` for the first 25 episodes,
then falls by 1 per decade of episodes and reaches ``epsilon_min`` = 0.1 after about
25 · 10^0.9 ≈ 199 episodes (of the paper's 500). ``"constant"`` keeps ε = ``epsilon_start``. ε is
fixed within an episode. Exploring takes a uniformly random action (every dimension random).

**Randomness.** One ``numpy.random.default_rng(seed)`` per run draws, in order of use: the seed of
the first training ``env.reset`` and of every evaluation episode's (later training resets
continue the env's own seeded generator, as Gymnasium intends); at each episode start one uniform
and one random action for the episode's first action; and every 256 of the run's env steps a
block of uniforms (explore when below ε) and random actions, the action after env step ``t``
using entry ``t mod 256``. A run's numbers therefore depend only on its seed and config, never on
which runs share its process, and the same seed gives the same run.

**Evaluation.** Every ``eval_interval`` training env steps (at the first episode end after each
multiple) and once at the end, ``eval_episodes`` greedy episodes (ε = 0) on the run's env, recorded
apart from the training returns.

**Budget.** ``episodes=N`` trains N whole episodes; ``steps=N`` stops after exactly N env steps
(the unfinished last episode is not logged; its steps count).

**Code.** `train` trains one run: `discretization` sets up the buckets and the table layout,
`RunState` holds the run's generator, logs and evaluations, `Tables` its Q table, and
`scalar_loop` steps the env and makes the TD step on Python scalars. Several runs of one env are
trained together by `mjinspect.agents.tabular.lockstep`, whose batch loop also trains a lone run
with a factored table; the loops do the same float operations in the same order, so a run's record
does not depend on the path or the group that trained it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from gymnasium import Env
from gymnasium.spaces import Box

from mjinspect.agents.common import EpisodeHook, EpisodeLog, EvalPoint, TrainResult
from mjinspect.agents.tabular.discretize import (
    ActionGrid,
    ObsBuckets,
    ObsStats,
    StateEncoder,
    TableLayout,
    choose_layout,
    obs_bounds,
)

Algo = Literal["qlearning", "sarsa"]
ALGOS: tuple[str, ...] = ("qlearning", "sarsa")
# Each run draws its ε-greedy uniforms and random actions in blocks of BLOCK of its own env
# steps (the action after env step t uses entry t mod BLOCK), plus one draw per episode for the
# episode's first action.
BLOCK = 256


@dataclass(frozen=True)
class TabularConfig:
    """Hyper-parameters of one tabular run."""

    algo: Algo = "qlearning"
    """``"qlearning"`` (bootstrap max_a Q(s', a)) or ``"sarsa"`` (bootstrap Q(s', a'))."""
    alpha: float = 0.1
    """Learning rate α in (0, 1]."""
    gamma: float = 0.99
    """Discount γ in [0, 1]."""
    epsilon_schedule: Literal["log10", "constant"] = "log10"
    """``"log10"``: ε_e = max(ε_min, min(ε_start, 1 - log10((e + 1) / divisor))); ``"constant"``."""
    epsilon_start: float = 0.99
    """ε of the first episodes (the paper: 0.99)."""
    epsilon_min: float = 0.1
    """Floor of the ``log10`` schedule."""
    epsilon_divisor: float = 25.0
    """Episodes at ε_start before the ``log10`` decay starts (the tutorial's ``ada_divisor``)."""
    q_init: float = 0.0
    """Initial value of every table entry."""
    k_obs: int = 2
    """Buckets per (live) observation index (the paper: 2)."""
    k_act: int = 2
    """Buckets per action dimension (the paper: 2); each acts at its bucket centre."""
    obs_bounds: Literal["minmax", "std"] = "std"
    """Observation range per index: rollout ``[min, max]`` or ``mean ± 2 std`` within it."""
    obs_clip: float = 25.0
    """Bounds are clipped to [-obs_clip, obs_clip] (the paper: 25)."""
    stats_steps: int = 10_000
    """Random-policy steps of the rollout that gives the bounds (the paper: 10k)."""
    stats_seed: int = 0
    """Seed of that rollout (the same for every run: bounds describe the env, not the run)."""
    state_index: Literal["auto", "mixed_radix", "hashed"] = "auto"
    """Exact mixed radix rows, a hashed table, or ``"auto"`` (mixed radix while it fits)."""
    action_table: Literal["auto", "joint", "factored"] = "auto"
    """One column per joint action, per-dimension Q, or ``"auto"`` (joint while it fits)."""
    hash_rows: int = 1 << 16
    """Rows of a hashed table."""
    max_table_bytes: int = 512 << 20
    """Cap on the float32 Q tables of one process (a lone run's table, or a lockstep group's)."""
    eval_interval: int = 50_000
    """Training env steps between greedy evaluations (0: only the final one)."""
    eval_episodes: int = 2
    """Greedy episodes per evaluation (0: no evaluation)."""

    def __post_init__(self) -> None:
        checks = [
            ("algo", self.algo in ALGOS, "'qlearning' or 'sarsa'"),
            ("alpha", 0.0 < self.alpha <= 1.0, "in (0, 1]"),
            ("gamma", 0.0 <= self.gamma <= 1.0, "in [0, 1]"),
            ("epsilon_schedule", self.epsilon_schedule in ("log10", "constant"), "log10|constant"),
            ("epsilon_start", 0.0 <= self.epsilon_start <= 1.0, "in [0, 1]"),
            ("epsilon_min", 0.0 <= self.epsilon_min <= self.epsilon_start, "in [0, epsilon_start]"),
            ("epsilon_divisor", self.epsilon_divisor > 0, "> 0"),
            ("q_init", math.isfinite(self.q_init), "finite"),
            ("k_obs", self.k_obs >= 2, "an integer >= 2"),
            ("k_act", self.k_act >= 2, "an integer >= 2"),
            ("obs_bounds", self.obs_bounds in ("minmax", "std"), "minmax|std"),
            ("obs_clip", self.obs_clip > 0, "> 0"),
            ("stats_steps", self.stats_steps >= 1, ">= 1"),
            ("state_index", self.state_index in ("auto", "mixed_radix", "hashed"), "auto|…"),
            ("action_table", self.action_table in ("auto", "joint", "factored"), "auto|…"),
            ("hash_rows", self.hash_rows >= 1, ">= 1"),
            ("max_table_bytes", self.max_table_bytes >= 1, ">= 1"),
            ("eval_interval", self.eval_interval >= 0, ">= 0"),
            ("eval_episodes", self.eval_episodes >= 0, ">= 0"),
        ]
        for name, ok, expected in checks:
            if not ok:
                raise ValueError(f"{name} must be {expected}, got {getattr(self, name)!r}")


PRESETS: dict[str, TabularConfig] = {
    # The paper's stated values: K = 2, 10k samples, [-25, 25], γ = 0.99, ε from 0.99 (the
    # schedule it meant, see the module docstring), bounds from the sample's min/max. Its α is
    # swept ({0.01, 0.05, 0.1, 0.5, 1}); 0.1 is the middle of that grid.
    "paper": TabularConfig(obs_bounds="minmax"),
    # The same agent with bounds at mean ± 2 std, which puts the K = 2 cut near the mean.
    "default": TabularConfig(obs_bounds="std"),
}
# Budgets when none is given: the paper's 500 episodes of (HalfCheetah's) 1000 steps.
DEFAULT_BUDGETS: dict[str, dict[str, int | None]] = {
    "paper": {"episodes": 500, "steps": None},
    "default": {"episodes": 500, "steps": None},
}


def epsilon(cfg: TabularConfig, episode: int) -> float:
    """ε of training episode ``episode`` (0-based), see the module docstring."""
    if cfg.epsilon_schedule == "constant":
        return cfg.epsilon_start
    value = 1.0 - math.log10((episode + 1) / cfg.epsilon_divisor)
    return max(cfg.epsilon_min, min(cfg.epsilon_start, value))


# --------------------------------------------------------------------------- the TD core


def joint_select(
    q: np.ndarray, rows: np.ndarray, explore: np.ndarray, rand: np.ndarray
) -> np.ndarray:
    """ε-greedy joint actions of a batch of rows.

    Args:
        q: ``(total_rows x n_actions)`` float32 stacked tables.
        rows: ``(n,)`` rows of ``q``.
        explore: ``(n,)`` bool, take ``rand`` instead of the greedy action.
        rand: ``(n,)`` int random joint actions.

    Returns:
        ``(n,)`` int64 actions.
    """
    return np.where(explore, rand, q[rows].argmax(axis=1))


def joint_td_step(
    q: np.ndarray,
    rows: np.ndarray,
    actions: np.ndarray,
    reward: np.ndarray,
    discount: np.ndarray,
    next_rows: np.ndarray,
    explore: np.ndarray,
    rand: np.ndarray,
    alpha: np.ndarray,
    *,
    sarsa: bool,
    run_index: np.ndarray | None = None,
) -> np.ndarray:
    """One TD step of ``n`` runs with joint action tables, updating ``q`` in place.

    ``Q(s, a) ← Q(s, a) + α (r + discount · B - Q(s, a))`` with ``B = max_a Q(s', a)``
    (Q-learning) or ``Q(s', a')`` (SARSA), ``a'`` drawn ε-greedily from ``Q(s', ·)`` before the
    update. The arithmetic is float64; the table stores the result rounded to float32.

    The gathers, the greedy choice and the scatter are numpy calls over all runs; the few
    float operations per run are done on Python floats (in the same order as numpy would do
    them, so the results are the same floats), because for the handful of runs of a sweep a
    numpy call costs more than the arithmetic it carries.

    Args:
        q: ``(total_rows x n_actions)`` float32 stacked tables (run ``i`` owns its own rows).
        rows, actions: ``(n,)`` the pairs ``(s, a)`` that were taken.
        reward: ``(n,)`` rewards (a sequence of floats).
        discount: ``(n,)`` γ of each run, or 0 where the step terminated the episode.
        next_rows: ``(n,)`` rows of the next states ``s'``.
        explore, rand: ``(n,)`` the ε-greedy draws for ``a'`` (see `joint_select`).
        alpha: ``(n,)`` learning rates.
        sarsa: bootstrap on ``Q(s', a')`` instead of ``max_a Q(s', a)``.
        run_index: ``np.arange(n)``, if the caller keeps one (saves an allocation per call).

    Returns:
        ``(n,)`` the next actions ``a'``.
    """
    nxt = q[next_rows]
    greedy = nxt.argmax(axis=1)
    next_actions = np.where(explore, rand, greedy)
    ar = np.arange(nxt.shape[0]) if run_index is None else run_index
    boot = nxt[ar, next_actions if sarsa else greedy].tolist()
    old = q[rows, actions].tolist()
    q[rows, actions] = [
        o + al * (r + d * b - o)
        for o, al, r, d, b in zip(old, alpha, reward, discount, boot, strict=True)
    ]
    return next_actions


def factored_select(
    q: np.ndarray, rows: np.ndarray, explore: np.ndarray, rand: np.ndarray
) -> np.ndarray:
    """ε-greedy per-dimension actions: ``q`` ``(total_rows x m x k)``, ``rand`` ``(n x m)``."""
    return np.where(explore[:, None], rand, q[rows].argmax(axis=2))


def factored_td_step(
    q: np.ndarray,
    rows: np.ndarray,
    actions: np.ndarray,
    reward: np.ndarray,
    discount: np.ndarray,
    next_rows: np.ndarray,
    explore: np.ndarray,
    rand: np.ndarray,
    alpha: np.ndarray,
    *,
    sarsa: bool,
    run_index: np.ndarray | None = None,
) -> np.ndarray:
    """`joint_td_step` for factored tables ``q`` ``(total_rows x m x k)`` float32.

    ``actions`` and ``rand`` are ``(n x m)`` bucket indices; ``explore`` is ``(n,)``. Every
    ``Q_i(s, a_i)`` moves toward ``r + discount · mean_i B_i``, with ``B_i = max_k Q_i(s', k)``
    or ``Q_i(s', a'_i)``.

    Returns:
        ``(n x m)`` the next actions.
    """
    nxt = q[next_rows]
    greedy = nxt.argmax(axis=2)
    next_actions = np.where(explore[:, None], rand, greedy)
    pick = next_actions if sarsa else greedy
    boot = np.take_along_axis(nxt, pick[:, :, None], axis=2)[:, :, 0].mean(axis=1, dtype=np.float64)
    target = reward + discount * boot
    dims = np.arange(q.shape[1])
    old = q[rows[:, None], dims, actions]
    q[rows[:, None], dims, actions] = old + alpha[:, None] * (target[:, None] - old)
    return next_actions


# --------------------------------------------------------------------------- set-up


@dataclass(frozen=True, eq=False)
class Discretization:
    """Everything a run needs to turn observations into rows and actions into env actions."""

    encoder: StateEncoder
    grid: ActionGrid
    layout: TableLayout
    stats: ObsStats

    def notes(self, cfg: TabularConfig) -> dict[str, Any]:
        """JSON-able facts for the run record."""
        b = self.encoder.buckets
        mixed = b.mixed_radix_rows()
        return {
            "obs_bounds": cfg.obs_bounds,
            "obs_bounds_rule": (
                "[min, max] of the rollout"
                if cfg.obs_bounds == "minmax"
                else "[mean - 2 std, mean + 2 std] within [min, max] of the rollout"
            )
            + f", clipped to [-{cfg.obs_clip}, {cfg.obs_clip}]",
            "stats_steps": cfg.stats_steps,
            "stats_seed": cfg.stats_seed,
            "obs_low": b.low.tolist(),
            "obs_high": b.high.tolist(),
            "k_obs": b.k,
            "dead_obs_indices": list(b.dead),
            "mixed_radix_rows": mixed if mixed < 2**63 else f"{b.k}^{b.dim - len(b.dead)}",
            "action_low": self.grid.low.tolist(),
            "action_high": self.grid.high.tolist(),
            "k_act": self.grid.k,
            "action_values": self.grid.values.tolist(),
            "action_placement": "bucket centres: low + (j + 1/2) (high - low) / k_act",
            "state_index": self.layout.state_index,
            "action_table": self.layout.action_table,
            "n_rows": self.layout.n_rows,
            "n_cols": self.layout.n_cols,
            "table_bytes": self.layout.table_bytes,
            "layout_options_bytes": dict(self.layout.options),
            "layout_reason": self.layout.reason,
        }


def discretization(
    env: Env, cfg: TabularConfig, *, stats: ObsStats | None = None
) -> Discretization:
    """Bounds, buckets and table layout for ``env`` under ``cfg``, before any training.

    Args:
        env: the env (a ``Box`` observation and action space).
        cfg: the config.
        stats: per-index observation statistics; by default
            ``rollout_stats(env, steps=cfg.stats_steps, seed=cfg.stats_seed)``.

    Raises:
        TableTooLarge: no table layout fits ``cfg.max_table_bytes``.
        ValueError: the spaces are not bounded boxes.
    """
    if not isinstance(env.action_space, Box) or not isinstance(env.observation_space, Box):
        raise ValueError("tabular agents need Box observation and action spaces")
    if stats is None:
        from mjinspect.introspect.rollout import rollout_stats

        stats = rollout_stats(env, steps=cfg.stats_steps, seed=cfg.stats_seed)
    n_obs = int(np.prod(env.observation_space.shape))
    if len(stats.min) != n_obs:
        raise ValueError(f"stats have {len(stats.min)} observation indices, the env {n_obs}")
    low, high = obs_bounds(stats, method=cfg.obs_bounds, clip=cfg.obs_clip)
    buckets = ObsBuckets.from_bounds(low, high, cfg.k_obs)
    grid = ActionGrid.build(env.action_space.low, env.action_space.high, cfg.k_act)
    layout = choose_layout(
        mixed_rows=buckets.mixed_radix_rows(),
        hash_rows=cfg.hash_rows,
        act_dim=grid.dim,
        k_act=cfg.k_act,
        max_table_bytes=cfg.max_table_bytes,
        state_index=cfg.state_index,
        action_table=cfg.action_table,
    )
    encoder = StateEncoder.build(buckets, layout.state_index, hash_rows=cfg.hash_rows)
    return Discretization(encoder=encoder, grid=grid, layout=layout, stats=stats)


# --------------------------------------------------------------------------- one run's state


class RunState:
    """One run's generator, episode counters, logs and evaluations, for either training loop.

    The loops set ``ret``, ``length``, ``terms`` and ``env_steps`` before `end_episode`; the
    rest is kept here.

    Args:
        env: the run's env.
        cfg: its config.
        seed: seeds its one generator.
        disc: the discretization (shared by the runs of a lockstep group).
        longest: where evaluation episodes stop (the env's time limit, `longest_episode`).
    """

    def __init__(
        self, env: Env, cfg: TabularConfig, seed: int, disc: Discretization, longest: int
    ) -> None:
        self.env = env
        self.cfg = cfg
        self.rng = np.random.default_rng(seed)
        self.disc = disc
        self.longest = longest  # evaluation episodes stop here (the env's time limit)
        self.result = TrainResult()
        self.episode = 0
        self.env_steps = 0
        self.ret = 0.0
        self.length = 0
        self.terms: dict[str, float] = {}
        self.term_keys: tuple[str, ...] | None = None
        self.next_eval = cfg.eval_interval if cfg.eval_interval > 0 else None
        self.key_chunks: list[np.ndarray] = []
        self.started = time.perf_counter()

    def reset(self, *, seeded: bool) -> np.ndarray:
        """Reset the env (with a seed drawn from the run's generator if ``seeded``), flat obs."""
        seed = int(self.rng.integers(2**31 - 1)) if seeded else None
        obs, _ = self.env.reset(seed=seed)
        return np.asarray(obs, dtype=np.float64).reshape(-1)

    def new_block(self) -> tuple[np.ndarray, np.ndarray]:
        """``(BLOCK,)`` uniforms and ``(BLOCK x m)`` random action buckets for the next steps."""
        grid = self.disc.grid
        return self.rng.random(BLOCK), self.rng.integers(0, grid.k, size=(BLOCK, grid.dim))

    def start_episode(self) -> tuple[np.ndarray, float, float, np.ndarray]:
        """Reset; returns the observation, ε of the episode, and the draws of its first action."""
        self.ret = 0.0
        self.length = 0
        self.terms = dict.fromkeys(self.term_keys, 0.0) if self.term_keys else {}
        obs = self.reset(seeded=self.episode == 0)
        grid = self.disc.grid
        u0 = float(self.rng.random())
        r0 = self.rng.integers(0, grid.k, size=grid.dim)
        return obs, epsilon(self.cfg, self.episode), u0, r0

    def first_info(self, info: dict[str, Any]) -> None:
        """Learn the ``reward_*`` terms to sum from the first step's ``info``."""
        self.term_keys = tuple(k for k in info if k.startswith("reward_"))
        self.terms = dict.fromkeys(self.term_keys, 0.0)

    def log_keys(self, keys: np.ndarray) -> None:
        """Remember visited state keys (for the distinct-state and collision counts)."""
        self.key_chunks.append(np.unique(keys))
        if len(self.key_chunks) >= 64:
            self.key_chunks = [np.unique(np.concatenate(self.key_chunks))]

    def end_episode(self, terminated: bool, hook: Callable[[EpisodeLog], None] | None) -> None:
        """Log the episode that just ended (and hand it to ``hook``); count it."""
        log = EpisodeLog(
            ret=float(self.ret),
            length=self.length,
            terminated=bool(terminated),
            reward_terms={k: float(v) for k, v in self.terms.items()},
            env_steps=self.env_steps,
        )
        self.result.episodes.append(log)
        if hook is not None:
            hook(log)
        self.episode += 1

    def eval_due(self) -> bool:
        """Whether ``env_steps`` has reached the next evaluation point."""
        return self.next_eval is not None and self.env_steps >= self.next_eval

    def evaluate(self, greedy: Callable[[int], np.ndarray]) -> None:
        """``eval_episodes`` greedy episodes; ``greedy`` maps a row to an env action."""
        enc = self.disc.encoder
        cap = self.longest
        reached = time.perf_counter() - self.started
        returns: list[float] = []
        lengths: list[int] = []
        for _ in range(self.cfg.eval_episodes):
            obs = self.reset(seeded=True)
            ret, length = 0.0, 0
            while True:
                obs, r, te, tr, _ = self.env.step(greedy(enc.row_one(enc.key_one(obs))))
                obs = np.asarray(obs, dtype=np.float64).reshape(-1)
                ret += r
                length += 1
                if te or tr or length >= cap:
                    break
            returns.append(float(ret))
            lengths.append(length)
        if self.cfg.eval_episodes:
            self.result.evals.append(EvalPoint(self.env_steps, returns, lengths, reached))
        if self.next_eval is not None:
            while self.next_eval <= self.env_steps:
                self.next_eval += self.cfg.eval_interval

    def finish(self, greedy: Callable[[int], np.ndarray]) -> TrainResult:
        """The final evaluation (unless one was just made), then the result with its notes."""
        evals = self.result.evals
        if self.cfg.eval_episodes and (not evals or evals[-1].env_steps != self.env_steps):
            self.evaluate(greedy)
        self.result.env_steps = self.env_steps
        keys = np.unique(np.concatenate(self.key_chunks)) if self.key_chunks else np.zeros(0)
        enc = self.disc.encoder
        rows = np.unique(enc.rows(keys.astype(enc.key_dtype))) if keys.size else keys
        notes = self.disc.notes(self.cfg)
        distinct = int(keys.size)
        notes["visits"] = {
            "distinct_states": distinct,
            "distinct_rows": int(rows.size),
            # distinct visited states that share a row with another one (0 for mixed radix)
            "collision_rate": 0.0 if distinct == 0 else 1.0 - rows.size / distinct,
            "rows_used_fraction": rows.size / self.disc.layout.n_rows,
        }
        notes["epsilon"] = {
            "schedule": self.cfg.epsilon_schedule,
            "first_episode": epsilon(self.cfg, 0),
            "last_episode": epsilon(self.cfg, max(self.episode - 1, 0)),
        }
        notes["max_episode_steps"] = self.longest
        self.result.notes = notes
        return self.result


# --------------------------------------------------------------------------- tables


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


# --------------------------------------------------------------------------- training loops


def longest_episode(env: Env) -> int:
    """The env's time limit (1000 steps without one): where evaluation episodes stop."""
    spec = env.spec
    return int(spec.max_episode_steps if spec is not None and spec.max_episode_steps else 1000)


def check_budget(steps: int | None, episodes: int | None) -> None:
    """Raise ``ValueError`` unless exactly one of ``steps`` and ``episodes`` is given, and >= 1."""
    if (steps is None) == (episodes is None):
        raise ValueError("give exactly one budget: steps=N or episodes=N")
    budget = steps if steps is not None else episodes
    if budget is None or budget < 1:
        raise ValueError(f"the budget must be at least 1, got {budget}")


def scalar_loop(
    run: RunState,
    tables: Tables,
    *,
    steps: int | None,
    episodes: int | None,
    on_episode: EpisodeHook | None,
) -> None:
    """A lone run with a joint table: the TD step of `joint_td_step` on Python scalars.

    Args:
        run: the run (its env, config, generator and logs).
        tables: its table (a joint one, of one run).
        steps, episodes: the budget (exactly one).
        on_episode: called after each training episode with ``(episode, log)``.
    """
    enc = run.disc.encoder
    key_one, row_one = enc.key_function(), enc.row_one
    mixed = enc.mode == "mixed_radix"
    q = tables.q
    table = list(tables.action_table)  # one row view per joint action: a list lookup per step
    radix = tables.radix
    sarsa = tables.sarsa
    alpha, gamma = run.cfg.alpha, run.cfg.gamma
    env_step = run.env.step
    on_end = None if on_episode is None else (lambda log: on_episode(run.episode, log))
    greedy = tables.greedy_of(0)
    max_steps = -1 if steps is None else steps

    def block() -> tuple[list[float], list[int]]:
        u, rb = run.new_block()
        return u.tolist(), (rb @ radix).tolist()

    def begin() -> tuple[int, int, float]:
        obs, eps, u0, r0 = run.start_episode()
        key = key_one(obs)
        keys.append(key)
        row = row_one(key)
        return row, (int(r0 @ radix) if u0 < eps else int(q[row].argmax())), eps

    u, rj = block()
    keys: list[int] = []
    row, a, eps = begin()
    ret = 0.0
    env_steps = 0
    started = 0
    terms = run.terms
    term_keys = run.term_keys
    while True:
        obs, r, te, tr, info = env_step(table[a])
        if term_keys is None:
            run.first_info(info)
            terms, term_keys = run.terms, run.term_keys
        ret += r
        for k in term_keys:
            terms[k] += info[k]
        env_steps += 1
        p = env_steps % BLOCK
        if p == 0:
            run.log_keys(np.array(keys, dtype=enc.key_dtype))
            keys = []
            u, rj = block()
        key = key_one(obs)
        keys.append(key)
        next_row = key if mixed else row_one(key)
        # choose a' ε-greedily, then move Q(s, a) toward r + γ B (`joint_td_step` on floats)
        nrow = q[next_row]
        g = int(nrow.argmax())
        next_a = rj[p] if u[p] < eps else g
        boot = float(nrow[next_a]) if sarsa else float(nrow[g])
        target = r + (0.0 if te else gamma) * boot
        old = float(q[row, a])
        q[row, a] = old + alpha * (target - old)
        row, a = next_row, next_a
        if te or tr or env_steps == max_steps:
            run.ret, run.length, run.env_steps, run.terms = (
                ret,
                env_steps - started,
                env_steps,
                terms,
            )
            if te or tr:
                run.end_episode(te, on_end)
                if run.eval_due():
                    run.evaluate(greedy)
            if env_steps == max_steps or run.episode == episodes:
                run.log_keys(np.array(keys, dtype=enc.key_dtype))
                return
            row, a, eps = begin()
            ret, started, terms = 0.0, env_steps, run.terms


# --------------------------------------------------------------------------- the entry point


def train(
    env: Env,
    cfg: TabularConfig,
    *,
    seed: int,
    steps: int | None = None,
    episodes: int | None = None,
    on_episode: EpisodeHook | None = None,
) -> TrainResult:
    """Train one run.

    Args:
        env: the env.
        cfg: the config (``cfg.algo`` picks Q-learning or SARSA).
        seed: seeds the run's one generator.
        steps, episodes: the budget (exactly one).
        on_episode: called after each training episode with ``(episode, log)``.

    Returns:
        The `TrainResult`; ``notes`` holds the discretization and visits.
    """
    check_budget(steps, episodes)
    disc = discretization(env, cfg)
    run = RunState(env, cfg, seed, disc, longest_episode(env))
    tables = Tables(disc, [cfg])
    if tables.joint:
        scalar_loop(run, tables, steps=steps, episodes=episodes, on_episode=on_episode)
    else:
        # factored tables take the numpy batch loop, as a lockstep group of one (that module
        # builds on this one, hence the import here)
        from mjinspect.agents.tabular.lockstep import BatchLoop

        hook = None if on_episode is None else (lambda _run, ep, log: on_episode(ep, log))
        BatchLoop([run], tables, steps=steps, episodes=episodes, on_episode=hook).run()
    return run.finish(tables.greedy_of(0))
