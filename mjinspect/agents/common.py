"""What every agent's ``train`` returns, the per-episode hook it calls, and an agent's versions.

Kept free of I/O: ``mjinspect.bench`` turns a ``TrainResult`` into a run record on disk. The agents
and `mjinspect.agents.registry` import this module and it imports none of them.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


@dataclass
class EpisodeLog:
    """One finished training episode."""

    ret: float  # undiscounted return
    length: int  # env steps
    terminated: bool  # ended by the env, not by the time limit
    reward_terms: dict[str, float]  # per-episode sums of each reward_* info term
    env_steps: int  # total env steps of the run when this episode ended
    # a goal-conditioned task's success at the episode's last step (info["is_success"], or
    # info["success"]); None where the env reports none
    success: float | None = None


@dataclass
class EvalPoint:
    """Deterministic evaluation episodes at one point of training (apart from training returns)."""

    env_steps: int
    returns: list[float]
    lengths: list[int]
    # seconds since training started when this point was reached (before its episodes ran);
    # None where the agent does not time itself; not part of equality (timings differ run to run)
    wall_time_s: float | None = field(default=None, compare=False)
    # per episode, the success at its last step (info["is_success"], or info["success"]), as
    # OpenAI baselines' her/rollout.py records it; None where the env reports none
    successes: list[float] | None = None


@dataclass
class TrainResult:
    episodes: list[EpisodeLog] = field(default_factory=list)
    evals: list[EvalPoint] = field(default_factory=list)
    env_steps: int = 0
    # algorithm facts worth recording, e.g. the discretization chosen and why, hash collisions
    notes: dict[str, Any] = field(default_factory=dict)
    # a run resumed from a checkpoint: the env steps it resumed at, and the seconds its earlier,
    # interrupted processes trained (timings, not results: not part of equality)
    resumed_at_steps: list[int] = field(default_factory=list, compare=False)
    wall_offset_s: float = field(default=0.0, compare=False)


@dataclass(frozen=True)
class AgentVersion:
    """One version of an agent: a change to what it computes or how fast it computes it.

    A run record names the version that trained it (``agent_version``; records written before
    versions were recorded are version 1), so a page of committed records can say which were made
    by an older agent than the installed one, and whether that matters for their returns.
    """

    version: int
    same_results: bool
    """Whether this version computes the previous version's records bit for bit (for one seed on
    one machine): False when a change rounds differently or draws random numbers in another
    order, which changes what a seed learns."""
    change: str
    """What changed, in a sentence."""


# Called after each training episode with (episode_index, log); used for progress bars.
EpisodeHook = Callable[[int, EpisodeLog], None]


def checkpoint_summary_path(checkpoint: str | os.PathLike[str]) -> Path:
    """Where an agent that checkpoints says how far its run had got, readable without loading the
    state: ``<checkpoint>.json`` holding ``env_steps``, ``episodes`` and ``elapsed_s``."""
    return Path(f"{os.fspath(checkpoint)}.json")
