"""Sweep files: TOML ``[[sweep]]`` tables, each one `mjinspect.bench.plan_sweep` call.

Lists of algorithms or envs expand into one call each, so the reference sweep behind the site is
a file anyone can rerun (``mjinspect bench --config benchmarks/reference.toml``)::

    results = "results"            # optional; the command line's results directory overrides it

    [[sweep]]
    name = "paper-tabular"         # to run only some sweeps of a file
    algo = ["qlearning", "sarsa"]
    env = "HalfCheetah-v5"
    preset = "paper"
    seeds = [0, 1, 2]
    episodes = 500                 # or steps = 100_000
    grid = { alpha = [0.01, 0.05, 0.1, 0.5, 1.0] }
    set = { gamma = 0.99 }         # optional overrides
    kw = { ctrl_cost_weight = 0.1 }  # optional env kwargs

Values are TOML's own types, checked against the config fields (`plan.coerce_setting`): a list
value in ``grid`` sweeps it; a list inside a list (``hidden = [[32, 16], [400, 300]]``) is one
tuple-valued setting. The same file's ``[[target]]`` tables are read by `mjinspect.bench.judge`.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mjinspect.bench.errors import BenchError, NoSuchSweep

_KEYS = {"name", "algo", "env", "preset", "seeds", "episodes", "steps", "grid", "set", "kw"}


@dataclass(frozen=True)
class SweepEntry:
    """One `plan_sweep` call of a sweep file."""

    name: str
    algo: str
    env: str | None
    preset: str
    seeds: tuple[int, ...]
    episodes: int | None
    steps: int | None
    overrides: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, tuple[Any, ...]] = field(default_factory=dict)
    kwargs: dict[str, Any] = field(default_factory=dict)

    def plan_args(self) -> dict[str, Any]:
        """The keyword arguments of `mjinspect.bench.plan_sweep` for this entry."""
        return {
            "algo": self.algo,
            "env_id": self.env,
            "env_kwargs": self.kwargs,
            "preset": self.preset,
            "seeds": self.seeds,
            "episodes": self.episodes,
            "steps": self.steps,
            "overrides": self.overrides,
            "grid": self.grid,
        }


@dataclass(frozen=True)
class SweepFile:
    """A sweep file's entries and its own results directory (None if it names none)."""

    entries: tuple[SweepEntry, ...]
    results: str | None

    def results_dir(self, given: Path | None) -> Path:
        """Where its records go: ``given`` if any, else the file's own, else ``results``."""
        if given is not None:
            return given
        return Path(self.results) if self.results is not None else Path("results")


def _as_list(value: Any) -> list[Any]:
    return list(value) if isinstance(value, list) else [value]


def _as_tuple(value: Any) -> Any:
    """TOML arrays as tuples (the type of a tuple-valued config field), recursively."""
    return tuple(_as_tuple(v) for v in value) if isinstance(value, list) else value


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """The parsed TOML file at ``path``; ``what`` names it in the one-line error.

    Raises:
        BenchError: a missing, unreadable or malformed file.
    """
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise BenchError(f"no such {what}: '{path}'") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise BenchError(f"cannot read {what} '{path}': {exc}") from None


def _table(value: Any, what: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise BenchError(f"{what} must be a table like {{ name = value }}")
    return value


def load_sweeps(path: str | Path, *, only: Sequence[str] = ()) -> SweepFile:
    """Read a sweep file.

    Args:
        path: the TOML file.
        only: keep only the sweeps of these names (all if empty).

    Raises:
        BenchError: a missing or malformed file, an unknown key, or an unknown name in ``only``
            (`NoSuchSweep`).
    """
    p = Path(path)
    data = read_toml(p, "sweep config")
    sweeps = data.get("sweep")
    if not isinstance(sweeps, list) or not sweeps:
        raise BenchError(f"'{p}' has no [[sweep]] tables; see `mjinspect bench --help`")
    entries: list[SweepEntry] = []
    for i, table in enumerate(sweeps):
        unknown = set(table) - _KEYS
        if unknown:
            raise BenchError(
                f"[[sweep]] {i + 1} of '{p}' has unknown key(s) {', '.join(sorted(unknown))}; "
                f"known: {', '.join(sorted(_KEYS))}"
            )
        name = str(table.get("name", f"sweep-{i + 1}"))
        if "algo" not in table:
            raise BenchError(f"[[sweep]] '{name}' of '{p}' needs an algo")
        where = f"[[sweep]] '{name}' of '{p}'"
        grid = {
            k: tuple(_as_tuple(v) for v in _as_list(vs))
            for k, vs in _table(table.get("grid", {}), f"grid of {where}").items()
        }
        sets = {k: _as_tuple(v) for k, v in _table(table.get("set", {}), f"set of {where}").items()}
        for algo in _as_list(table["algo"]):
            for env in _as_list(table.get("env")):
                entries.append(
                    SweepEntry(
                        name=name,
                        algo=str(algo),
                        env=None if env is None else str(env),
                        preset=str(table.get("preset", "default")),
                        seeds=tuple(int(s) for s in _as_list(table.get("seeds", [0]))),
                        episodes=table.get("episodes"),
                        steps=table.get("steps"),
                        overrides=sets,
                        grid=grid,
                        kwargs=dict(_table(table.get("kw", {}), f"kw of {where}")),
                    )
                )
    if only:
        names = sorted({e.name for e in entries})
        missing = [n for n in only if n not in names]
        if missing:
            raise NoSuchSweep(missing[0], p, names)
        entries = [e for e in entries if e.name in only]
    results = data.get("results")
    return SweepFile(tuple(entries), None if results is None else str(results))
