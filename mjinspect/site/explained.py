"""What the benchmark pages explain about the recorded runs, found in the records themselves:
two configurations of a task with equal results and why (`same_results`), configurations whose
greedy policy scores below a uniform random policy (`below_random`), and a record trained again
by the installed agent beside the one an older agent made (`reproductions`).

Every number comes from the run records; nothing here is typed in.
"""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from mjinspect.bench import RunRecord
    from mjinspect.site.benchmarks import BenchRow, BenchTask, VsRandom

TABULAR = frozenset({"qlearning", "sarsa"})  # one TD core: they differ only in the bootstrap


@dataclass(frozen=True)
class SameResult:
    """Two configurations of one task with equal final evaluation results (mean and sd over the
    same seeds), and what in their records makes them equal."""

    env_id: str
    a: BenchRow
    b: BenchRow
    # "training": every seed's training episodes are the same in both (returns and lengths);
    # "evaluation": the training differs, each seed's final evaluation episodes do not;
    # "seeds": the runs differ, only the statistics over seeds agree
    cause: str
    episodes: int  # training episodes of one configuration, over its seeds
    env_steps: int  # its env steps, over its seeds
    # Q-learning against SARSA trained the same: the visits of the first seed's run
    first_seed: int | None = None
    first_steps: int | None = None
    first_episodes: int | None = None
    distinct_rows: int | None = None
    q_init: float | None = None

    @property
    def mean_length(self) -> float:
        """Training episodes' mean length, in env steps."""
        return self.env_steps / self.episodes if self.episodes else 0.0

    @property
    def bootstrap(self) -> bool:
        """Whether the tabular bootstrap explains it (Q-learning against SARSA, same training)."""
        return self.distinct_rows is not None


def _by_seed(records: Sequence[RunRecord]) -> dict[int, RunRecord]:
    return {r.seed: r for r in records}


def _same_episodes(x: RunRecord, y: RunRecord) -> bool:
    return (x.episodes.returns, x.episodes.lengths) == (y.episodes.returns, y.episodes.lengths)


def _same_final_eval(x: RunRecord, y: RunRecord) -> bool:
    return bool(x.evaluations and y.evaluations) and (
        x.evaluations[-1].returns == y.evaluations[-1].returns
    )


def _same_result(env_id: str, a: BenchRow, b: BenchRow) -> SameResult:
    ra, rb = _by_seed(a.group.records), _by_seed(b.group.records)
    pairs = [(ra[s], rb[s]) for s in sorted(ra)]
    if all(_same_episodes(x, y) for x, y in pairs):
        cause = "training"
    elif all(_same_final_eval(x, y) for x, y in pairs):
        cause = "evaluation"
    else:
        cause = "seeds"
    recs = a.group.records
    same = SameResult(
        env_id,
        a,
        b,
        cause,
        episodes=sum(len(r.episodes.returns) for r in recs),
        env_steps=sum(r.env_steps for r in recs),
    )
    first, other = pairs[0]
    visits = first.notes.get("visits")
    if cause != "training" or {a.group.algo, b.group.algo} != TABULAR:
        return same
    if not isinstance(visits, Mapping) or visits != other.notes.get("visits"):
        return same
    return dataclasses.replace(
        same,
        first_seed=first.seed,
        first_steps=first.env_steps,
        first_episodes=len(first.episodes.returns),
        distinct_rows=int(visits["distinct_rows"]),
        q_init=float(first.config.get("q_init", 0.0)),
    )


def same_results(tasks: Mapping[str, BenchTask]) -> dict[str, tuple[SameResult, ...]]:
    """Per env id, each pair of its configurations whose final evaluation returns are equal
    (mean and sd, exactly, over the same seeds), with why (`SameResult.cause`)."""
    out: dict[str, tuple[SameResult, ...]] = {}
    for env_id, task in sorted(tasks.items()):
        found = []
        for a, b in itertools.combinations(task.rows, 2):
            ea, eb = a.group.final_eval, b.group.final_eval
            if ea is None or eb is None or a.group.seeds != b.group.seeds:
                continue
            if (ea.mean, ea.std) == (eb.mean, eb.std):
                found.append(_same_result(env_id, a, b))
        if found:
            out[env_id] = tuple(found)
    return out


def below_random(vs: Sequence[VsRandom]) -> tuple[VsRandom, ...]:
    """The configurations whose final evaluation return is below the random policy's mean."""
    return tuple(v for v in vs if v.below)


# --------------------------------------------------------------------------- reproductions


@dataclass(frozen=True)
class EvalPair:
    """One evaluation point of a record and of its reproduction (mean evaluation returns)."""

    env_steps: int
    before: float | None
    after: float | None

    @property
    def difference(self) -> float | None:
        """``after - before``."""
        if self.before is None or self.after is None:
            return None
        return self.after - self.before


@dataclass(frozen=True)
class Reproduced:
    """A record and its reproduction: the same settings and seed, trained again by the
    installed agent (`mjinspect.bench.Reproduction`)."""

    record: RunRecord
    again: RunRecord
    link: str  # the record's JSON under docs/
    again_link: str  # the reproduction's

    @property
    def identical(self) -> bool:
        """Every training episode and every evaluation the same."""
        a, b = self.record, self.again
        return a.episodes == b.episodes and a.evaluations == b.evaluations

    @property
    def first_difference(self) -> int | None:
        """The first training episode (1-based) whose return or length differs; None if none."""
        a, b = self.record.episodes, self.again.episodes
        mine = zip(a.returns, a.lengths, strict=True)
        pairs = zip(mine, zip(b.returns, b.lengths, strict=True), strict=False)
        for i, (x, y) in enumerate(pairs):
            if x != y:
                return i + 1
        return None if len(a.returns) == len(b.returns) else min(len(a.returns), len(b.returns)) + 1

    @property
    def evaluations(self) -> tuple[EvalPair, ...]:
        """The evaluation points of both, by env step."""
        a = {e.env_steps: e.mean_return for e in self.record.evaluations}
        b = {e.env_steps: e.mean_return for e in self.again.evaluations}
        return tuple(EvalPair(s, a.get(s), b.get(s)) for s in sorted(set(a) | set(b)))

    @property
    def final(self) -> EvalPair | None:
        """The last evaluation point of both."""
        return self.evaluations[-1] if self.evaluations else None

    @property
    def last_train(self) -> tuple[float | None, float | None]:
        """The final training return (`mjinspect.bench.final_train_return`) of each."""
        from mjinspect.bench import final_train_return

        return final_train_return(self.record), final_train_return(self.again)

    @property
    def machines(self) -> tuple[str | None, str]:
        """The CPU each was trained on (None: the record does not say)."""
        m = self.record.machine
        again = self.again.machine
        return (None if m is None else m.cpu), ("-" if again is None else again.cpu)

    @property
    def same_machine(self) -> bool:
        """Both name the same CPU and BLAS kernels."""
        return self.record.machine is not None and self.record.machine == self.again.machine


def reproductions(
    found: Sequence[tuple[RunRecord, str]],
) -> tuple[tuple[RunRecord, ...], tuple[Reproduced, ...]]:
    """Split ``(record, link)`` pairs into the records and the reproductions of those records
    (a reproduction of a record not among them is left out)."""
    by_key = {r.key: (r, link) for r, link in found if r.reproduces is None}
    out = []
    for r, link in found:
        if r.reproduces is not None and r.reproduces.key in by_key:
            record, record_link = by_key[r.reproduces.key]
            out.append(Reproduced(record, r, record_link, link))
    out.sort(key=lambda p: (p.record.env_id, p.record.algo, p.record.key, p.again.key))
    return tuple(r for r, _ in found if r.reproduces is None), tuple(out)
