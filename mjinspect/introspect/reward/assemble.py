"""The reward report: one seeded random rollout, and every part of a `RewardReport` measured
from it by the other modules of `mjinspect.introspect.reward` (`reward_report`,
`reward_report_and_stats`).

The report's ``source`` is `mjinspect.introspect.source.env_source`'s: the source text of
``_get_obs``, ``step`` and ``reset_model`` and, recursively, of every method, property and
same-module function they reference (``self._get_rew``, ``self.control_cost``,
``self.healthy_reward``, ``self.is_healthy``, ``mass_center`` …), as defined on the env's class or
its ``MujocoEnv`` bases; the generic ``gymnasium.Env`` API (``render``, ``close`` …) is not
followed.
"""

from __future__ import annotations

import numpy as np
from gymnasium import Env

from mjinspect.introspect.constructor import constructor_arguments, max_episode_steps, plain
from mjinspect.introspect.physics import find_physics
from mjinspect.introspect.report import (
    InfoValue,
    RewardKind,
    RewardReport,
    RewardTerm,
    RolloutStats,
    Termination,
    TermStats,
)
from mjinspect.introspect.reward.failures import failure
from mjinspect.introspect.reward.goal import goal_function, goal_reward
from mjinspect.introspect.reward.info_fit import info_fit
from mjinspect.introspect.reward.summary import declared_range, reward_kind, summary_text
from mjinspect.introspect.reward.termination import termination_facts
from mjinspect.introspect.reward.terms import bind_weights, is_weight_kwarg, sum_check
from mjinspect.introspect.rollout import RandomRollout, random_rollout, summarize
from mjinspect.introspect.source import env_source

__all__ = ["reward_report", "reward_report_and_stats"]


def _stats(values: np.ndarray) -> TermStats:
    return TermStats(
        mean=float(np.mean(values)),
        std=float(np.std(values)),
        min=float(np.min(values)),
        max=float(np.max(values)),
    )


def _report(env: Env, data: RandomRollout, seed: int, episodes: int | None) -> RewardReport:
    problems: list[str] = [] if data.stopped is None else [f"the rollout: {data.stopped}"]
    try:
        kwargs = constructor_arguments(env)
    except TypeError:  # not a MujocoEnv: no constructor kwargs to read
        kwargs = {}
    check = sum_check(data)
    candidates, summed = check.candidates, check.terms
    try:
        termination = termination_facts(env, data, kwargs, max_episode_steps(env), episodes)
    except Exception as exc:  # the env's own code, stepping on for more episodes
        problems.append(failure("termination facts", exc))
        termination = Termination(
            terminate_when_unhealthy=None,
            healthy_ranges={},
            max_episode_steps=max_episode_steps(env),
            reset_noise_scale=None,
            episodes=0,
            early_termination_fraction=float("nan"),
        )
    weights = {
        name: plain(kw.value) for name, kw in kwargs.items() if is_weight_kwarg(name, kw.value)
    }
    goal = None
    compute = goal_function(env) if data.obs_keys is not None else None
    if compute is not None:
        goal, found = goal_reward(compute, data, seed)
        problems.extend(found)
    kind, fit = reward_kind(goal, candidates, check, lambda: info_fit(data))
    terms: tuple[RewardTerm, ...] = ()
    info_values: tuple[InfoValue, ...] = ()
    if kind is RewardKind.TERMS:
        try:
            bound = bind_weights(env, kwargs, summed, seed)
        except Exception as exc:  # the env's own code, replaying with a changed weight
            problems.append(failure("tying terms to weight kwargs", exc))
            bound = {}
        index = {k: i for i, k in enumerate(data.info_keys)}
        terms = tuple(
            RewardTerm(
                key=key,
                weight_kwarg=bound.get(key),
                weight=float(weights[bound[key]]) if key in bound else None,
                stats=_stats(data.info_values[:, index[key]]),
            )
            for key in summed
        )
    else:
        info_values = tuple(
            InfoValue(key=k, stats=_stats(data.info_values[:, i]))
            for i, k in enumerate(data.info_keys)
        )
    try:
        source = env_source(env)
    except TypeError:  # not a MujocoEnv: its code is not followed
        source = {}
    except Exception as exc:  # a property of the env's own code raised while being read
        problems.append(failure("reading the env's source", exc))
        source = {}
    try:
        declared = declared_range(env, find_physics(env))
    except Exception as exc:
        problems.append(failure("looking for a declared reward range", exc))
        declared = None
    reward_stats = _stats(data.rewards)
    return RewardReport(
        terms=terms,
        weights=weights,
        sum_check=check,
        termination=termination,
        reward_stats=reward_stats,
        source=source,
        kind=kind,
        summary=summary_text(kind, data, reward_stats, check, goal, fit, declared),
        goal=goal,
        info_values=info_values,
        info_fit=fit,
        info_keys=data.all_info_keys,
        declared_range=None if declared is None else declared[0],
        declared_by=None if declared is None else declared[1],
        not_computed=tuple(problems),
    )


def _check_args(env: Env, steps: int, episodes: int | None) -> None:
    if steps < 1:
        raise ValueError(f"steps must be at least 1, got {steps}")
    if episodes is not None and episodes < 1:
        raise ValueError(f"episodes must be at least 1 or None, got {episodes}")
    if find_physics(env) is None:
        raise TypeError(
            "env must hold MuJoCo physics (a MujocoEnv, a MujocoRobotEnv, a dm_control Physics "
            f"…); {type(env.unwrapped).__name__} holds no MjModel/MjData"
        )


def reward_report(
    env: Env, *, steps: int = 1_000, seed: int = 0, episodes: int | None = None
) -> RewardReport:
    """Reward terms, weights, the sums-to-reward check and termination facts of a MuJoCo env.

    A seeded uniform-random policy (`mjinspect.introspect.rollout.random_rollout`: the same actions
    and episodes as `mjinspect.introspect.rollout.rollout_stats` with the same seed) runs ``steps``
    steps on ``env``, resetting on ``terminated``/``truncated``; `mjinspect.introspect.reward.terms`
    says how terms and weights are derived from it, `mjinspect.introspect.reward.termination`
    the termination facts.

    Args:
        env: the env returned by ``gymnasium.make`` (wrappers included), or any env holding
            MuJoCo physics (`mjinspect.introspect.physics.find_physics`). It is stepped and reset
            (reset it again before further use); its reward-weight attributes are changed during the
            weight replays and restored afterwards.
        steps: rollout length for the sum check and the statistics; at least 1. The default
            ends at least one episode of every Gymnasium MuJoCo task (time limits ≤ 1000) and
            keeps Humanoid well under a second.
        seed: seeds the actions, the first reset and ``env.action_space``.
        episodes: if given, the rollout continues past ``steps`` (the extra steps count only for
            termination) until this many episodes have ended, or at most ``episodes`` times the
            time limit more steps, and the early-termination fraction is over the first
            ``episodes`` episodes; if ``None``, over the episodes that ended within ``steps``.

    Returns:
        `RewardReport`. ``kind`` says how the reward is explained and ``summary`` says it in one
        sentence. For kind ``terms``, ``terms`` are the info keys the sum check chose, with
        per-step statistics and the weight kwarg tied to each by experiment (else ``None``);
        otherwise ``terms`` is empty, ``info_values`` holds every scalar info value and
        ``goal``/``info_fit`` what was found. ``sum_check`` is computed for every kind.

    Raises:
        TypeError: the env holds no MuJoCo physics.
        ValueError: ``steps`` or ``episodes`` is below 1.
    """
    _check_args(env, steps, episodes)
    data = random_rollout(env, steps=steps, seed=seed, record_info=True)
    return _report(env, data, seed, episodes)


def reward_report_and_stats(
    env: Env, *, steps: int = 1_000, seed: int = 0, episodes: int | None = None
) -> tuple[RewardReport, RolloutStats]:
    """`reward_report` and `mjinspect.introspect.rollout.rollout_stats` from one rollout, for half
    the time.

    The result equals ``(reward_report(env, steps=steps, seed=seed, episodes=episodes),
    rollout_stats(env, steps=steps, seed=seed))`` except for the measured ``steps_per_second``.

    Args:
        env: as for `reward_report`.
        steps: as for both.
        seed: as for both.
        episodes: as for `reward_report`.

    Returns:
        ``(RewardReport, RolloutStats)``.

    Raises:
        TypeError: the env holds no MuJoCo physics.
        ValueError: ``steps`` or ``episodes`` is below 1.
    """
    _check_args(env, steps, episodes)
    data = random_rollout(env, steps=steps, seed=seed, record_info=True)
    stats = summarize(data, seed=seed)
    return _report(env, data, seed, episodes), stats
