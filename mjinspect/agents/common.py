"""What every agent's ``train`` returns, and the per-episode hook it calls.

Kept free of I/O: ``mjinspect.bench`` turns a ``TrainResult`` into a run record on disk.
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


@dataclass
class EvalPoint:
    """Deterministic evaluation episodes at one point of training (apart from training returns)."""

    env_steps: int
    returns: list[float]
    lengths: list[int]
    # seconds since training started when this point was reached (before its episodes ran);
    # None where the agent does not time itself; not part of equality (timings differ run to run)
    wall_time_s: float | None = field(default=None, compare=False)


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


# Called after each training episode with (episode_index, log); used for progress bars.
EpisodeHook = Callable[[int, EpisodeLog], None]


def checkpoint_summary_path(checkpoint: str | os.PathLike[str]) -> Path:
    """Where an agent that checkpoints says how far its run had got, readable without loading the
    state: ``<checkpoint>.json`` holding ``env_steps``, ``episodes`` and ``elapsed_s``."""
    return Path(f"{os.fspath(checkpoint)}.json")
