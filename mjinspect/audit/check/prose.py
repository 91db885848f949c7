"""The numbers a docstring states in prose (`mjinspect.audit.prose`) against what mjinspect
measures: the step limit episodes run into (``report.model.options``), whether rollout episodes
terminated (``report.reward.termination``), a goal's distance threshold
(``report.reward.goal``), the constructor's defaults, and the reset distribution the env's resets
show (`mjinspect.introspect.probes.resets`). What is not measured, or is said of another
setting, is listed as not judged, with why.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping, Sequence
from typing import Any

from mjinspect.audit import history as hist
from mjinspect.audit.arguments import Measure
from mjinspect.audit.check.common import Checked, Where, num_text, same_value, span_list
from mjinspect.audit.prose import STEPS, ProseClaim
from mjinspect.audit.result import FindingKind, NotJudged
from mjinspect.introspect.probes.resets import ResetProbe, ResetSample
from mjinspect.introspect.report import EnvReport

# a uniform [-a, a] over n resets leaves its observed maximum below a·(1 - ε) with probability
# (1 - ε)^n: "much narrower than claimed" is judged only where that is below this
IMPROBABLE = 1e-6
_ADDED = ("added", "restored", "changed", "fixed", "updated", "replaced", "other")


def check_prose(
    a: Checked,
    report: EnvReport,
    claims: Sequence[ProseClaim],
    *,
    defaults: Mapping[str, Any] | None,
    tabled: Collection[str],
    later: Sequence[hist.VersionNote],
    resets: ResetProbe | None,
    measure: Measure | None = None,
) -> None:
    """Each prose claim against the report (see the module docstring). ``tabled`` are the
    argument names an Arguments table documents: `check_arguments` judges their defaults, so
    a prose default of one of them is not read again. ``measure`` builds the env under other
    arguments: a goal threshold said of another setting is judged there (`_conditioned`)."""
    judge: dict[str, Callable[..., None]] = {
        "steps": _steps,
        "never": _never,
        "condition": _condition,
        "default": _default,
        "reset": _reset,
    }
    for c in claims:
        if c.kind == "default" and c.name in tabled:
            continue
        if c.kind == "condition" and c.conditional is not None and c.value is not None:
            _conditioned(a, c, defaults=defaults, measure=measure)
            continue
        if c.conditional is not None:
            of = f" (`{c.conditional}`)" if c.conditional else ""
            a.not_judged.append(NotJudged(c.line, c.words, f"said of another setting{of}"))
            continue
        names = [n for n in (c.name,) if n]
        note = next((x for n in names if (x := hist.naming(list(later), n, _ADDED))), None)
        if note is not None:
            a.not_judged.append(NotJudged(c.line, c.words, hist.cite(note)))
            continue
        judge[c.kind](a, report, c, defaults=defaults, resets=resets)


def _where(c: ProseClaim) -> Where:
    return Where(c.line, c.section)


def _steps(a: Checked, report: EnvReport, c: ProseClaim, **_: Any) -> None:
    opts = report.model.options
    if STEPS in report.target.kwargs:
        a.not_judged.append(NotJudged(c.line, c.words, f"the env was made with {STEPS} given"))
        return
    if opts.max_episode_steps is None:
        a.not_judged.append(NotJudged(c.line, c.words, "no episode step limit was measured"))
        return
    a.checked += 1
    if c.value == opts.max_episode_steps:
        return
    limit = next((x for x in opts.episode_limits if x.steps == opts.max_episode_steps), None)
    how = ""
    if limit is not None:
        how = f" ({limit.source}{', confirmed by setting it' if limit.confirmed else ''})"
    a.find(
        FindingKind.EPISODE_STEPS,
        _where(c),
        c.words,
        f"episodes of {report.target.id} are truncated at {opts.max_episode_steps} steps{how}",
    )


def _never(a: Checked, report: EnvReport, c: ProseClaim, **_: Any) -> None:
    term = report.reward.termination if report.reward is not None else None
    if term is None or not term.episodes:
        a.not_judged.append(NotJudged(c.line, c.words, "no rollout episodes were measured"))
        return
    a.checked += 1
    ended = round(term.early_termination_fraction * term.episodes)
    if ended:
        a.find(
            FindingKind.TERMINATION,
            _where(c),
            c.words,
            f"{ended} of {term.episodes} random-policy episodes of the rollout terminated",
        )


def _condition(a: Checked, report: EnvReport, c: ProseClaim, **_: Any) -> None:
    goal = report.reward.goal if report.reward is not None else None
    shapes = [p for p in goal.parts if p.threshold is not None] if goal is not None else []
    if c.value is None or len(shapes) != 1:
        why = (
            "a termination condition mjinspect does not measure"
            if c.value is None
            else "the goal's distance threshold was not measured"
        )
        a.not_judged.append(NotJudged(c.line, c.words, why))
        return
    shape = shapes[0]
    a.checked += 1
    same = math.isclose(c.value, shape.threshold, rel_tol=1e-9, abs_tol=1e-12)
    if same and (c.inclusive is None or shape.inclusive is None or c.inclusive == shape.inclusive):
        return
    op = "≤" if shape.inclusive else "<"
    a.find(
        FindingKind.GOAL_THRESHOLD,
        _where(c),
        c.words,
        f"the goal counts as reached at distance {op} {num_text(shape.threshold)} "
        f"({goal.function})",
    )


def _conditioned(
    a: Checked, c: ProseClaim, *, defaults: Mapping[str, Any] | None, measure: Measure | None
) -> None:
    """A goal distance a termination sentence states of another setting, judged on the env
    built under that setting: the one boolean argument the sentence (or the one before it)
    names, set to the other value than its default (the sentence is said of a non-default
    setting); its ``compute_terminated`` is probed along the goal's axes (`Measured`)."""

    def skip(why: str) -> None:
        a.not_judged.append(NotJudged(c.line, c.words, why))

    flags = [n for n in c.names if isinstance((defaults or {}).get(n), bool)]
    if c.conditional:
        flags = [n for n in flags if n == c.conditional]
    if len(flags) != 1:
        return skip(f"said of another setting{f' (`{c.conditional}`)' if c.conditional else ''}")
    name = flags[0]
    setting = {name: not (defaults or {})[name]}
    said = f"{name}={setting[name]}"
    if measure is None:
        return skip(f"said under {said}: no live env to build with it")
    shape = measure(setting).termination
    if shape is None or shape.threshold is None:
        return skip(f"said under {said}: no termination threshold was measured there")
    a.checked += 1
    same = math.isclose(c.value, shape.threshold, rel_tol=1e-9, abs_tol=1e-12)
    if same and (c.inclusive is None or shape.inclusive is None or c.inclusive == shape.inclusive):
        return None
    op = {True: "≤", False: "<", None: "within"}[shape.inclusive]
    a.find(
        FindingKind.GOAL_THRESHOLD,
        _where(c),
        c.words,
        f"under {said}, compute_terminated is true at goal distance {op} "
        f"{num_text(shape.threshold)} (measured along the goal's axes)",
    )
    return None


def _default(
    a: Checked, report: EnvReport, c: ProseClaim, *, defaults: Mapping[str, Any] | None, **_: Any
) -> None:
    if defaults is None:
        a.not_judged.append(NotJudged(c.line, c.words, "the constructor's defaults are unknown"))
        return
    if c.name not in defaults:
        a.not_judged.append(
            NotJudged(c.line, c.words, f"the constructor's signature does not name {c.name}")
        )
        return
    a.checked += 1
    truth = defaults[c.name]
    if same_value(_plain(c.value), _plain(truth)):
        return
    a.find(
        FindingKind.ARGUMENT_DEFAULT,
        _where(c),
        c.words,
        f"{c.name} defaults to {truth!r}",
        space="arguments",
    )


def _plain(v: Any) -> Any:
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, str) and v.lstrip("+-") in ("inf", "Infinity"):
        return -math.inf if v.startswith("-") else math.inf
    return v


def _reset(
    a: Checked,
    report: EnvReport,
    c: ProseClaim,
    *,
    defaults: Mapping[str, Any] | None,
    resets: ResetProbe | None,
) -> None:
    def skip(why: str) -> None:
        a.not_judged.append(NotJudged(c.line, c.words, why))

    if c.part:
        return skip(f"said of a part of the state ({c.part}): which elements is not read")
    if c.dist is None or c.field is None:
        return skip("a reset distribution the audit does not read")
    if report.target.kwargs:
        return skip("the env was made with kwargs; its resets are measured under the defaults")
    scale = c.value
    if scale is None:
        if defaults is None or not isinstance(defaults.get(c.name or ""), (int, float)):
            return skip(f"the constructor's default of {c.name} is unknown")
        scale = float(defaults[c.name or ""])
    sample = resets() if resets is not None else None
    if sample is None:
        return skip("the env's resets were not measured (it keeps no init_qpos/init_qvel)")
    a.checked += 1
    size = len(sample.lo[c.field])
    if c.size is not None and c.size != size:
        a.find(
            FindingKind.RESET_RANGE,
            _where(c),
            c.words,
            f"{c.field} has {size} elements",
        )
        return
    named = f" ({c.name} = {num_text(scale)})" if c.name else ""
    wrong = (
        _uniform(sample, c.field, scale) if c.dist == "uniform" else _normal(sample, c.field, scale)
    )
    if wrong:
        a.find(
            FindingKind.RESET_RANGE,
            _where(c),
            c.words,
            f"over {sample.n} seeded resets, offsets from {sample.reference}{named}: {wrong}",
        )


def _uniform(sample: ResetSample, field: str, half: float) -> str | None:
    """Why ``field``'s offsets contradict U[-half, half] per element, or None."""
    lo, hi = sample.lo[field], sample.hi[field]
    tol = 1e-6 * abs(half) + 1e-12
    over = [i for i in range(len(lo)) if lo[i] < -half - tol or hi[i] > half + tol]
    if over:
        worst = max(max(-lo[i], hi[i]) for i in over)
        return (
            f"{field}[{span_list(over)}] reach ±{worst:.4g}, outside the claimed ±{num_text(half)}"
        )
    eps = 1 - IMPROBABLE ** (1 / sample.n)
    narrow = [i for i in range(len(lo)) if hi[i] < half * (1 - eps) or -lo[i] < half * (1 - eps)]
    if narrow and half > 0:
        widest = max(max(-lo[i], hi[i]) for i in narrow)
        return (
            f"{field}[{span_list(narrow)}] stay within ±{widest:.4g} on at least one side, "
            f"much narrower than ±{num_text(half)} (below ±{half * (1 - eps):.4g} on a side has "
            f"probability < {IMPROBABLE:g} under the claim over {sample.n} resets)"
        )
    return None


def _normal(sample: ResetSample, field: str, sigma: float) -> str | None:
    """Why ``field``'s offsets contradict N(0, sigma²) per element (pooled spread), or None."""
    rms = sample.rms[field]
    if not rms:
        return None
    dead = [i for i, r in enumerate(rms) if r == 0.0]
    if dead and sigma > 0:
        return f"{field}[{span_list(dead)}] never move from their initial value"
    pooled = math.sqrt(sum(r * r for r in rms) / len(rms))
    n = sample.n * len(rms)
    tol = max(6 / math.sqrt(2 * n), 0.02)
    if sigma > 0 and abs(pooled / sigma - 1) <= tol:
        return None
    if sigma == 0 and pooled == 0:
        return None
    return (
        f"{field}'s root mean square offset is {pooled:.4g} over {n} values, not the claimed "
        f"standard deviation {num_text(sigma)}"
    )
