"""The kind of an env's reward and the one sentence that says it.

The kind is ``goal`` for a goal-conditioned ``compute_reward``
(`mjinspect.introspect.reward.goal`); ``terms`` when the fitting subset of the sum check
(`mjinspect.introspect.reward.terms`) uses every candidate that is not an alias, or when no subset
fits and no weighted sum of the info values does either; ``info`` when a weighted sum of the info
values fits (`mjinspect.introspect.reward.info_fit`); otherwise ``none``, and the summary says
plainly that the env reports no reward terms, with the range the reward was observed in. A
dm_control suite task (found as a ``dm_control.suite`` task next to the physics) declares rewards
in [0, 1] per step: the summary says whether the rollout stayed inside.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from gymnasium import Env

from mjinspect.introspect.physics import Physics
from mjinspect.introspect.report import GoalReward, InfoFit, RewardKind, SumCheck, TermStats
from mjinspect.introspect.reward.info_fit import info_note
from mjinspect.introspect.rollout import RandomRollout

__all__ = ["declared_range", "summary_text", "reward_kind"]


def declared_range(env: Env, physics: Physics | None) -> tuple[tuple[float, float], str] | None:
    """A per-step reward range the env's family declares: dm_control's suite, whose tasks all
    return rewards in [0, 1], found as a ``dm_control.suite`` task held next to the physics."""
    if physics is None or not physics.path:
        return None
    holder: Any = env.unwrapped
    for part in filter(None, physics.path.rpartition(".")[0].split(".")):
        holder = getattr(holder, part, None)
    for name in ("_task", "task"):
        task = getattr(holder, name, None)
        if task is not None and type(task).__module__.startswith("dm_control.suite"):
            return (0.0, 1.0), "dm_control's suite"
    return None


def _range_text(stats: TermStats, steps: int) -> str:
    return f"reward observed in [{stats.min:.4g}, {stats.max:.4g}] over {steps} steps"


def summary_text(
    kind: RewardKind,
    data: RandomRollout,
    reward_stats: TermStats,
    sum_check: SumCheck,
    goal: GoalReward | None,
    fit: InfoFit | None,
    declared: tuple[tuple[float, float], str] | None,
) -> str:
    steps = int(data.rewards.size)
    if kind is RewardKind.GOAL:
        assert goal is not None
        return goal.note
    if kind is RewardKind.TERMS:
        return sum_check.note or ""
    if kind is RewardKind.INFO:
        assert fit is not None
        return (
            "the env reports info values, not reward terms ("
            + ", ".join(data.info_keys)
            + "); "
            + info_note(fit, steps)
            + "."
        )
    constant = reward_stats.min == reward_stats.max
    text = "the env reports no reward terms in info"
    if data.all_info_keys:
        text += " (its info: " + ", ".join(data.all_info_keys) + ")"
    text += "; " + (
        f"the reward was {reward_stats.min:.4g} at every one of {steps} steps"
        if constant
        else _range_text(reward_stats, steps)
    )
    if declared is not None:
        (low, high), who = declared
        inside = low <= reward_stats.min and reward_stats.max <= high
        where = "within" if inside else "OUTSIDE"
        text += f", {where} [{low:g}, {high:g}], the per-step range {who} declares"
    if fit is not None and fit.keys and not constant and fit.closest is not None:
        text += (
            "; no weighted sum of " + ", ".join(fit.keys) + " plus a constant equals it "
            f"(the closest leaves up to {fit.closest.max_abs_residual:.3g})"
        )
    return text + "."


def reward_kind(
    goal: GoalReward | None,
    candidates: tuple[str, ...],
    sum_check: SumCheck,
    fit: Callable[[], InfoFit | None],
) -> tuple[RewardKind, InfoFit | None]:
    """The kind of the reward, and the info fit when it was needed (``fit`` computes it)."""
    if goal is not None:
        return RewardKind.GOAL, None
    unused = [k for k in candidates if k not in sum_check.terms and k not in sum_check.aliases]
    if candidates and sum_check.ok and not unused:
        return RewardKind.TERMS, None
    fitted = fit()
    if fitted is not None and fitted.ok and any(f.keys for f in fitted.fits):
        return RewardKind.INFO, fitted
    return (RewardKind.TERMS, None) if candidates else (RewardKind.NONE, fitted)
