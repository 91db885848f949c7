"""Hyper-parameters of one tabular run (`TabularConfig`, every field checked), the presets and
their default budgets, and the exploration schedule (`epsilon`; both described in
`mjinspect.agents.tabular`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

Algo = Literal["qlearning", "sarsa"]
ALGOS: tuple[str, ...] = ("qlearning", "sarsa")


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
