"""Summaries over the seeds of one setting: final returns, wall time, env steps/s, curves.

A **setting** is a run but for its seed: (env, kwargs, algorithm, config, budget). Over the seeds
of one: the final training return (mean return of the last 10% of training episodes, at least
one), the final evaluation return (mean of the last evaluation's episodes), the final evaluation
success rate where the run's family is judged by success (the fraction of the last evaluation's
episodes that succeeded; None, not 0, where success is not measured), wall time and env steps/s;
each as mean ± sample standard deviation (``ddof=1``; none for a single seed).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from mjinspect.agents.registry import Budget
from mjinspect.bench.external import ExternalRun
from mjinspect.bench.plan import RunSpec
from mjinspect.bench.record import RunRecord, setting_label
from mjinspect.digest import canonical_json
from mjinspect.render.curves import CurveSet, Series
from mjinspect.render.fmt import count

FINAL_FRACTION = 0.1  # final training return: mean of the last 10% of episodes


@dataclass(frozen=True)
class Stat:
    """Mean and sample standard deviation over seeds (``std`` is None for one seed)."""

    mean: float
    std: float | None

    @classmethod
    def of(cls, values: Sequence[float | None]) -> Stat | None:
        """Over the finite values (None without any)."""
        xs = [v for v in values if v is not None and math.isfinite(v)]
        if not xs:
            return None
        arr = np.asarray(xs, dtype=np.float64)
        return cls(float(arr.mean()), float(arr.std(ddof=1)) if arr.size > 1 else None)


@dataclass(frozen=True)
class GroupSummary:
    """One setting of one env and algorithm, over its seeds."""

    env_id: str
    env_kwargs: dict[str, object]
    algo: str
    preset: str
    overrides: dict[str, object]
    budget: Budget
    seeds: tuple[int, ...]
    episodes: Stat | None  # training episodes per run
    env_steps: Stat | None
    final_train: Stat | None
    final_eval: Stat | None
    wall_time: Stat | None
    steps_per_s: Stat | None
    records: tuple[RunRecord, ...]
    final_success: Stat | None = None  # None: success is not measured for this setting

    @property
    def setting(self) -> str:
        """``paper alpha=0.1``: the preset and what the sweep changed."""
        return setting_label(self.preset, self.overrides)


def final_train_return(record: RunRecord) -> float | None:
    """Mean return of the last 10% of training episodes (at least one)."""
    returns = record.episodes.returns
    if not returns:
        return None
    n = max(1, math.ceil(FINAL_FRACTION * len(returns)))
    return float(np.mean(returns[-n:]))


def final_eval_return(record: RunRecord | ExternalRun) -> float | None:
    """Mean return of the last evaluation's episodes (of our run or another library's)."""
    evals = record.evaluations
    if not evals or not evals[-1].returns:
        return None
    return float(np.mean(evals[-1].returns))


def final_success_rate(record: RunRecord) -> float | None:
    """The fraction of the last evaluation's episodes that succeeded; None where the record does
    not measure success (never 0 for "not measured")."""
    evals = record.evaluations
    return evals[-1].success_rate if evals else None


def setting_key(run: RunSpec | RunRecord) -> str:
    """What a run is, but for its seed: (env, kwargs, algorithm, config, budget), canonical. The
    same for a planned ``RunSpec`` and for the record it writes, so the seeds of one setting are
    grouped, and a sweep's runs still to do are matched to the recorded runs of their setting."""
    return canonical_json([run.env_id, run.env_kwargs, run.algo, run.config, run.budget])


def summarize(records: Iterable[RunRecord]) -> list[GroupSummary]:
    """Group records by setting and summarize over seeds. A reproduction (``reproduces``) is
    left out: it is a seed already counted, trained again by another agent version."""
    groups: dict[str, list[RunRecord]] = {}
    for rec in records:
        if rec.reproduces is not None:
            continue
        groups.setdefault(setting_key(rec), []).append(rec)
    out = []
    for recs in groups.values():
        recs = sorted(recs, key=lambda r: r.seed)
        first = recs[0]
        out.append(
            GroupSummary(
                env_id=first.env_id,
                env_kwargs=first.env_kwargs,
                algo=first.algo,
                preset=first.preset,
                overrides=first.overrides,
                budget=first.budget,
                seeds=tuple(r.seed for r in recs),
                episodes=Stat.of([len(r.episodes.returns) for r in recs]),
                env_steps=Stat.of([r.env_steps for r in recs]),
                final_train=Stat.of([final_train_return(r) for r in recs]),
                final_eval=Stat.of([final_eval_return(r) for r in recs]),
                wall_time=Stat.of([r.timing.wall_time_s for r in recs]),
                steps_per_s=Stat.of([r.timing.env_steps_per_s for r in recs]),
                records=tuple(recs),
                final_success=Stat.of([final_success_rate(r) for r in recs]),
            )
        )
    out.sort(key=lambda g: (g.env_id, canonical_json(g.env_kwargs), g.algo, g.setting))
    return out


def curve_set(group: GroupSummary) -> CurveSet:
    """The learning curves of one setting, as `mjinspect.render.curves` draws them: per seed, the
    training returns against env steps, the mean evaluation return at each evaluation and, where
    every evaluation measured it, the evaluation success rate."""
    train, evals, success = [], [], []
    for rec in group.records:
        ep = rec.episodes
        if ep.returns:
            train.append(Series(steps=ep.env_steps, values=ep.returns))
        if rec.evaluations:
            evals.append(
                Series(
                    steps=tuple(p.env_steps for p in rec.evaluations),
                    values=tuple(float(np.mean(p.returns)) for p in rec.evaluations),
                )
            )
        rates = [(p.env_steps, p.success_rate) for p in rec.evaluations]
        if rates and all(rate is not None for _, rate in rates):
            steps, values = zip(*rates, strict=True)
            success.append(Series(steps=steps, values=values))
    return CurveSet(
        label=f"{group.setting} ({count(len(group.seeds), 'seed')})",
        runs=len(group.records),
        train=tuple(train),
        evaluation=tuple(evals),
        success=tuple(success),
    )
