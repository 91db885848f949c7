"""What every agent's ``train`` returns, the per-episode hook it calls, and an agent's versions.

Kept free of I/O: ``mjinspect.bench`` turns a ``TrainResult`` into a run record on disk. The agents
and `mjinspect.agents.registry` import this module and it imports none of them.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal


@dataclass
class EpisodeLog:
    """One finished training episode."""

    ret: float  # undiscounted return
    length: int  # env steps
    terminated: bool  # ended by the env, not by the time limit
    reward_terms: dict[str, float]  # per-episode sums of each reward_* info term
    env_steps: int  # total env steps of the run when this episode ended
    # the episode's success by the env family's rule (`SuccessRule`); None: not measured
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
    # per evaluation episode, 1.0 or 0.0 by the env family's `SuccessRule`; None: not measured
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


SuccessProtocol = Literal["last", "any", "more_steps_than", "none_left"]


@dataclass(frozen=True)
class SuccessRule:
    """How an episode's success is read from the ``info`` of its steps: the info key an env family
    is judged by and its protocol (the families' catalogue, ``mjinspect/data/families.toml``, names
    both; `mjinspect.bench` hands the rule to ``train(..., success=rule)``, so no agent reads the
    catalogue).

    Protocols, per episode, 1.0 or 0.0:

    - ``last``: ``info[key]`` is true at the episode's last step (Gymnasium-Robotics' Fetch, Hand
      and Maze: the state the episode reached; as the HER code behind Plappert et al. 2018 reads
      ``is_success``, openai/baselines ``baselines/her/rollout.py``:
      ``successful = np.array(successes)[-1, :]``);
    - ``any``: ``info[key]`` is true at some step of the episode (Meta-World's protocol:
      ``docs/evaluation/evaluation.md``, "succeeded if the success flag is 1 *at any point during
      the episode*"; ``metaworld/evaluation.py`` ends episodes on success and counts
      ``final_info["success"]``);
    - ``more_steps_than``: ``info[key]`` is true on more than ``steps`` steps of the episode
      (Adroit, as the DAPG suite judges it: mj_envs ``hand_manipulation_suite`` ``door_v0.py``
      ``evaluate_success``, "door open for 25 steps", ``np.sum(goal_achieved) > 25``; 20 for pen);
    - ``none_left``: the list ``info[key]`` is empty at the last step (Franka Kitchen's
      ``tasks_to_complete``: every task of the episode was completed, ``kitchen_env.py`` removes a
      task once done).
    """

    key: str
    protocol: SuccessProtocol
    steps: int | None = None  # the count ``more_steps_than`` must exceed; None for the others

    def __post_init__(self) -> None:
        if self.protocol not in ("last", "any", "more_steps_than", "none_left"):
            raise ValueError(
                f"unknown success protocol {self.protocol!r}: last, any, more_steps_than or "
                "none_left"
            )
        if (self.protocol == "more_steps_than") != (self.steps is not None):
            raise ValueError("steps is given exactly for the more_steps_than success protocol")

    def value(self, info: Mapping[str, Any]) -> float:
        """This step's success, 1.0 or 0.0.

        Raises:
            KeyError: ``info`` has no ``key`` (the env does not report what its family is judged
                by: better no figure than a made-up 0).
        """
        try:
            raw = info[self.key]
        except KeyError:
            raise KeyError(
                f"info has no {self.key!r} (the success key of this env's family); "
                f"it has {', '.join(map(repr, info)) or 'no keys'}"
            ) from None
        if self.protocol == "none_left":
            return 1.0 if len(raw) == 0 else 0.0
        return 1.0 if float(raw) > 0.5 else 0.0

    def update(self, so_far: float, info: Mapping[str, Any]) -> float:
        """The episode's running tally after one more step whose info is ``info`` (0.0 before the
        first step): the last value, the best, or the count of successful steps."""
        now = self.value(info)
        if self.protocol == "any":
            return max(so_far, now)
        if self.protocol == "more_steps_than":
            return so_far + now
        return now

    def final(self, tally: float) -> float:
        """The episode's success, 1.0 or 0.0, from its final tally."""
        if self.protocol == "more_steps_than":
            assert self.steps is not None
            return 1.0 if tally > self.steps else 0.0
        return tally

    def episode(self, infos: Iterable[Mapping[str, Any]]) -> float:
        """The success of an episode whose steps' infos are ``infos``, in order (0.0 for none)."""
        tally = 0.0
        for info in infos:
            tally = self.update(tally, info)
        return self.final(tally)


# Called after each training episode with (episode_index, log); used for progress bars.
EpisodeHook = Callable[[int, EpisodeLog], None]


def checkpoint_summary_path(checkpoint: str | os.PathLike[str]) -> Path:
    """Where an agent that checkpoints says how far its run had got, readable without loading the
    state: ``<checkpoint>.json`` holding ``env_steps``, ``episodes`` and ``elapsed_s``."""
    return Path(f"{os.fspath(checkpoint)}.json")
