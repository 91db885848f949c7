"""Evaluation curves of run records, ours and other libraries': returns and wall times at env
steps, several seeds at one point, the best point, and runs trained side by side.

Everything here reads records and returns numbers; `mjinspect.bench.judge` and the renderers
say what they mean.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from mjinspect.bench.external import ExternalRun
from mjinspect.bench.record import RunRecord

AnyRun = RunRecord | ExternalRun


def _mean(xs: Sequence[float]) -> float:
    return float(np.mean(np.asarray(xs, dtype=np.float64)))


def _std(xs: Sequence[float]) -> float | None:
    return float(np.std(np.asarray(xs, dtype=np.float64), ddof=1)) if len(xs) > 1 else None


METRICS = ("return", "success")
"""What an evaluation point is judged by: its mean return, or the fraction of its episodes that
succeeded (where the record measured success: the family's rule, `mjinspect.bench.success`)."""


def eval_means(record: AnyRun, metric: str = "return") -> dict[int, float]:
    """env steps → mean evaluation return (or success rate) of one record (ours or external);
    with ``metric="success"``, only the points that measured success."""
    if metric == "success":
        return {
            int(p.env_steps): _mean(p.successes)
            for p in record.evaluations
            if getattr(p, "successes", None)
        }
    return {int(p.env_steps): _mean(p.returns) for p in record.evaluations if p.returns}


def _reached(record: AnyRun) -> list[float | None]:
    """The wall time at which each evaluation was reached, where the record kept it."""
    if isinstance(record, ExternalRun):
        return [p.wall_time_s for p in record.evaluations]
    times = record.timing.evaluation_wall_time_s or ()
    return [times[i] if i < len(times) else None for i in range(len(record.evaluations))]


def eval_wall_times(record: AnyRun, *, upper_bounds: bool = False) -> dict[int, float]:
    """env steps → wall time (s) at which the record reached that evaluation point.

    Our records keep them in ``timing.evaluation_wall_time_s``; external records in each
    evaluation's ``wall_time_s``. Records written before evaluation times were kept have none;
    with ``upper_bounds``, their last point, where the run ended, gets the run's whole wall time
    (its final evaluation episodes included, so at most that).
    """
    evals = record.evaluations
    out = {
        int(p.env_steps): float(t)
        for p, t in zip(evals, _reached(record), strict=True)
        if t is not None
    }
    wall = record.timing.wall_time_s
    if upper_bounds and not out and evals and wall is not None:
        last = int(evals[-1].env_steps)
        if record.env_steps is None or last == record.env_steps:
            out[last] = float(wall)
    return out


@dataclass(frozen=True)
class AtSteps:
    """Several runs at one evaluation point: their mean returns and wall times."""

    env_steps: int
    returns: tuple[float, ...]  # one mean evaluation return per run (seed)
    seeds: tuple[int, ...]
    wall_times: tuple[float, ...]  # of the runs that recorded it
    bounded: int = 0  # how many of wall_times are upper bounds (a run's whole wall time)

    @property
    def mean(self) -> float:
        """The mean over runs."""
        return _mean(self.returns)

    @property
    def std(self) -> float | None:
        """The sample standard deviation over runs (None for one run)."""
        return _std(self.returns)

    @property
    def wall_mean(self) -> float | None:
        """The mean wall time of the runs that recorded one."""
        return _mean(self.wall_times) if self.wall_times else None


def at_steps(records: Iterable[AnyRun], env_steps: int, metric: str = "return") -> AtSteps | None:
    """The runs of ``records`` that have an evaluation at ``env_steps`` (None if none has); their
    ``returns`` are the ``metric`` (`METRICS`) of each.

    Wall times of runs recorded before evaluation times were kept are their whole wall time when
    ``env_steps`` is where they ended (an upper bound, counted in ``bounded``).
    """
    rets, seeds, walls = [], [], []
    bounded = 0
    for rec in sorted(records, key=lambda r: r.seed):
        means = eval_means(rec, metric)
        if env_steps in means:
            rets.append(means[env_steps])
            seeds.append(int(rec.seed))
            exact = eval_wall_times(rec)
            wall = exact.get(env_steps)
            if wall is None and not exact:
                wall = eval_wall_times(rec, upper_bounds=True).get(env_steps)
                bounded += wall is not None
            if wall is not None:
                walls.append(wall)
    if not rets:
        return None
    return AtSteps(env_steps, tuple(rets), tuple(seeds), tuple(walls), bounded)


@dataclass(frozen=True)
class BestPoint:
    """The best evaluation point of a mean over runs."""

    value: float
    env_steps: int


def max_average_eval(records: Sequence[AnyRun]) -> BestPoint | None:
    """The highest across-run mean of evaluation returns over evaluation points all runs share.

    The TD3 paper's "max average return": average the runs' evaluation returns at each point,
    then take the best point.
    """
    curves = [eval_means(r) for r in records]
    if not curves or not all(curves):
        return None
    shared = set.intersection(*(set(c) for c in curves))
    if not shared:
        return None
    best = max(shared, key=lambda s: (_mean([c[s] for c in curves]), -s))
    return BestPoint(_mean([c[best] for c in curves]), best)


def first_reaching(record: AnyRun, value: float, metric: str = "return") -> int | None:
    """The first evaluation point whose mean return (or success rate) is ≥ ``value``."""
    return next((s for s, m in sorted(eval_means(record, metric).items()) if m >= value), None)


def matching(
    records: Iterable[RunRecord],
    *,
    env_id: str,
    algo: str,
    preset: str,
    steps: int | None = None,
    overrides: Mapping[str, object] | None = None,
    kwargs: Mapping[str, object] | None = None,
) -> list[RunRecord]:
    """Records of one task, algorithm and preset with these overrides and env kwargs (default
    none of either).

    ``steps`` keeps only runs with that step budget; None keeps every budget.
    """
    return [
        r
        for r in records
        if r.env_id == env_id
        and r.algo == algo
        and r.preset == preset
        and dict(r.overrides) == dict(overrides or {})
        and dict(r.env_kwargs) == dict(kwargs or {})
        and (steps is None or r.budget.steps == steps)
    ]


@dataclass(frozen=True)
class SidePair:
    """One of our runs and another library's run trained beside it, at one env step."""

    ours_seed: int | None
    ours_wall_s: float
    ours_return: float | None
    their_seed: int | None
    their_wall_s: float
    their_return: float | None

    @property
    def ours_faster(self) -> bool:
        """Whether ours reached the point first."""
        return self.ours_wall_s < self.their_wall_s

    @property
    def faster_by_percent(self) -> float:
        """How much longer the slower run took than the faster one, in percent."""
        fast, slow = sorted((self.ours_wall_s, self.their_wall_s))
        return 100.0 * (slow / fast - 1.0)


def side_by_side_pairs(
    external: Iterable[ExternalRun], ours: Iterable[RunRecord], env_steps: int
) -> list[SidePair]:
    """Each external run that names the run of ours it ran beside (``beside``: our record's key;
    both at the same time, one core each), with both runs' wall time and evaluation return at
    ``env_steps``, when both recorded that point's time."""
    by_key = {r.key: r for r in ours}
    pairs = []
    for ext in external:
        mine = by_key.get(ext.beside.key) if ext.beside is not None else None
        if mine is None:
            continue
        o, t = eval_wall_times(mine).get(env_steps), eval_wall_times(ext).get(env_steps)
        if o is not None and t is not None:
            pairs.append(
                SidePair(
                    mine.seed,
                    o,
                    eval_means(mine).get(env_steps),
                    ext.seed,
                    t,
                    eval_means(ext).get(env_steps),
                )
            )
    return pairs
