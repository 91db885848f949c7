"""A judged benchmark target in words: what the records show (the terminal and the site).

``7050 ± 1485 at 100k steps over 2 runs, reached in 512 s on average (target ≥ 7000)``: the
numbers of a `mjinspect.bench.judge.Judgement`, said the same way everywhere.
"""

from __future__ import annotations

from mjinspect.bench.evals import AtSteps
from mjinspect.bench.judge import Judgement, Measure, Pending
from mjinspect.render.fmt import count, num


def _num(x: float) -> str:
    return num(x, 3)


def _stat(point: AtSteps) -> str:
    sd = point.std
    return _num(point.mean) + ("" if sd is None else f" ± {_num(sd)}")


def _bounded(point: AtSteps) -> str:
    if not point.bounded:
        return ""
    return (
        f" ({point.bounded} of {count(len(point.wall_times), 'run')}, recorded before evaluation "
        "times were kept: their whole wall time, an upper bound)"
    )


def _kilo(steps: int) -> str:
    return f"{steps // 1000}k"


def _what(j: Judgement) -> str:
    """What is measured, as the sentence names it."""
    return "success rate" if j.target.metric == "success" else "evaluation return"


def measured_text(j: Judgement) -> str:
    """What the records show of ``j``'s target, in one sentence (no trailing period)."""
    t = j.target
    needed = f"; {t.seeds} seeds needed" if j.pending == Pending.TOO_FEW_SEEDS else ""
    if t.measure == Measure.REACHES:
        if j.pending == Pending.NO_RUNS:
            return "no runs recorded yet"
        assert t.at_least is not None
        reached = [f for f in j.first_reached if f is not None]
        words = f"{len(reached)} of {len(j.first_reached)} seeds reach {_num(t.at_least)}"
        if reached:
            words += " (first at " + ", ".join(f"{_kilo(f)}" for f in reached) + " steps)"
        words += f"; best {_what(j)} per seed " + ", ".join(_num(b) for b in j.best)
        return words + needed
    assert t.at is not None
    if j.pending == Pending.NOT_REACHED or j.ours is None:
        return f"no run has reached {_kilo(t.at)} steps yet"
    point = j.ours
    words = f"{_stat(point)} at {_kilo(t.at)} steps over {count(len(point.returns), 'run')}"
    if t.metric == "success":
        words = f"{_what(j)} {words}"
    if point.wall_mean is not None:
        words += f", reached in {point.wall_mean:.0f} s on average" + _bounded(point)
    if t.at_least is not None:
        words += f" (target ≥ {_num(t.at_least)})"
    if t.against is not None:
        if j.pending == Pending.NO_EXTERNAL or j.theirs is None:
            return f"{words}; no {t.against} run recorded"
        words += f"; {t.against}: {_stat(j.theirs)} over {count(len(j.theirs.returns), 'run')}"
        if j.pending == Pending.NOT_SIDE_BY_SIDE:
            return words + (
                f"; no run of ours was recorded side by side with a {t.against} run yet "
                "(`benchmarks/bench_ddpg.py sb3-run --beside KEY`), so wall times are not compared"
            )
        words += (
            f"; wall time to {_kilo(t.at)} steps, one core each "
            "(each pair's record says how it ran): "
            + ", ".join(f"ours {p.ours_wall_s:.0f} s vs {p.their_wall_s:.0f} s" for p in j.pairs)
        )
    return words + needed
