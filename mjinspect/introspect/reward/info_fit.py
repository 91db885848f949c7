"""Info values: the weighted sums of an env's scalar info values that equal its reward.

When the reward-like candidates of the sum check (`mjinspect.introspect.reward.terms`) fit only by
leaving others out, or no subset fits, the info keys are not terms of a sum: Meta-World reports
``near_object``, ``grasp_success``, ``grasp_reward``, ``in_place_reward``, ``obj_to_target``,
``unscaled_reward`` and ``success``, and its reward equals ``unscaled_reward`` (and
``10 · in_place_reward`` for reach-v3). Every real scalar info value is then fitted: constant
columns and duplicates are set aside, least squares ``reward ≈ Σ wᵢ·infoᵢ + c`` is tried over every
subset of the rest, smallest first (up to 10 keys; beyond, subsets of up to 3 keys and all of them),
and the smallest subsets that fit within the tolerance (`mjinspect.introspect.reward.tolerance`) are
reported (`InfoFit`: no constant first, then unit weights). If one does, the kind is ``info``; if
none does and there are no candidates, the kind is ``none`` and the summary says plainly that the
env reports no reward terms, with the range the reward was observed in (Adroit's info carries only
``success``).
"""

from __future__ import annotations

import itertools

import numpy as np

from mjinspect.introspect.report import InfoFit, WeightedSum
from mjinspect.introspect.reward.tolerance import RELATIVE_TOLERANCE, tidy_constant, tidy_number
from mjinspect.introspect.rollout import RandomRollout

__all__ = ["info_fit", "info_note"]

_MAX_FIT_KEYS = 10  # every subset up to this many keys; beyond, subsets of up to 3 and all


def _weighted_sum(
    rewards: np.ndarray, values: np.ndarray, keys: tuple[str, ...], columns: tuple[int, ...]
) -> WeightedSum:
    """Least squares ``rewards ≈ values[:, columns] @ w + c``; weights and constant tidied, the
    residual taken with the tidied numbers (a fit that needs 10.000000000000002 is a fit of 10).
    """
    design = np.column_stack((values[:, list(columns)], np.ones(rewards.size)))
    solution = np.linalg.lstsq(design, rewards, rcond=None)[0]
    weights = [tidy_number(w) for w in solution[:-1]]
    tolerance = RELATIVE_TOLERANCE * max(1.0, float(np.max(np.abs(rewards))))
    constant = tidy_constant(float(solution[-1]), tolerance)
    residual = rewards - values[:, list(columns)] @ np.asarray(weights) - constant
    if np.max(np.abs(residual)) > tolerance:  # the tidied numbers lose the fit: keep the exact
        weights, constant = [float(w) for w in solution[:-1]], float(solution[-1])
        residual = rewards - design @ solution
    return WeightedSum(
        keys=tuple(keys[i] for i in columns),
        weights=tuple(weights),
        constant=constant,
        max_abs_residual=float(np.max(np.abs(residual))),
    )


def info_fit(data: RandomRollout) -> InfoFit | None:
    """Which weighted sums of the scalar info values equal the reward (`InfoFit`); None when
    the rollout recorded no scalar info value."""
    if not data.info_keys:
        return None
    rewards = data.rewards
    tolerance = RELATIVE_TOLERANCE * max(1.0, float(np.max(np.abs(rewards))))
    values = np.nan_to_num(data.info_values, nan=0.0)
    constants: dict[str, float] = {}
    duplicates: dict[str, str] = {}
    kept: list[int] = []
    for i, key in enumerate(data.info_keys):
        column = values[:, i]
        if np.all(column == column[0]):
            constants[key] = float(column[0])
            continue
        twin = next((j for j in kept if np.array_equal(values[:, j], column)), None)
        if twin is not None:
            duplicates[key] = data.info_keys[twin]
            continue
        kept.append(i)
    keys = tuple(data.info_keys[i] for i in kept)
    columns = values[:, kept]
    full = _weighted_sum(rewards, columns, keys, tuple(range(len(keys))))
    fits: list[WeightedSum] = []
    if full.max_abs_residual <= tolerance:
        n = len(keys)
        sizes = range(n + 1) if n <= _MAX_FIT_KEYS else (*range(4), n)
        for size in sizes:
            for subset in itertools.combinations(range(n), size):
                fit = _weighted_sum(rewards, columns, keys, subset)
                if fit.max_abs_residual <= tolerance:
                    fits.append(fit)
            if fits:
                break

    def rank(fit: WeightedSum) -> tuple:
        unit = sum(w != 1 for w in fit.weights)
        return (fit.constant != 0, unit, [keys.index(k) for k in fit.keys])

    fits.sort(key=rank)
    return InfoFit(
        keys=keys,
        ok=bool(fits),
        fits=tuple(fits),
        closest=None if fits else full,
        duplicates=duplicates,
        constants=constants,
    )


def _sum_text(fit: WeightedSum) -> str:
    parts = []
    for key, weight in zip(fit.keys, fit.weights, strict=True):
        term = key if weight == 1 else f"−{key}" if weight == -1 else f"{weight:g}·{key}"
        parts.append(term)
    text = " + ".join(parts).replace("+ −", "− ")
    if fit.constant:
        sign = "+" if fit.constant > 0 else "−"
        text = f"{text} {sign} {abs(fit.constant):g}" if text else f"{fit.constant:g}"
    return text or "0"


def info_note(fit: InfoFit, steps: int) -> str:
    if fit.ok:
        best, *others = fit.fits
        text = f"reward = {_sum_text(best)} at every one of {steps} steps"
        if others:
            text += " (equally: " + "; ".join(f"reward = {_sum_text(f)}" for f in others) + ")"
    else:
        text = (
            "no weighted sum of the info values (" + ", ".join(fit.keys) + ") plus a constant "
            f"equals the reward (least squares over all of them leaves up to "
            f"{fit.closest.max_abs_residual:.3g})"
            if fit.closest is not None and fit.keys
            else "the info values are constant over the rollout"
        )
    if fit.duplicates:
        text += "; " + ", ".join(f"{k} equals {v}" for k, v in fit.duplicates.items())
    if fit.constants:
        text += "; constant over the rollout: " + ", ".join(
            f"{k} = {v:g}" for k, v in fit.constants.items()
        )
    return text
