"""Checkpoints of a DDPG run, so that a killed run resumes and returns what it would have.

``ddpg.train(..., checkpoint=Checkpoint(path, every))`` saves, at the first episode end after
every ``every`` env steps, everything the rest of the run depends on: the four networks' weights,
both Adam optimizers' moments and step counts, the filled part of the replay buffer, the OU noise
state, the run's generator, the training and evaluation envs' generators, the loop's counters and
the logs so far (`Progress`). A later ``train`` with the same env, config, seed and budget finds
the state at ``path`` and carries on from it; the result equals an uninterrupted run's, apart
from the timings (``TrainResult.resumed_at_steps`` and ``wall_offset_s`` say where it resumed).

**The file.** ``path`` holds one pickled dict, written atomically (a torn write leaves the previous
checkpoint or none): ``format`` (`CHECKPOINT_FORMAT`), ``fingerprint`` (`fingerprint`: the env
id and kwargs, the config, the seed, the budget and the agent's version), ``n_steps``,
``n_updates``, ``critic_loss``, ``mean_q``, ``eval_seeded``, ``elapsed_s``, ``rng``, ``env_rng``,
``eval_env_rng``, ``nets`` (actor, critic, target actor, target critic), ``adam`` (``(m, v, t)`` of
the actor's and the critic's, as `mjinspect.agents.ddpg.mlp.Adam` keeps them), ``buffer`` (``(rows,
pos, size)``), ``noise`` and ``result``; a HER run's also ``normalizers`` (each one's sums and
count), and its ``buffer`` is the episode buffer's rows. It is read back with the classes of
`PICKLED_CLASSES` and numpy's only, so that files written before a class moved still load. A file
that does not load, has another format or another fingerprint is ignored, and the run starts
afresh. Next to it,
``<path>.json`` (`mjinspect.agents.common.checkpoint_summary_path`) says how far the state got
(``env_steps``, ``episodes``, ``elapsed_s``) without loading it; it is written after the state, so
it is never ahead of it.

**Where a resumed run carries on.** A checkpoint is taken at an episode end, before the env's
reset: a resumed run resets the env (continuing its restored generator) and the noise, then runs
the evaluation due at that env step if the interrupted process had not recorded it (it evaluates
after saving).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import os
import pickle
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium
import numpy as np

from mjinspect.agents.common import EpisodeLog, EvalPoint, TrainResult, checkpoint_summary_path
from mjinspect.agents.ddpg.agent import DDPGAgent
from mjinspect.agents.ddpg.buffer import ReplayBuffer
from mjinspect.agents.ddpg.config import DDPGConfig
from mjinspect.agents.ddpg.her_buffer import EpisodeReplay
from mjinspect.agents.ddpg.noise import GaussianNoise, OrnsteinUhlenbeckNoise
from mjinspect.agents.ddpg.normalizer import Normalizer
from mjinspect.atomic import atomic_write_bytes, atomic_write_text

CHECKPOINT_FORMAT = "mjinspect-ddpg-checkpoint/1"

# The classes a checkpoint holds, under the module paths its pickle names them by. A pickle names
# a class by the module it was defined in when the file was written, so moving one of these would
# stop the checkpoints of runs in progress (``results/.partial/``) from loading after an upgrade:
# a class that moves keeps its old path here, mapped to where it lives now. Every checkpoint since
# format 1 names these three in mjinspect.agents.common (they stayed there when
# mjinspect.agents.ddpg became a package); the rest is numpy's arrays and plain values.
PICKLED_CLASSES: dict[tuple[str, str], type] = {
    ("mjinspect.agents.common", "TrainResult"): TrainResult,
    ("mjinspect.agents.common", "EpisodeLog"): EpisodeLog,
    ("mjinspect.agents.common", "EvalPoint"): EvalPoint,
}


@dataclass(frozen=True)
class Checkpoint:
    """Where and how often ``train`` saves its state, so that a killed run can resume."""

    path: str | os.PathLike[str]
    every: int = 25_000  # env steps between checkpoints (taken at the next episode end)

    def due_after(self, env_steps: int) -> int:
        """The env step from which the next checkpoint is due: the next multiple of ``every``."""
        return (env_steps // self.every + 1) * self.every


@dataclass
class Progress:
    """How far a run has got: its counters, its logs and its clock.

    The training loop keeps these up to date; a checkpoint saves them with the learners' state.
    """

    result: TrainResult = field(default_factory=TrainResult)
    """Episodes and evaluations so far."""
    n_steps: int = 0
    """Training env steps taken."""
    n_updates: int = 0
    """Gradient steps made."""
    critic_loss: float | None = None
    """Critic loss of the last update; None before the first."""
    mean_q: float | None = None
    """Mean Q of the actor's actions in the last update; None before the first."""
    eval_seeded: bool = False
    """The evaluation env has had its seeded first reset (later ones continue its generator)."""
    started: float = field(default_factory=time.perf_counter)
    """``time.perf_counter()`` when training started, moved back by a resumed run's earlier time."""

    def elapsed(self) -> float:
        """Seconds of training so far, across the processes of a resumed run."""
        return time.perf_counter() - self.started


def fingerprint(
    env: gymnasium.Env,
    cfg: DDPGConfig,
    *,
    seed: int,
    steps: int | None,
    episodes: int | None,
    agent_version: int,
) -> dict[str, Any]:
    """What names one run: a checkpoint resumes only the run with the same fingerprint.

    Args:
        env: the training env (its spec's id and kwargs).
        cfg: the run's config.
        seed: the run's seed.
        steps, episodes: the run's budget.
        agent_version: the agent's version (`mjinspect.agents.ddpg.AGENT_VERSION`): a run an
            older agent began is not carried on by another, which may compute it differently.
    """
    spec = env.spec
    return {
        "agent_version": agent_version,
        "config": dataclasses.asdict(cfg),
        "seed": seed,
        "steps": steps,
        "episodes": episodes,
        "env": None if spec is None else [spec.id, repr(sorted(spec.kwargs.items()))],
    }


def _env_rng_state(env: gymnasium.Env) -> dict[str, Any]:
    return copy.deepcopy(env.unwrapped.np_random.bit_generator.state)


def _set_env_rng_state(env: gymnasium.Env, state: Mapping[str, Any]) -> None:
    rng = np.random.default_rng()
    rng.bit_generator.state = dict(state)
    env.unwrapped.np_random = rng


class _Unpickler(pickle.Unpickler):
    """Finds a checkpoint's classes by `PICKLED_CLASSES` and numpy's own; refuses any other."""

    def find_class(self, module: str, name: str) -> Any:
        cls = PICKLED_CLASSES.get((module, name))
        if cls is not None:
            return cls
        if module == "numpy" or module.startswith("numpy."):
            return super().find_class(module, name)
        raise pickle.UnpicklingError(f"a DDPG checkpoint holds no {module}.{name}")


def load_state(ckpt: Checkpoint, fingerprint: Mapping[str, Any]) -> dict[str, Any] | None:
    """The saved state if ``ckpt.path`` holds one of the run ``fingerprint`` names, else None."""
    try:
        with open(ckpt.path, "rb") as f:
            state = _Unpickler(f).load()
    except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ValueError):
        return None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        return None
    return state if state.get("fingerprint") == fingerprint else None


class Checkpointer:
    """Saves one run's state to its `Checkpoint` when due, and restores it from there.

    Args:
        ckpt: where and how often.
        fingerprint: the run's `fingerprint`.
        agent: the networks and optimizers.
        buffer: the replay buffer (HER's: the episode buffer, saved the same way).
        noise: the exploration noise.
        rng: the run's one generator.
        env: the training env.
        eval_env: the evaluation env, None without evaluation.
        normalizers: HER's observation and goal normalisers (their sums are saved too).
    """

    def __init__(
        self,
        ckpt: Checkpoint,
        fingerprint: dict[str, Any],
        *,
        agent: DDPGAgent,
        buffer: ReplayBuffer | EpisodeReplay,
        noise: OrnsteinUhlenbeckNoise | GaussianNoise,
        rng: np.random.Generator,
        env: gymnasium.Env,
        eval_env: gymnasium.Env | None,
        normalizers: Sequence[Normalizer] = (),
    ) -> None:
        self.normalizers = tuple(normalizers)
        self.ckpt = ckpt
        self.fingerprint = fingerprint
        self.agent = agent
        self.buffer = buffer
        self.noise = noise
        self.rng = rng
        self.env = env
        self.eval_env = eval_env
        self.next_due = ckpt.every

    def due(self, env_steps: int) -> bool:
        """Whether a checkpoint is due at an episode end after ``env_steps`` env steps."""
        return env_steps >= self.next_due

    def save(self, progress: Progress) -> None:
        """Write the state and then its summary file (call at an episode end, before the reset)."""
        agent, buffer, noise, eval_env = self.agent, self.buffer, self.noise, self.eval_env
        n = buffer.size
        state = {
            "format": CHECKPOINT_FORMAT,
            "fingerprint": self.fingerprint,
            "n_steps": progress.n_steps,
            "n_updates": progress.n_updates,
            "critic_loss": progress.critic_loss,
            "mean_q": progress.mean_q,
            "eval_seeded": progress.eval_seeded,
            "elapsed_s": progress.elapsed(),
            "rng": copy.deepcopy(self.rng.bit_generator.state),
            "env_rng": _env_rng_state(self.env),
            "eval_env_rng": (
                _env_rng_state(eval_env) if eval_env is not None and progress.eval_seeded else None
            ),
            "nets": [
                net.params.copy()
                for net in (agent.actor, agent.critic, agent.target_actor, agent.target_critic)
            ],
            "adam": [(o.m.copy(), o.v.copy(), o.t) for o in (agent.actor_opt, agent.critic_opt)],
            "buffer": (buffer.data[:n].copy(), buffer.pos, n),
            "noise": None if not isinstance(noise, OrnsteinUhlenbeckNoise) else noise.state.copy(),
            "result": progress.result,
        }
        if self.normalizers:  # HER only: a flat run's file keeps the keys it always had
            state["normalizers"] = [n.state() for n in self.normalizers]
        path = self.ckpt.path
        atomic_write_bytes(path, pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL))
        summary = {
            "env_steps": progress.n_steps,
            "episodes": len(progress.result.episodes),
            "elapsed_s": state["elapsed_s"],
        }
        atomic_write_text(checkpoint_summary_path(path), json.dumps(summary) + "\n")
        self.next_due = self.ckpt.due_after(progress.n_steps)

    def restore(self, progress: Progress) -> bool:
        """Load this run's saved state into the learners and ``progress``, if there is one.

        Returns:
            True if the run resumes from a checkpoint, False if it starts afresh.
        """
        saved = load_state(self.ckpt, self.fingerprint)
        if saved is None:
            return False
        progress.n_steps, progress.n_updates = saved["n_steps"], saved["n_updates"]
        progress.critic_loss, progress.mean_q = saved["critic_loss"], saved["mean_q"]
        progress.eval_seeded = saved["eval_seeded"]
        progress.started = time.perf_counter() - saved["elapsed_s"]
        self.rng.bit_generator.state = saved["rng"]
        _set_env_rng_state(self.env, saved["env_rng"])
        if saved["eval_env_rng"] is not None and self.eval_env is not None:
            _set_env_rng_state(self.eval_env, saved["eval_env_rng"])
        agent = self.agent
        nets = (agent.actor, agent.critic, agent.target_actor, agent.target_critic)
        for net, params in zip(nets, saved["nets"], strict=True):
            net.params[:] = params
        for opt, (m, v, t) in zip((agent.actor_opt, agent.critic_opt), saved["adam"], strict=True):
            opt.m[:], opt.v[:], opt.t = m, v, t
        data, pos, n = saved["buffer"]
        self.buffer.data[:n] = data
        self.buffer.pos, self.buffer.size = pos, n
        if saved["noise"] is not None:
            self.noise.state[:] = saved["noise"]
        for norm, norm_state in zip(self.normalizers, saved.get("normalizers", ()), strict=True):
            norm.load(norm_state)
        progress.result = saved["result"]
        progress.result.resumed_at_steps.append(progress.n_steps)
        progress.result.wall_offset_s = saved["elapsed_s"]
        self.next_due = self.ckpt.due_after(progress.n_steps)
        return True
