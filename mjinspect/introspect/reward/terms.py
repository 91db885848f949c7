"""Reward terms: the info keys that sum to the reward, and the weight kwargs tied to them.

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
info omits: it shows up as ``constant``. The reward is of kind ``terms`` when the fitting subset
uses every candidate that is not an alias, or when no subset fits and no weighted sum of the info
values does either (Ant-v4's contact case: terms that fail to sum).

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
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import Env

from mjinspect.introspect.constructor import Kwarg
from mjinspect.introspect.report import SumCheck
from mjinspect.introspect.reward.tolerance import RELATIVE_TOLERANCE, tidy_constant
from mjinspect.introspect.rollout import RandomRollout, dict_keys, is_real_scalar, random_actions

__all__ = ["is_reward_like", "is_weight_kwarg", "decompose", "sum_check", "bind_weights"]

_TERM_TOKENS = frozenset({"reward", "rew", "cost", "penalty", "bonus"})
_WEIGHT_TOKENS = _TERM_TOKENS | {"weight"}
_REPLAY_STEPS = 32
_MAX_SUBSET_CANDIDATES = 16


def _tokens(name: str) -> set[str]:
    return {t for t in re.split(r"[^0-9a-z]+", name.lower()) if t}


def is_reward_like(key: str) -> bool:
    """Whether an ``info`` key's name marks it as a reward component (see the module docstring)."""
    return bool(_tokens(key) & _TERM_TOKENS)


def is_weight_kwarg(name: str, value: Any) -> bool:
    """Whether a constructor kwarg looks like a reward weight: a name token and a value that is
    neither a bool nor a string (Meta-World's ``reward_function_version="v2"`` is no weight)."""
    return bool(_tokens(name) & _WEIGHT_TOKENS) and not isinstance(
        value, (bool, np.bool_, str, bytes)
    )


# --------------------------------------------------------------------------- the sum check


def decompose(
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
    tolerance = RELATIVE_TOLERANCE * max(1.0, float(np.max(np.abs(rewards))))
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
    constant = tidy_constant(constant, tolerance) if fits else 0.0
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


def sum_check(data: RandomRollout) -> SumCheck:
    """The sums-to-reward check over a rollout's reward-like info keys (the module docstring)."""
    candidate_columns = [i for i, k in enumerate(data.info_keys) if is_reward_like(k)]
    candidates = tuple(data.info_keys[i] for i in candidate_columns)
    columns, constant, max_abs, ok = decompose(
        data.rewards, data.info_values[:, candidate_columns], candidates
    )
    summed = tuple(candidates[i] for i in columns)
    aliases = _aliases(data, summed)
    return SumCheck(
        steps=int(data.rewards.size),
        terms=summed,
        max_abs_residual=max_abs,
        constant=constant,
        ok=ok,
        candidates=candidates,
        aliases=aliases,
        note=_note(summed, candidates, aliases, constant, ok, max_abs),
    )


# --------------------------------------------------------------------------- weight binding


@dataclass(frozen=True)
class _Replay:
    observations: np.ndarray  # (n x obs_dim)
    rewards: np.ndarray  # (n,)
    terms: np.ndarray  # (n x len(keys)), NaN where a step lacked the key


def _replay(env: Env, actions: np.ndarray | None, names: tuple[str, ...], seed: int) -> _Replay:
    """Reset with ``seed`` and step the unwrapped env through ``actions``, never resetting."""
    env.action_space.seed(seed)
    env.reset(seed=seed)
    # The unwrapped step: wrappers keep their own counters, and nothing here may reset mid-replay.
    step, sample = env.unwrapped.step, env.action_space.sample
    keys = dict_keys(env)
    observations, rewards, terms = [], [], []
    nan = float("nan")
    for t in range(_REPLAY_STEPS):
        obs, reward, _, _, info = step(sample() if actions is None else actions[t])
        flat = np.asarray(obs, dtype=np.float64) if keys is None else keys.flatten(obs)
        observations.append(flat.ravel())
        rewards.append(float(reward))
        terms.append([info.get(k, nan) for k in names])
    return _Replay(
        np.asarray(observations), np.asarray(rewards), np.asarray(terms, dtype=np.float64)
    )


def bind_weights(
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
                and np.allclose(tb, 0.5 * ta, rtol=RELATIVE_TOLERANCE, atol=1e-12 * scale)
                and np.allclose(
                    b.rewards - a.rewards,
                    tb - ta,
                    rtol=RELATIVE_TOLERANCE,
                    atol=RELATIVE_TOLERANCE * scale,
                )
            ):
                matches[term].append(kw.name)
    return {t: names[0] for t, names in matches.items() if len(names) == 1}
