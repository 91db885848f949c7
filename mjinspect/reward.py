"""Reward terms, their weights, the sums-to-reward check, and termination/reset facts of an env.

Everything here is measured on the live env (any Gymnasium env whose unwrapped env is a
``gymnasium.envs.mujoco.MujocoEnv``), never looked up in a per-env table.

**Terms.** Gymnasium's MuJoCo envs report reward components in the ``info`` dict of each step, but
under no single convention: v5 uses ``reward_forward``, ``reward_ctrl``, ``reward_contact``,
``reward_survive``, ``reward_dist``, ``reward_near``, ``reward_linup``, ``reward_quadctrl``,
``reward_impact``; InvertedDoublePendulum-v5 adds ``distance_penalty`` and ``velocity_penalty``;
v4 uses ``reward_run``, ``reward_fwd``, ``reward_linvel``, ``reward_alive``, ``forward_reward`` (a
duplicate of ``reward_forward``) and ``x_velocity`` (equal to the forward term when its weight is
1); Hopper-v4, Walker2d-v4, InvertedPendulum-v4 and InvertedDoublePendulum-v4 report no reward
terms at all. The rule used here: a *candidate* is a real scalar ``info`` key whose name, split at
``_`` and other non-alphanumerics, contains one of the tokens ``reward``, ``rew``, ``cost``,
``penalty``, ``bonus`` (`is_reward_like`). Which candidates make up the reward is then decided from
data: every subset (coefficient 1 each) plus a free constant is tested against the reward over a
seeded random rollout, and a subset *fits* when ``|reward - sum(subset) - constant| <= 1e-6 ·
max(1, max |reward|)`` at every step. Among fitting subsets the one with no constant wins, then the
larger one (a term that happened to be zero still belongs to the sum), then the one with more
``reward*``-prefixed keys (so ``reward_forward`` beats its duplicate ``forward_reward``), then
``info`` order. Any scalar info key outside the sum that equals a summed term at every step is
reported as an alias. If no subset fits, the closest is reported with ``ok=False``: Hopper-v4 has
no candidates, and Ant-v4 with ``use_contact_forces=True`` overwrites ``reward_ctrl`` with the
contact cost, so its info genuinely does not add up. HumanoidStandup's reward has a ``+1`` that
info omits: it shows up as ``constant``.

**Weights.** Constructor kwargs come from the ``__init__`` signatures of the unwrapped env's class
and its ``MujocoEnv`` subclass bases; the value in use is the instance attribute ``_<name>`` (or a
plain ``<name>`` data attribute) if the env stored one, else ``env.spec.kwargs``, else the
signature default. A kwarg is *weight-like* when its name has one of the tokens ``weight``,
``reward``, ``cost``, ``penalty``, ``bonus``. A term is tied to a weight kwarg only by experiment:
the stored attribute is changed in place, the same seeded actions are replayed from the same
seeded reset, and the tie holds when the observations are unchanged (the weight does not touch the
dynamics), the term scales exactly with the weight, and the reward changes by exactly the term's
change. HumanoidStandup-v5's ``uph_cost_weight``, for instance, is accepted but never used by its
reward, and stays untied.

**Termination and reset.** ``terminate_when_unhealthy``, every ``healthy_*_range`` kwarg,
``reset_noise_scale`` (values in use, as above), ``max_episode_steps`` from the spec or the
``TimeLimit`` wrapper, and the fraction of random-policy episodes that end by termination rather
than truncation.

**Source.** The source text of ``_get_obs``, ``step`` and ``reset_model`` and, recursively, of every
method, property and same-module function they reference (``self._get_rew``,
``self.control_cost``, ``self.healthy_reward``, ``self.is_healthy``, ``mass_center`` …), as
defined on the env's class or its ``MujocoEnv`` bases; the generic ``gymnasium.Env`` API
(``render``, ``close`` …) is not followed.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import Env

from mjinspect.constructor import (
    Kwarg,
    constructor_arguments,
    max_episode_steps,
    plain,
    unwrapped_mujoco_env,
)
from mjinspect.report import (
    RewardReport,
    RewardTerm,
    RolloutStats,
    SumCheck,
    Termination,
    TermStats,
)
from mjinspect.source import env_source
from mjinspect.stats import (
    RandomRollout,
    episode_bounds,
    is_real_scalar,
    random_actions,
    random_rollout,
    summarize,
)

__all__ = [
    "reward_report",
    "reward_report_and_stats",
    "is_reward_like",
    "is_weight_kwarg",
]

_TERM_TOKENS = frozenset({"reward", "rew", "cost", "penalty", "bonus"})
_WEIGHT_TOKENS = _TERM_TOKENS | {"weight"}
_RELATIVE_TOLERANCE = 1e-6
_REPLAY_STEPS = 32
_MAX_SUBSET_CANDIDATES = 16


def _tokens(name: str) -> set[str]:
    return {t for t in re.split(r"[^0-9a-z]+", name.lower()) if t}


def is_reward_like(key: str) -> bool:
    """Whether an ``info`` key's name marks it as a reward component (see the module docstring)."""
    return bool(_tokens(key) & _TERM_TOKENS)


def is_weight_kwarg(name: str, value: Any) -> bool:
    """Whether a constructor kwarg looks like a reward weight: a name token and a non-bool value."""
    return bool(_tokens(name) & _WEIGHT_TOKENS) and not isinstance(value, (bool, np.bool_))


# --------------------------------------------------------------------------- the sum check


def _stats(values: np.ndarray) -> TermStats:
    return TermStats(
        mean=float(np.mean(values)),
        std=float(np.std(values)),
        min=float(np.min(values)),
        max=float(np.max(values)),
    )


def _tidy(constant: float, tolerance: float) -> float:
    # Twelve significant digits: far below the tolerance, and +1 reads as 1.0, not 0.9999999999998.
    return 0.0 if abs(constant) <= tolerance else float(f"{constant:.12g}")


def _decompose(
    rewards: np.ndarray, values: np.ndarray, keys: tuple[str, ...]
) -> tuple[tuple[int, ...], float, float, bool]:
    """Choose the candidate columns whose sum (plus a constant) is the reward.

    Args:
        rewards: ``(steps,)``.
        values: ``(steps x n)``, one column per candidate key.
        keys: the ``n`` candidate keys.

    Returns:
        ``(columns, constant, max_abs_residual, ok)``.
    """
    tolerance = _RELATIVE_TOLERANCE * max(1.0, float(np.max(np.abs(rewards))))
    n = len(keys)
    if n > _MAX_SUBSET_CANDIDATES:
        # Too many subsets to try: test only all of them and the reward*-prefixed ones.
        prefixed = sum(1 << i for i, k in enumerate(keys) if k.startswith("reward"))
        masks = np.array(sorted({0, (1 << n) - 1, prefixed}), dtype=np.int64)
    else:
        masks = np.arange(1 << n, dtype=np.int64)
    prefixed_bits = np.array([k.startswith("reward") for k in keys], dtype=bool)
    best: tuple | None = None
    for chunk in np.array_split(masks, max(1, masks.size // 256)):
        selection = ((chunk[:, None] >> np.arange(n)) & 1).astype(np.float64)  # (m x n)
        residual = rewards[:, None] - values @ selection.T  # (steps x m)
        constants = residual.mean(axis=0)
        deviation = np.max(np.abs(residual - constants), axis=0)
        deviation = np.where(np.isnan(deviation), np.inf, deviation)
        for j, mask in enumerate(chunk.tolist()):
            columns = tuple(i for i in range(n) if mask >> i & 1)
            fits = deviation[j] <= tolerance
            has_constant = abs(constants[j]) > tolerance
            # Lower is better: fitting, no constant, more terms, more reward*-keys, info order.
            rank = (
                not fits,
                0.0 if fits else float(deviation[j]),
                fits and has_constant,
                -len(columns),
                -int(prefixed_bits[list(columns)].sum()),
                columns,
            )
            if best is None or rank < best[0]:
                best = (rank, columns, float(constants[j]))
    assert best is not None
    _, columns, constant = best
    # A constant is claimed only as part of a fit; a failed check reports the plain residual.
    fits = not best[0][0]
    constant = _tidy(constant, tolerance) if fits else 0.0
    residual = rewards - values[:, list(columns)].sum(axis=1) - constant
    max_abs = float(np.max(np.abs(residual)))
    return columns, constant, max_abs, bool(max_abs <= tolerance)


def _aliases(data: RandomRollout, summed: tuple[str, ...]) -> dict[str, str]:
    # Another key equal to a summed term at every step is a duplicate, not a further term.
    aliases: dict[str, str] = {}
    index = {k: i for i, k in enumerate(data.info_keys)}
    for key in data.info_keys:
        if key in summed:
            continue
        column = data.info_values[:, index[key]]
        if not np.any(column != 0):
            continue
        for term in summed:
            if np.allclose(column, data.info_values[:, index[term]], rtol=1e-12, atol=0.0):
                aliases[key] = term
                break
    return aliases


def _note(
    summed: tuple[str, ...],
    candidates: tuple[str, ...],
    aliases: dict[str, str],
    constant: float,
    ok: bool,
    max_abs: float,
) -> str:
    if not candidates:
        text = "info reports no reward-like keys, so the reward cannot be decomposed from info"
        if ok:
            text += f"; the reward was the constant {constant:g} at every step"
        return text + "."
    terms = " + ".join(summed) if summed else "nothing"
    if ok:
        text = f"reward = {terms}"
        if constant:
            text += f" + {constant:g} (a constant info does not report)"
    else:
        text = (
            "no subset of the reward-like info keys (" + ", ".join(candidates) + "), each with "
            "coefficient 1 plus a constant, sums to the reward; the closest, " + terms + ", "
            f"leaves a residual up to {max_abs:.3g}"
        )
    if aliases:
        groups: dict[str, list[str]] = {}
        for key, term in aliases.items():
            groups.setdefault(term, []).append(key)
        text += "; " + "; ".join(
            f"{', '.join(keys)} {'equals' if len(keys) == 1 else 'equal'} {term} at every step"
            for term, keys in groups.items()
        )
    unused = [k for k in candidates if k not in summed and k not in aliases]
    if unused:
        text += "; left out of the sum: " + ", ".join(unused)
    return text + "."


# --------------------------------------------------------------------------- weight binding


@dataclass(frozen=True)
class _Replay:
    observations: np.ndarray  # (n x obs_dim)
    rewards: np.ndarray  # (n,)
    terms: np.ndarray  # (n x len(keys)), NaN where a step lacked the key


def _replay(env: Env, actions: np.ndarray | None, keys: tuple[str, ...], seed: int) -> _Replay:
    """Reset with ``seed`` and step the unwrapped env through ``actions``, never resetting."""
    env.action_space.seed(seed)
    env.reset(seed=seed)
    # The unwrapped step: wrappers keep their own counters, and nothing here may reset mid-replay.
    step, sample = env.unwrapped.step, env.action_space.sample
    observations, rewards, terms = [], [], []
    nan = float("nan")
    for t in range(_REPLAY_STEPS):
        obs, reward, _, _, info = step(sample() if actions is None else actions[t])
        observations.append(np.asarray(obs, dtype=np.float64).ravel())
        rewards.append(float(reward))
        terms.append([info.get(k, nan) for k in keys])
    return _Replay(
        np.asarray(observations), np.asarray(rewards), np.asarray(terms, dtype=np.float64)
    )


def _bind_weights(
    env: Env, kwargs: dict[str, Kwarg], terms: tuple[str, ...], seed: int
) -> dict[str, str]:
    """Tie each info term to the weight kwarg it is proportional to, by replaying with it changed.

    Returns:
        ``{term: kwarg}`` for the terms tied to exactly one weight kwarg.
    """
    inner = env.unwrapped
    weights = [
        kw
        for kw in kwargs.values()
        if kw.attribute is not None
        and is_weight_kwarg(kw.name, kw.value)
        and is_real_scalar(kw.value)
    ]
    if not weights or not terms:
        return {}
    actions = random_actions(env, _REPLAY_STEPS, np.random.default_rng(seed))
    base = _replay(env, actions, terms, seed)
    matches: dict[str, list[str]] = {t: [] for t in terms}
    for kw in weights:
        assert kw.attribute is not None
        value = float(kw.value)
        # Halving, not doubling: a cost clipped from above (Humanoid-v5's contact_cost_range)
        # stays below its clip, so the proportionality can show.
        high = value if value != 0 else 1.0
        low = 0.5 * high
        runs = {value: base}
        try:
            for trial in (high, low):
                if trial not in runs:
                    setattr(inner, kw.attribute, trial)
                    runs[trial] = _replay(env, actions, terms, seed)
        finally:
            setattr(inner, kw.attribute, kw.value)
        a, b = runs[high], runs[low]
        if not np.array_equal(a.observations, b.observations):
            continue  # the kwarg changes the dynamics: not a pure weight
        for i, term in enumerate(terms):
            ta, tb = a.terms[:, i], b.terms[:, i]
            scale = max(1.0, float(np.max(np.abs(ta))))
            if (
                np.any(ta != 0)
                and np.allclose(tb, 0.5 * ta, rtol=_RELATIVE_TOLERANCE, atol=1e-12 * scale)
                and np.allclose(
                    b.rewards - a.rewards,
                    tb - ta,
                    rtol=_RELATIVE_TOLERANCE,
                    atol=_RELATIVE_TOLERANCE * scale,
                )
            ):
                matches[term].append(kw.name)
    return {t: names[0] for t, names in matches.items() if len(names) == 1}


# --------------------------------------------------------------------------- the report


def _termination(
    env: Env,
    data: RandomRollout,
    kwargs: dict[str, Kwarg],
    limit: int | None,
    episodes: int | None,
) -> Termination:
    terminated, truncated = [data.terminated], [data.truncated]
    if episodes is not None:
        # Continue the same policy (same generator) until ``episodes`` episodes have ended.
        ended = int(np.count_nonzero(data.terminated | data.truncated))
        budget = episodes * (limit or data.rewards.size)
        step, reset, sample = env.step, env.reset, env.action_space.sample
        if data.terminated[-1] or data.truncated[-1]:
            reset()
        while ended < episodes and budget > 0:
            chunk = min(budget, 1_000)
            budget -= chunk
            actions = random_actions(env, chunk, data.rng)
            term_flags = np.zeros(chunk, dtype=bool)
            trunc_flags = np.zeros(chunk, dtype=bool)
            for t in range(chunk):
                _, _, term, trunc, _ = step(sample() if actions is None else actions[t])
                if term or trunc:
                    term_flags[t], trunc_flags[t] = term, trunc
                    ended += 1
                    reset()
                    if ended >= episodes:
                        break
            terminated.append(term_flags)
            truncated.append(trunc_flags)
    done_terminated = np.concatenate(terminated)
    done_truncated = np.concatenate(truncated)
    starts, lengths = episode_bounds(done_terminated | done_truncated)
    ends = (starts + lengths - 1)[:episodes]
    early = done_terminated[ends] & ~done_truncated[ends]
    unhealthy = kwargs.get("terminate_when_unhealthy")
    noise = kwargs.get("reset_noise_scale")
    return Termination(
        terminate_when_unhealthy=None if unhealthy is None else bool(unhealthy.value),
        healthy_ranges={
            name: plain(kw.value)
            for name, kw in kwargs.items()
            if name.startswith("healthy_") and name.endswith("_range")
        },
        max_episode_steps=limit,
        reset_noise_scale=None if noise is None else float(noise.value),
        episodes=int(ends.size),
        early_termination_fraction=float(early.mean()) if ends.size else float("nan"),
    )


def _report(env: Env, data: RandomRollout, seed: int, episodes: int | None) -> RewardReport:
    kwargs = constructor_arguments(env)
    candidate_columns = [i for i, k in enumerate(data.info_keys) if is_reward_like(k)]
    candidates = tuple(data.info_keys[i] for i in candidate_columns)
    columns, constant, max_abs, ok = _decompose(
        data.rewards, data.info_values[:, candidate_columns], candidates
    )
    summed = tuple(candidates[i] for i in columns)
    aliases = _aliases(data, summed)
    sum_check = SumCheck(
        steps=int(data.rewards.size),
        terms=summed,
        max_abs_residual=max_abs,
        constant=constant,
        ok=ok,
        candidates=candidates,
        aliases=aliases,
        note=_note(summed, candidates, aliases, constant, ok, max_abs),
    )
    termination = _termination(env, data, kwargs, max_episode_steps(env), episodes)
    weights = {
        name: plain(kw.value) for name, kw in kwargs.items() if is_weight_kwarg(name, kw.value)
    }
    bound = _bind_weights(env, kwargs, summed, seed)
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
    return RewardReport(
        terms=terms,
        weights=weights,
        sum_check=sum_check,
        termination=termination,
        reward_stats=_stats(data.rewards),
        source=env_source(env),
    )


def _check_args(env: Env, steps: int, episodes: int | None) -> None:
    if steps < 1:
        raise ValueError(f"steps must be at least 1, got {steps}")
    if episodes is not None and episodes < 1:
        raise ValueError(f"episodes must be at least 1 or None, got {episodes}")
    unwrapped_mujoco_env(env)


def reward_report(
    env: Env, *, steps: int = 1_000, seed: int = 0, episodes: int | None = None
) -> RewardReport:
    """Reward terms, weights, the sums-to-reward check and termination facts of a MuJoCo env.

    A seeded uniform-random policy (`mjinspect.stats.random_rollout`: the same actions and
    episodes as `mjinspect.stats.rollout_stats` with the same seed) runs ``steps`` steps on
    ``env``, resetting on ``terminated``/``truncated``; the module docstring says how terms,
    weights and termination facts are derived from it.

    Args:
        env: the env returned by ``gymnasium.make`` (wrappers included), or any env whose
            unwrapped env is a ``MujocoEnv``. It is stepped and reset (reset it again before
            further use); its reward-weight attributes are changed during the weight replays
            and restored afterwards.
        steps: rollout length for the sum check and the statistics; at least 1. The default
            ends at least one episode of every Gymnasium MuJoCo task (time limits ≤ 1000) and
            keeps Humanoid well under a second.
        seed: seeds the actions, the first reset and ``env.action_space``.
        episodes: if given, the rollout continues past ``steps`` (the extra steps count only for
            termination) until this many episodes have ended, or at most ``episodes`` times the
            time limit more steps, and the early-termination fraction is over the first
            ``episodes`` episodes; if ``None``, over the episodes that ended within ``steps``.

    Returns:
        `RewardReport`. ``terms`` are the info keys the sum check chose, with per-step
        statistics and the weight kwarg tied to each by experiment (else ``None``);
        ``sum_check.note`` says in one sentence what was found.

    Raises:
        TypeError: the unwrapped env is not a ``MujocoEnv``.
        ValueError: ``steps`` or ``episodes`` is below 1.
    """
    _check_args(env, steps, episodes)
    data = random_rollout(env, steps=steps, seed=seed, record_info=True)
    return _report(env, data, seed, episodes)


def reward_report_and_stats(
    env: Env, *, steps: int = 1_000, seed: int = 0, episodes: int | None = None
) -> tuple[RewardReport, RolloutStats]:
    """`reward_report` and `mjinspect.stats.rollout_stats` from one rollout, for half the time.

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
        TypeError: the unwrapped env is not a ``MujocoEnv``.
        ValueError: ``steps`` or ``episodes`` is below 1.
    """
    _check_args(env, steps, episodes)
    data = random_rollout(env, steps=steps, seed=seed, record_info=True)
    stats = summarize(data, seed=seed)
    return _report(env, data, seed, episodes), stats
