"""Reward terms of two reports (matched by info key, or renamed when one kwarg weights both),
the reward constant, and the termination settings."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from mjinspect.diff.status import Status
from mjinspect.diff.values import Change, same, value_changes
from mjinspect.introspect.report import EnvReport


@dataclass(frozen=True)
class TermDiff:
    """A reward term on either side: its info key, weight kwarg and weight.

    Terms match by info key; two terms left over on each side that are weighted by the same
    constructor kwarg (v4's ``reward_linvel`` and v5's ``reward_forward``, both
    ``forward_reward_weight``) match as ``renamed``.
    """

    status: Status  # same, changed (weight or kwarg differs), renamed, removed, added
    key_a: str | None
    key_b: str | None
    kwarg_a: str | None
    weight_a: float | None
    kwarg_b: str | None
    weight_b: float | None


def compare_terms(a: EnvReport, b: EnvReport) -> tuple[TermDiff, ...]:
    """Reward terms of both reports (see ``TermDiff``), in ``a``'s order, then ``b``'s new ones."""
    ta = {t.key: t for t in a.reward.terms} if a.reward is not None else {}
    tb = {t.key: t for t in b.reward.terms} if b.reward is not None else {}
    left_b = [k for k in tb if k not in ta]
    by_kwarg = {}
    for key in left_b:
        kw = tb[key].weight_kwarg
        if kw is not None:
            by_kwarg[kw] = None if kw in by_kwarg else key  # None: not unique
    out = []
    used_b = set()
    for key, x in ta.items():
        y = tb.get(key)
        status = Status.SAME if y is not None else Status.REMOVED
        if y is None and x.weight_kwarg is not None and by_kwarg.get(x.weight_kwarg):
            y = tb[by_kwarg[x.weight_kwarg]]
            status = Status.RENAMED
        if y is not None:
            used_b.add(y.key)
            if status is Status.SAME and (x.weight_kwarg, x.weight) != (y.weight_kwarg, y.weight):
                status = Status.CHANGED
        out.append(
            TermDiff(
                status=status,
                key_a=key,
                key_b=y.key if y is not None else None,
                kwarg_a=x.weight_kwarg,
                weight_a=x.weight,
                kwarg_b=y.weight_kwarg if y is not None else None,
                weight_b=y.weight if y is not None else None,
            )
        )
    for key, y in tb.items():
        if key not in used_b:
            out.append(TermDiff(Status.ADDED, None, key, None, None, y.weight_kwarg, y.weight))
    return tuple(out)


def reward_constant(report: EnvReport) -> float | None:
    """The reward's constant part that info does not report (HumanoidStandup: 1)."""
    return report.reward.sum_check.constant if report.reward is not None else None


def reward_changes(
    terms: Sequence[TermDiff], constant_a: float | None, constant_b: float | None
) -> list[Change]:
    """The terms (`compare_terms`) that differ, and the constant, as `Change` rows."""
    out = []
    for t in terms:
        if t.status is Status.SAME:
            continue
        item = (
            t.key_a
            if t.key_a == t.key_b or t.key_b is None
            else (t.key_b if t.key_a is None else f"{t.key_a} → {t.key_b}")
        )
        out.append(
            Change(
                "reward",
                item,
                t.status.value,
                None if t.key_a is None else {"kwarg": t.kwarg_a, "weight": t.weight_a},
                None if t.key_b is None else {"kwarg": t.kwarg_b, "weight": t.weight_b},
            )
        )
    if not same(constant_a, constant_b):
        out.append(Change("reward", "constant", "value", constant_a, constant_b))
    return out


_TERMINATION = ("terminate_when_unhealthy", "max_episode_steps", "reset_noise_scale")


def termination_changes(a: EnvReport, b: EnvReport) -> list[Change]:
    """Termination settings and healthy ranges that differ (none when either has no reward)."""
    if a.reward is None or b.reward is None:
        return []
    ta, tb = a.reward.termination, b.reward.termination
    out = value_changes(
        "termination",
        "",
        {k: getattr(ta, k) for k in _TERMINATION},
        {k: getattr(tb, k) for k in _TERMINATION},
    )
    out += value_changes("termination", "", ta.healthy_ranges, tb.healthy_ranges)
    return out
