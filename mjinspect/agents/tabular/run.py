"""One tabular run's state, for either training loop: its generator and the blocks it draws
(`BLOCK`), its episode counters, logs and evaluations, and the notes of its record (`RunState`);
with the budget check and the evaluation episodes' cap the loops share."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium import Env

from mjinspect.agents.common import EpisodeLog, EvalPoint, SuccessRule, TrainResult
from mjinspect.agents.tabular.config import TabularConfig, epsilon
from mjinspect.agents.tabular.discretize import Discretization

# Each run draws its ε-greedy uniforms and random actions in blocks of BLOCK of its own env
# steps (the action after env step t uses entry t mod BLOCK), plus one draw per episode for the
# episode's first action.
BLOCK = 256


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
        success: how an episode's success is read from ``info`` (handed in by the caller,
            `mjinspect.bench`); None: not measured.
    """

    def __init__(
        self,
        env: Env,
        cfg: TabularConfig,
        seed: int,
        disc: Discretization,
        longest: int,
        success: SuccessRule | None = None,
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
        self.success = success
        self.tally = 0.0  # the episode's success tally so far (`SuccessRule.update`)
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
        self.tally = 0.0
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
            success=None if self.success is None else self.success.final(self.tally),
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
        rule = self.success
        successes: list[float] | None = None if rule is None else []
        for _ in range(self.cfg.eval_episodes):
            obs = self.reset(seeded=True)
            ret, length, tally = 0.0, 0, 0.0
            while True:
                obs, r, te, tr, info = self.env.step(greedy(enc.row_one(enc.key_one(obs))))
                obs = np.asarray(obs, dtype=np.float64).reshape(-1)
                ret += r
                length += 1
                if rule is not None:
                    tally = rule.update(tally, info)
                if te or tr or length >= cap:
                    break
            returns.append(float(ret))
            lengths.append(length)
            if successes is not None and rule is not None:
                successes.append(rule.final(tally))
        if self.cfg.eval_episodes:
            point = EvalPoint(self.env_steps, returns, lengths, reached, successes=successes)
            self.result.evals.append(point)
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
