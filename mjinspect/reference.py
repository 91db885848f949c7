"""The reference benchmark, judged from run records: targets, published numbers, other libraries.

Everything here reads run records (``mjinspect bench``) and says what they show; nothing is
typed in per task except the published numbers, which live in ``mjinspect/data/published.toml``
with their sources. Three kinds of input:

- **Targets** (``[[target]]`` tables of a sweep file such as ``benchmarks/reference.toml``): what
  the reference benchmark must show, each checked against the records as *met*, *missed* or
  *pending* (not enough records yet).
- **Published numbers** (``published.toml``): shown beside ours, measured the same way from our
  records (e.g. the TD3 paper's "max average return").
- **External runs** (JSON with schema ``mjinspect-external-run/1`` under the results directory,
  written by ``benchmarks/bench_ddpg.py sb3-run``): another library trained with the same
  settings on this machine, compared at equal env steps, evaluation return and wall time.
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from mjinspect.errors import UserError
from mjinspect.render.fmt import count

EXTERNAL_SCHEMA = "mjinspect-external-run/1"


def family(env_id: str) -> str:
    """``HalfCheetah-v5`` → ``HalfCheetah``."""
    return env_id.rsplit("-v", 1)[0]


def _mean(xs: Sequence[float]) -> float:
    return float(np.mean(np.asarray(xs, dtype=np.float64)))


def _std(xs: Sequence[float]) -> float | None:
    return float(np.std(np.asarray(xs, dtype=np.float64), ddof=1)) if len(xs) > 1 else None


# --------------------------------------------------------------------------- evaluation curves


def eval_means(record: Mapping[str, Any]) -> dict[int, float]:
    """env steps → mean evaluation return of one record (ours or external)."""
    return {
        int(p["env_steps"]): _mean(p["returns"])
        for p in record.get("evaluations", ())
        if p.get("returns")
    }


def eval_wall_times(record: Mapping[str, Any], *, upper_bounds: bool = False) -> dict[int, float]:
    """env steps → wall time (s) at which the record reached that evaluation point.

    Our records keep them in ``timing.evaluation_wall_time_s``; external records in each
    evaluation's ``wall_time_s``. Records written before evaluation times were kept have none;
    with ``upper_bounds``, their last point, where the run ended, gets the run's whole wall time
    (its final evaluation episodes included, so at most that).
    """
    evals = record.get("evaluations", ())
    timing = record.get("timing", {})
    times = timing.get("evaluation_wall_time_s")
    out = {}
    for i, p in enumerate(evals):
        t = p.get("wall_time_s")
        if t is None and times is not None and i < len(times):
            t = times[i]
        if t is not None:
            out[int(p["env_steps"])] = float(t)
    if upper_bounds and not out and evals and timing.get("wall_time_s") is not None:
        last = int(evals[-1]["env_steps"])
        if last == record.get("env_steps", last):
            out[last] = float(timing["wall_time_s"])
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
        return _mean(self.returns)

    @property
    def std(self) -> float | None:
        return _std(self.returns)

    @property
    def wall_mean(self) -> float | None:
        return _mean(self.wall_times) if self.wall_times else None


def at_steps(records: Iterable[Mapping[str, Any]], env_steps: int) -> AtSteps | None:
    """The runs of ``records`` that have an evaluation at ``env_steps`` (None if none has).

    Wall times of runs recorded before evaluation times were kept are their whole wall time when
    ``env_steps`` is where they ended (an upper bound, counted in ``bounded``).
    """
    rets, seeds, walls = [], [], []
    bounded = 0
    for rec in sorted(records, key=lambda r: r.get("seed", 0)):
        means = eval_means(rec)
        if env_steps in means:
            rets.append(means[env_steps])
            seeds.append(int(rec.get("seed", 0)))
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


def max_average_eval(records: Sequence[Mapping[str, Any]]) -> tuple[float, int] | None:
    """The highest across-run mean of evaluation returns over evaluation points all runs share.

    The TD3 paper's "max average return": average the runs' evaluation returns at each point,
    then take the best point. Returns ``(value, env_steps)``.
    """
    curves = [eval_means(r) for r in records]
    if not curves or not all(curves):
        return None
    shared = set.intersection(*(set(c) for c in curves))
    if not shared:
        return None
    best = max(shared, key=lambda s: (_mean([c[s] for c in curves]), -s))
    return _mean([c[best] for c in curves]), best


def first_reaching(record: Mapping[str, Any], value: float) -> int | None:
    """The first evaluation point whose mean return is ≥ ``value``."""
    return next((s for s, m in sorted(eval_means(record).items()) if m >= value), None)


# --------------------------------------------------------------------------- matching records


def matching(
    records: Iterable[Mapping[str, Any]],
    *,
    env_id: str,
    algo: str,
    preset: str,
    steps: int | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> list[Mapping[str, Any]]:
    """Records of one task, algorithm and preset with these overrides (default none), no kwargs.

    ``steps`` keeps only runs with that step budget; None keeps every budget.
    """
    return [
        r
        for r in records
        if r["env_id"] == env_id
        and r["algo"] == algo
        and r["preset"] == preset
        and dict(r.get("overrides") or {}) == dict(overrides or {})
        and not r.get("env_kwargs")
        and (steps is None or r.get("budget", {}).get("steps") == steps)
    ]


def load_external(results: str | Path) -> list[dict[str, Any]]:
    """External run records (schema ``mjinspect-external-run/1``) under ``results``."""
    from mjinspect import bench

    if not Path(results).is_dir():
        return []
    return [r for _, r in bench.load_record_files(results, schema=EXTERNAL_SCHEMA)]


# --------------------------------------------------------------------------- published numbers


@dataclass(frozen=True)
class Source:
    key: str
    citation: str
    url: str
    measure: str
    metric: str  # how ours is measured for the comparison: max_average_eval
    env_version: str
    steps: int
    trials: int
    columns: tuple[tuple[str, str, str], ...]  # (algo, label, note)


@dataclass(frozen=True)
class Published:
    source: Source
    family: str
    algo: str
    label: str
    value: float


def published(path: str | Path | None = None) -> list[Published]:
    """The published numbers (default: the bundled ``published.toml``)."""
    if path is None:
        text = (resources.files("mjinspect") / "data" / "published.toml").read_text("utf-8")
    else:
        text = Path(path).read_text("utf-8")
    data = tomllib.loads(text)
    sources = {
        s["key"]: Source(
            key=s["key"],
            citation=s["citation"],
            url=s["url"],
            measure=s["measure"],
            metric=s["metric"],
            env_version=s["env_version"],
            steps=int(s["steps"]),
            trials=int(s["trials"]),
            columns=tuple((c["algo"], c["label"], c["note"]) for c in s["column"]),
        )
        for s in data["source"]
    }
    out = []
    for r in data["result"]:
        src = sources[r["source"]]
        for algo, label, _ in src.columns:
            if label in r["values"]:
                out.append(Published(src, r["family"], algo, label, float(r["values"][label])))
    return out


# --------------------------------------------------------------------------- targets

_TARGET_KEYS = {"name", "env", "algo", "preset", "steps", "measure", "at", "at_least", "seeds",
                "against", "set"}  # fmt: skip
_MEASURES = ("eval_at", "reaches")


@dataclass(frozen=True)
class Target:
    """One thing the reference benchmark must show."""

    name: str
    env: str
    algo: str
    preset: str
    measure: str  # eval_at: mean over seeds at step `at`; reaches: each seed reaches at_least
    steps: int | None  # only runs with this step budget (None: any)
    at: int | None
    at_least: float | None
    seeds: int  # runs needed before the target is judged
    against: str | None  # an external library: ours must match its return in less wall time
    overrides: dict[str, Any] = field(default_factory=dict)  # the runs' config overrides


def load_targets(path: str | Path) -> list[Target]:
    """The ``[[target]]`` tables of a sweep file (none if it has none).

    Raises:
        UserError: a missing or malformed file or target.
    """
    from mjinspect.sweep_config import read_toml

    p = Path(path)
    data = read_toml(p, "sweep file")
    out = []
    for i, t in enumerate(data.get("target", [])):
        where = f"[[target]] {i + 1} of '{p}'"
        unknown = set(t) - _TARGET_KEYS
        if unknown:
            raise UserError(f"{where} has unknown key(s) {', '.join(sorted(unknown))}")
        missing = [k for k in ("name", "env", "algo", "measure") if k not in t]
        if missing:
            raise UserError(f"{where} needs {', '.join(missing)}")
        if t["measure"] not in _MEASURES:
            raise UserError(f"{where}: measure must be one of {', '.join(_MEASURES)}")
        if t["measure"] == "eval_at" and "at" not in t:
            raise UserError(f"{where}: measure eval_at needs at = ENV_STEPS")
        if "at_least" not in t and "against" not in t:
            raise UserError(f"{where} needs at_least or against")
        out.append(
            Target(
                name=str(t["name"]),
                env=str(t["env"]),
                algo=str(t["algo"]),
                preset=str(t.get("preset", "default")),
                measure=str(t["measure"]),
                steps=None if t.get("steps") is None else int(t["steps"]),
                at=None if t.get("at") is None else int(t["at"]),
                at_least=None if t.get("at_least") is None else float(t["at_least"]),
                seeds=int(t.get("seeds", 1)),
                against=None if t.get("against") is None else str(t["against"]),
                overrides=dict(t.get("set", {})),
            )
        )
    return out


@dataclass(frozen=True)
class Judged:
    target: Target
    status: str  # met, missed, pending
    measured: str  # what the records show, in words
    runs: int


def _num(x: float) -> str:
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.3g}"


def _stat_text(point: AtSteps) -> str:
    sd = point.std
    return _num(point.mean) + ("" if sd is None else f" ± {_num(sd)}")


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
        return self.ours_wall_s < self.their_wall_s

    @property
    def faster_by_percent(self) -> float:
        """How much longer the slower run took than the faster one, in percent."""
        fast, slow = sorted((self.ours_wall_s, self.their_wall_s))
        return 100.0 * (slow / fast - 1.0)


def side_by_side_pairs(
    external: Iterable[Mapping[str, Any]], ours: Iterable[Mapping[str, Any]], env_steps: int
) -> list[SidePair]:
    """Each external run that names the run of ours it ran beside (``beside``: our record's key;
    both at the same time, one core each), with both runs' wall time and evaluation return at
    ``env_steps``, when both recorded that point's time."""
    by_key = {r.get("key"): r for r in ours}
    pairs = []
    for ext in external:
        mine = by_key.get((ext.get("beside") or {}).get("key"))
        if mine is None:
            continue
        o, t = eval_wall_times(mine).get(env_steps), eval_wall_times(ext).get(env_steps)
        if o is not None and t is not None:
            pairs.append(
                SidePair(
                    mine.get("seed"),
                    o,
                    eval_means(mine).get(env_steps),
                    ext.get("seed"),
                    t,
                    eval_means(ext).get(env_steps),
                )
            )
    return pairs


def _bounded_text(point: AtSteps) -> str:
    if not point.bounded:
        return ""
    return (
        f" ({point.bounded} of {count(len(point.wall_times), 'run')}, recorded before evaluation "
        "times were kept: their whole wall time, an upper bound)"
    )


def judge(
    target: Target,
    records: Sequence[Mapping[str, Any]],
    external: Sequence[Mapping[str, Any]] = (),
) -> Judged:
    """Check one target against the records."""
    ours = matching(records, env_id=target.env, algo=target.algo, preset=target.preset,
                    steps=target.steps, overrides=target.overrides)  # fmt: skip
    if target.measure == "reaches":
        assert target.at_least is not None
        firsts = [first_reaching(r, target.at_least) for r in ours]
        reached = [f for f in firsts if f is not None]
        best = [max(eval_means(r).values(), default=math.nan) for r in ours]
        if not ours:
            return Judged(target, "pending", "no runs recorded yet", 0)
        words = f"{len(reached)} of {len(ours)} seeds reach {_num(target.at_least)}"
        if reached:
            words += " (first at " + ", ".join(f"{f // 1000}k" for f in reached) + " steps)"
        words += "; best evaluation per seed " + ", ".join(_num(b) for b in best)
        if len(ours) < target.seeds:
            return Judged(target, "pending", f"{words}; {target.seeds} seeds needed", len(ours))
        return Judged(target, "met" if len(reached) == len(ours) else "missed", words, len(ours))

    assert target.at is not None
    point = at_steps(ours, target.at)
    if point is None:
        return Judged(target, "pending", f"no run has reached {target.at // 1000}k steps yet", 0)
    runs_ours = count(len(point.returns), "run")
    words = f"{_stat_text(point)} at {target.at // 1000}k steps over {runs_ours}"
    if point.wall_mean is not None:
        words += f", reached in {point.wall_mean:.0f} s on average" + _bounded_text(point)
    met = True
    if target.at_least is not None:
        met = point.mean >= target.at_least
        words += f" (target ≥ {_num(target.at_least)})"
    if target.against is not None:
        runs = [e for e in external if e.get("library") == target.against
                and e.get("env_id") == target.env and e.get("algo") == target.algo
                and e.get("preset") == target.preset]  # fmt: skip
        theirs = at_steps(runs, target.at)
        if theirs is None:
            return Judged(target, "pending", f"{words}; no {target.against} run recorded",
                          len(point.returns))  # fmt: skip
        runs_theirs = count(len(theirs.returns), "run")
        words += f"; {target.against}: {_stat_text(theirs)} over {runs_theirs}"
        pairs = side_by_side_pairs(runs, ours, target.at)
        if pairs:
            words += (
                "; wall time to "
                + f"{target.at // 1000}k steps, run side by side: "
                + ", ".join(f"ours {p.ours_wall_s:.0f} s vs {p.their_wall_s:.0f} s" for p in pairs)
            )
            faster = all(p.ours_faster for p in pairs)
        else:
            words += (
                f"; no run of ours was recorded side by side with a {target.against} run yet "
                "(`benchmarks/bench_ddpg.py sb3-run --beside KEY`), so wall times are not compared"
            )
            return Judged(target, "pending", words, len(point.returns))
        met = met and point.mean >= theirs.mean and faster
    if len(point.returns) < target.seeds:
        return Judged(target, "pending", f"{words}; {target.seeds} seeds needed",
                      len(point.returns))  # fmt: skip
    return Judged(target, "met" if met else "missed", words, len(point.returns))


# --------------------------------------------------------------------------- sweep progress


@dataclass(frozen=True)
class SweepProgress:
    name: str
    planned: int
    recorded: int
    what: str  # algorithms, tasks, preset, budget in words
    recorded_wall_s: float = 0.0  # summed core time of the recorded runs (see _wall_time)
    # Estimated wall time of the runs left: each is given the mean wall time of the recorded runs
    # of its own task in this sweep or, failing that, of the sweep's other tasks (rough: tasks
    # differ in cost), less the share of its steps a checkpoint already holds; runs with neither
    # are counted in left_unknown.
    left_wall_s: float = 0.0
    left_same_task: int = 0
    left_other_tasks: int = 0
    left_unknown: int = 0
    left_resumed: int = 0  # of the estimated runs, those estimated less what a checkpoint holds
    todo: tuple[Any, ...] = ()  # the bench.RunSpec of every run still to record
    done_keys: frozenset[str] = frozenset()  # the run keys of the recorded runs

    def left_like(self, records: Sequence[Mapping[str, Any]]) -> int:
        """How many of the runs still to do share a setting (all but the seed) with ``records``."""
        from mjinspect.bench import setting_key

        settings = {setting_key(r) for r in records}
        return sum(setting_key(run) in settings for run in self.todo)

    @property
    def recorded_core_time(self) -> str:
        return core_time(self.recorded_wall_s)

    @property
    def left_text(self) -> str:
        """``≈ 9.0 core-h (7 from the same task, 20 from other tasks, roughly)``, or ``-``."""
        left = self.planned - self.recorded
        if left == 0:
            return "-"
        if self.left_unknown == left:
            return "no recorded run to estimate from"
        basis = []
        if self.left_same_task:
            basis.append(f"{self.left_same_task} from the same task")
        if self.left_other_tasks:
            basis.append(f"{self.left_other_tasks} from other tasks, roughly")
        if self.left_unknown:
            basis.append(f"{self.left_unknown} not estimated")
        if self.left_resumed:
            basis.append(f"{self.left_resumed} less the steps already checkpointed")
        return f"≈ {core_time(self.left_wall_s)} ({', '.join(basis)})"


def sweep_progress(path: str | Path, results: str | Path) -> list[SweepProgress]:
    """How many runs of each sweep of a sweep file are recorded under ``results``.

    Raises:
        UserError: the file or one of its sweeps is malformed.
    """
    from mjinspect import bench
    from mjinspect.sweep_config import load_config

    entries, _ = load_config(path)
    checkpoints = {c.key: c for c in bench.interrupted_runs(results)}
    by_name: dict[str, list[Any]] = {}
    for e in entries:
        by_name.setdefault(e.name, []).append(e)
    out = []
    for name, group in by_name.items():
        planned = recorded = 0
        walls: dict[str, list[float]] = {}  # env id -> wall times of this sweep's recorded runs
        todo: list[Any] = []  # the runs still to do
        done_keys: set[str] = set()
        for e in group:
            plan = bench.plan_sweep(**e.plan_args(), results_dir=results, check=False)
            planned += len(plan.runs)
            recorded += len(plan.done)
            done_keys.update(run.key for run in plan.done)
            for run in plan.done:
                wall = _wall_time(run.path(plan.results_dir))
                if wall is not None:
                    walls.setdefault(run.env_id, []).append(wall)
            todo += plan.todo
        every = [w for ws in walls.values() for w in ws]
        estimate = dict(left_wall_s=0.0, left_same_task=0, left_other_tasks=0, left_unknown=0,
                        left_resumed=0)  # fmt: skip
        for run in todo:
            if run.env_id in walls:
                estimate["left_same_task"] += 1
                whole = sum(walls[run.env_id]) / len(walls[run.env_id])
            elif every:
                estimate["left_other_tasks"] += 1
                whole = sum(every) / len(every)
            else:
                estimate["left_unknown"] += 1
                continue
            share = _share_left(run, checkpoints.get(run.key))
            estimate["left_resumed"] += share < 1
            estimate["left_wall_s"] += whole * share
        algos = sorted({e.algo for e in group})
        envs = sorted({e.env or "HalfCheetah-v5" for e in group})
        budget = (
            group[0].steps
            and f"{group[0].steps} steps"
            or (group[0].episodes and f"{group[0].episodes} episodes")
            or "preset budget"
        )
        presets = sorted({e.preset for e in group})
        what = (
            f"{', '.join(algos)} · {count(len(envs), 'task')} · "
            f"preset {', '.join(presets)} · {budget} · seeds "
            f"{', '.join(str(s) for s in group[0].seeds)}"
        )
        out.append(
            SweepProgress(
                name,
                planned,
                recorded,
                what,
                recorded_wall_s=sum(every),
                todo=tuple(todo),
                done_keys=frozenset(done_keys),
                **estimate,
            )
        )
    return out


def _share_left(run: Any, checkpoint: Any) -> float:
    """The share of a step-budget run still to train: what its checkpoint (``bench.Interrupted``)
    has not yet done. 1 without a checkpoint, or where the steps cannot be told."""
    steps = run.budget.steps
    done = checkpoint.env_steps if checkpoint is not None else None
    if not steps or not isinstance(done, int):
        return 1.0
    return min(max(1 - done / steps, 0.0), 1.0)


def _wall_time(path: Path) -> float | None:
    """A run's share of a core: its wall time, divided among the runs that trained in lockstep
    with it in one process (their records each hold the group's wall time)."""
    try:
        timing = json.loads(path.read_text()).get("timing", {})
        wall, group = timing.get("wall_time_s"), timing.get("lockstep_runs") or 1
    except (OSError, ValueError, AttributeError):
        return None
    if not isinstance(wall, (int, float)) or not isinstance(group, int) or group < 1:
        return None
    return float(wall) / group


def core_time(seconds: float) -> str:
    """``5.6 core-h``, ``42 core-min``."""
    if seconds >= 3600:
        return f"{seconds / 3600:.1f} core-h"
    return f"{max(seconds / 60, 1):.0f} core-min" if seconds > 0 else "0 core-min"
