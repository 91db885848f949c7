"""Runs of other libraries, recorded beside ours: JSON with schema ``mjinspect-external-run/1``.

``benchmarks/bench_ddpg.py sb3-run`` writes them under the results directory: another library
trained with one of our presets' settings on this machine, with its evaluation returns (and, on a
task judged by success, each episode's success), the wall time at which it reached each
evaluation, and (``beside``) the key of the run of ours that trained at the same time, one core
each. They are compared at equal env steps, evaluation return and wall time
(`mjinspect.bench.evals`, `mjinspect.bench.judge`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mjinspect.bench.record import Evaluation, RecordError, json_files, setting_label

EXTERNAL_SCHEMA = "mjinspect-external-run/1"


@dataclass(frozen=True)
class TimedEvaluation(Evaluation):
    """An evaluation point with the wall time (s) at which the run reached it, and the success of
    each of its episodes where the task is judged by success."""

    wall_time_s: float | None = None
    successes: tuple[float, ...] | None = None
    """1.0 or 0.0 per evaluation episode (``sb3-run``: the env's success flag at the episode's
    last step, ``info["is_success"]`` on Gymnasium-Robotics goal tasks); None: not measured, as
    in records written before it was kept, never read as 0."""

    @property
    def success_rate(self) -> float | None:
        """The fraction of its episodes that succeeded; None where success was not measured."""
        return sum(self.successes) / len(self.successes) if self.successes else None


@dataclass(frozen=True)
class Beside:
    """The run of ours an external run trained beside, at the same time."""

    key: str | None
    note: str | None = None


@dataclass(frozen=True)
class ExternalTiming:
    """How long an external run took."""

    wall_time_s: float | None = None
    env_steps_per_s: float | None = None
    finished_at: str | None = None


@dataclass(frozen=True, kw_only=True)
class ExternalRun:
    """One run of another library (schema ``mjinspect-external-run/1``)."""

    schema: str = EXTERNAL_SCHEMA
    library: str
    env_id: str
    algo: str
    preset: str
    overrides: dict[str, Any] = field(default_factory=dict)
    """Fields of the preset the run changed (``sb3-run --set``), as our records' ``overrides``;
    none in records written before it was kept."""
    seed: int
    env_steps: int | None = None
    evaluations: tuple[TimedEvaluation, ...] = ()
    settings: dict[str, Any]
    versions: dict[str, str]  # the other library's own, torch's …: names vary by library
    command: str = "-"
    timing: ExternalTiming = ExternalTiming()
    beside: Beside | None = None

    @property
    def setting(self) -> str:
        """The preset of ours whose settings it was trained with, and what it changed in it."""
        return setting_label(self.preset, self.overrides)

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> ExternalRun:
        """An external run from its JSON data.

        Raises:
            ValueError: a missing or mistyped field.
        """
        try:
            beside, timing = data.get("beside"), data.get("timing") or {}
            return cls(
                schema=data["schema"],
                library=str(data["library"]),
                env_id=data["env_id"],
                algo=data["algo"],
                preset=str(data.get("preset")),
                overrides=dict(data.get("overrides") or {}),
                seed=data["seed"],
                env_steps=data.get("env_steps"),
                evaluations=tuple(
                    TimedEvaluation(
                        env_steps=p["env_steps"],
                        returns=tuple(p["returns"]),
                        lengths=tuple(p.get("lengths", ())),
                        wall_time_s=p.get("wall_time_s"),
                        successes=_successes(p.get("successes"), len(p["returns"])),
                    )
                    for p in data.get("evaluations", ())
                ),
                settings=dict(data.get("settings") or {}),
                versions=dict(data.get("versions") or {}),
                command=str(data.get("command", "-")),
                timing=ExternalTiming(
                    wall_time_s=timing.get("wall_time_s"),
                    env_steps_per_s=timing.get("env_steps_per_s"),
                    finished_at=timing.get("finished_at"),
                ),
                beside=None if not beside else Beside(beside.get("key"), beside.get("note")),
            )
        except (KeyError, TypeError, AttributeError) as exc:
            raise ValueError(f"not a valid {EXTERNAL_SCHEMA} record: {exc}") from None


def _successes(value: Any, episodes: int) -> tuple[float, ...] | None:
    """The ``successes`` of one evaluation of ``episodes`` episodes as floats, None where the
    record has none.

    Raises:
        TypeError: not a list of one number per episode.
    """
    if value is None:
        return None
    if (
        not isinstance(value, (list, tuple))
        or not all(isinstance(v, (int, float)) for v in value)
        or len(value) != episodes
    ):
        raise TypeError(f"successes must be one number per episode ({episodes}), got {value!r}")
    return tuple(float(v) for v in value)


def load_external_files(results: str | Path) -> list[tuple[Path, ExternalRun]]:
    """``(path, run)`` of every external run record under ``results`` (none if it is missing).

    Raises:
        BenchError: a JSON file that cannot be parsed, or an external record that is invalid.
    """
    if not Path(results).is_dir():
        return []
    out = []
    for path, data in json_files(results, schema=EXTERNAL_SCHEMA):
        try:
            out.append((path, ExternalRun.from_json(data)))
        except ValueError as exc:
            raise RecordError(f"external run record '{path}': {exc}") from None
    return out


def load_external(results: str | Path) -> list[ExternalRun]:
    """External run records under ``results`` (none if it is missing)."""
    return [run for _, run in load_external_files(results)]
