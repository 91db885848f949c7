"""Run records: one JSON file per benchmark run, as a typed, frozen `RunRecord`.

A record lives at ``<results>/<env id>/<algo>/<key>.json`` (see `mjinspect.bench.plan.RunSpec`)
and holds the full config, the command, library versions, the machine, per-episode returns,
lengths, termination flags, env steps and per-episode sums of every ``reward_*`` info term, the
evaluation returns against env steps, the agent's notes, and under ``timing`` the wall time, env
steps/s, peak resident memory and how many runs shared the process. Everything outside
``timing`` is a function of the run's inputs (``machine`` says where it was computed).

``RunRecord.to_json`` writes the fields in the order of the dataclasses, which is the order of
every record written so far, so a record read and written again is the same file, byte for byte.
Nine fields came later than the first records: ``agent_version``, ``machine``, ``reproduces``,
``success``, ``observation``, ``episodes.successes``, ``evaluations[].successes``,
``timing.evaluation_wall_time_s`` and ``timing.resumed_at_steps``. A record without them still has
schema ``mjinspect-bench-run/1``: the field is None in the `RunRecord` (not recorded, not "empty")
and left out when it is written again, so no migration is needed. A record without success
fields means success was not measured (the family is judged by return, or the record is older),
never a success rate of 0. The shipped JSON Schema
(``mjinspect schema run``) is generated from these dataclasses.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mjinspect.agents.registry import Budget
from mjinspect.bench.errors import BenchError
from mjinspect.errors import UserError

RECORD_SCHEMA = "mjinspect-bench-run/1"
PARTIAL_DIR = ".partial"  # checkpoints and locks under the results directory; never records

# A field with this metadata is absent from records written before it existed: None there, and
# left out of the JSON again (so such a record is rewritten byte for byte).
_LATER = {"later": True}


def _doc(text: str, **extra: Any) -> dict[str, Any]:
    return {"doc": text, **extra}


class RecordError(BenchError):
    """A run record that cannot be read; names the file and what is wrong with it."""


def setting_label(preset: str, overrides: Mapping[str, Any]) -> str:
    """``paper alpha=0.1``: a preset and what a sweep changed in it."""
    return " ".join([preset] + [f"{k}={v}" for k, v in overrides.items()])


@dataclass(frozen=True)
class Versions:
    """The versions of the libraries a run was trained with."""

    python: str
    mujoco: str
    gymnasium: str
    numpy: str
    mjinspect: str

    def items(self) -> Iterator[tuple[str, str]]:
        """``(library, version)`` pairs in record order, as a mapping's ``items()`` gives them."""
        return ((f.name, getattr(self, f.name)) for f in dataclasses.fields(self))


@dataclass(frozen=True)
class Blas:
    """One BLAS library loaded in the process that trained the run (``threadpoolctl`` facts)."""

    internal_api: str | None
    version: str | None
    architecture: str | None
    num_threads: int | None


@dataclass(frozen=True)
class Machine:
    """The CPU and BLAS kernel a run was trained with."""

    cpu: str
    cores: int | None
    blas: tuple[Blas, ...]


@dataclass(frozen=True)
class Reproduction:
    """The record a reproduction run trains again (``mjinspect bench --reproduce RECORD``): the
    same settings and seed, under the installed agent."""

    key: str = field(metadata=_doc("the run key of the record reproduced"))
    agent_version: int = field(metadata=_doc("the version of the agent that made that record"))


@dataclass(frozen=True)
class Episodes:
    """Every training episode, one entry per episode in each list."""

    returns: tuple[float, ...]
    lengths: tuple[int, ...]
    terminated: tuple[bool, ...]
    env_steps: tuple[int, ...] = field(
        metadata=_doc("total env steps of the run when the episode ended")
    )
    reward_terms: dict[str, tuple[float, ...]] = field(
        metadata=_doc("per-episode sums of each reward_* info term")
    )
    successes: tuple[float | None, ...] | None = field(
        default=None,
        metadata=_doc(
            "each training episode's success (1 or 0) by the run's success rule; absent where "
            "success is not measured",
            **_LATER,
        ),
    )


@dataclass(frozen=True)
class Evaluation:
    """Deterministic evaluation episodes at one point of training."""

    env_steps: int
    returns: tuple[float, ...]
    lengths: tuple[int, ...]
    successes: tuple[float, ...] | None = field(
        default=None,
        metadata=_doc(
            "each evaluation episode's success (1 or 0) by the run's success rule; absent where "
            "success is not measured",
            **_LATER,
        ),
    )

    @property
    def mean_return(self) -> float | None:
        """The mean return of its episodes; None without episodes."""
        return sum(self.returns) / len(self.returns) if self.returns else None

    @property
    def success_rate(self) -> float | None:
        """The fraction of its episodes that succeeded; None where success is not measured."""
        if not self.successes:
            return None
        return sum(self.successes) / len(self.successes)


@dataclass(frozen=True)
class SuccessInfo:
    """How a run's episodes were judged successful: the info key and protocol of its family
    (``mjinspect/data/families.toml``, `mjinspect.agents.common.SuccessRule`)."""

    key: str
    protocol: str = field(metadata=_doc("last, any, more_steps_than or none_left"))
    steps: int | None = field(default=None, metadata=_doc("for more_steps_than"))


@dataclass(frozen=True)
class FlatKey:
    """One key of a flattened Dict observation and its slice of the flat vector."""

    key: str
    shape: tuple[int, ...]
    start: int
    stop: int


@dataclass(frozen=True)
class ObservationWrapping:
    """How the env's Dict observation was made flat for the agent."""

    wrapper: str = field(metadata=_doc("gymnasium.wrappers.FlattenObservation"))
    keys: tuple[FlatKey, ...] = field(metadata=_doc("the keys in their flat order"))


@dataclass(frozen=True, kw_only=True)
class Timing:
    """How long a run took and what it used: the only part of a record that varies run to run."""

    wall_time_s: float = field(
        metadata=_doc("seconds of training, of the whole lockstep group for lockstep runs")
    )
    env_steps_per_s: float | None
    peak_rss_bytes: int = field(metadata=_doc("ru_maxrss of the process that trained it"))
    lockstep_runs: int = field(metadata=_doc("runs trained together in its process"))
    evaluation_wall_time_s: tuple[float | None, ...] | None = field(
        default=None,
        metadata=_doc(
            "wall time at which each evaluation point was reached (the order of evaluations); "
            "absent in records written before evaluation times were kept",
            **_LATER,
        ),
    )
    resumed_at_steps: tuple[int, ...] | None = field(
        default=None,
        metadata=_doc(
            "env steps at which the run resumed from a checkpoint; absent in older records",
            **_LATER,
        ),
    )
    finished_at: str = field(metadata=_doc("ISO 8601 UTC time the record was written"))


@dataclass(frozen=True, kw_only=True)
class RunRecord:
    """One benchmark run (``mjinspect bench``): its inputs, what it learned, how long it took."""

    schema: str = field(
        default=RECORD_SCHEMA, metadata=_doc(f"the record format and its version: {RECORD_SCHEMA}")
    )
    key: str = field(
        metadata=_doc(
            "first 16 hex digits of the SHA-256 of the canonical JSON of (env id, env kwargs, "
            "algorithm, full config, seed, budget): the file name"
        )
    )
    env_id: str
    env_kwargs: dict[str, Any]
    algo: str
    preset: str
    overrides: dict[str, Any] = field(metadata=_doc("config fields the sweep set or swept"))
    seed: int
    budget: Budget
    config: dict[str, Any] = field(metadata=_doc("the full config of the algorithm"))
    command: str
    versions: Versions
    agent_version: int | None = field(
        default=None,
        metadata=_doc(
            "the version of the agent that trained the run (`mjinspect.agents.registry."
            "AgentVersion`); absent in records written before it was kept, which are version 1",
            **_LATER,
        ),
    )
    machine: Machine | None = field(
        default=None, metadata=_doc("absent in records written before it was kept", **_LATER)
    )
    reproduces: Reproduction | None = field(
        default=None,
        metadata=_doc(
            "the record this run trains again with the same settings and seed under the "
            "installed agent (`mjinspect bench --reproduce`); absent in every other record, and "
            "a reproduction is left out of the summaries over seeds",
            **_LATER,
        ),
    )
    success: SuccessInfo | None = field(
        default=None,
        metadata=_doc(
            "the info key and protocol the run's episodes were judged successful by; absent "
            "where success is not measured (Gymnasium MuJoCo, dm_control, older records)",
            **_LATER,
        ),
    )
    observation: ObservationWrapping | None = field(
        default=None,
        metadata=_doc(
            "how a Dict observation was flattened for the agent; absent where the agent took "
            "the env's observation as it is",
            **_LATER,
        ),
    )
    env_steps: int
    episodes: Episodes
    evaluations: tuple[Evaluation, ...]
    notes: dict[str, Any] = field(metadata=_doc("the agent's facts about the run"))
    timing: Timing

    @property
    def agent(self) -> int:
        """The version of the agent that trained the run: 1 where the record does not say."""
        return 1 if self.agent_version is None else self.agent_version

    @property
    def setting(self) -> str:
        """``paper alpha=0.1``: the preset and what the sweep changed."""
        return setting_label(self.preset, self.overrides)

    def to_json(self) -> dict[str, Any]:
        """The record as JSON data, in record order (the inverse of `from_json`)."""
        return _to_json(self)

    def to_text(self) -> str:
        """The record file's text: indented JSON, one newline at the end."""
        return json.dumps(self.to_json(), indent=1, allow_nan=False) + "\n"

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> RunRecord:
        """A record from its JSON data (migrated to the current schema, if it is older).

        Raises:
            ValueError: not a run record, an unknown schema version, or a missing or mistyped
                field; the message names it.
        """
        data = migrate(data)
        try:
            return _from_json(data)
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            what = f"missing field {exc}" if isinstance(exc, KeyError) else str(exc)
            raise ValueError(f"not a valid {RECORD_SCHEMA} record: {what}") from None


def _to_json(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        out = {}
        for f in dataclasses.fields(value):
            v = getattr(value, f.name)
            if v is None and f.metadata.get("later"):
                continue
            out[f.name] = _to_json(v)
        return out
    if isinstance(value, dict):
        return {k: _to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_to_json(v) for v in value]
    return value


def _tuple(values: Sequence[Any] | None) -> tuple[Any, ...] | None:
    return None if values is None else tuple(values)


def _from_json(d: Mapping[str, Any]) -> RunRecord:
    ep, t, m, again = d["episodes"], d["timing"], d.get("machine"), d.get("reproduces")
    judged, wrapped = d.get("success"), d.get("observation")
    return RunRecord(
        schema=d["schema"],
        key=d["key"],
        env_id=d["env_id"],
        env_kwargs=dict(d["env_kwargs"]),
        algo=d["algo"],
        preset=d["preset"],
        overrides=dict(d["overrides"]),
        seed=d["seed"],
        budget=Budget(episodes=d["budget"]["episodes"], steps=d["budget"]["steps"]),
        config=dict(d["config"]),
        command=d["command"],
        versions=Versions(**d["versions"]),
        agent_version=d.get("agent_version"),
        machine=None
        if m is None
        else Machine(cpu=m["cpu"], cores=m["cores"], blas=tuple(Blas(**b) for b in m["blas"])),
        reproduces=None if again is None else Reproduction(**again),
        success=None if judged is None else SuccessInfo(**judged),
        observation=None if wrapped is None else _wrapping(wrapped),
        env_steps=d["env_steps"],
        episodes=Episodes(
            returns=tuple(ep["returns"]),
            lengths=tuple(ep["lengths"]),
            terminated=tuple(ep["terminated"]),
            env_steps=tuple(ep["env_steps"]),
            reward_terms={k: tuple(v) for k, v in ep["reward_terms"].items()},
            successes=_tuple(ep.get("successes")),
        ),
        evaluations=tuple(
            Evaluation(
                env_steps=p["env_steps"],
                returns=tuple(p["returns"]),
                lengths=tuple(p["lengths"]),
                successes=_tuple(p.get("successes")),
            )
            for p in d["evaluations"]
        ),  # fmt: skip
        notes=dict(d["notes"]),
        timing=Timing(
            wall_time_s=t["wall_time_s"],
            env_steps_per_s=t["env_steps_per_s"],
            peak_rss_bytes=t["peak_rss_bytes"],
            lockstep_runs=t["lockstep_runs"],
            evaluation_wall_time_s=_tuple(t.get("evaluation_wall_time_s")),
            resumed_at_steps=_tuple(t.get("resumed_at_steps")),
            finished_at=t["finished_at"],
        ),
    )


def _wrapping(d: Mapping[str, Any]) -> ObservationWrapping:
    keys = tuple(
        FlatKey(key=k["key"], shape=tuple(k["shape"]), start=k["start"], stop=k["stop"])
        for k in d["keys"]
    )
    return ObservationWrapping(wrapper=d["wrapper"], keys=keys)


def migrate(data: Mapping[str, Any]) -> Mapping[str, Any]:
    """``data`` in the current record schema.

    Version 1 is the only one so far: every record written since the first has it, and the
    fields added later are optional (see the module docstring), so this only checks the version.

    Raises:
        ValueError: not a run record, or a schema version this mjinspect does not know.
    """
    schema = data.get("schema") if isinstance(data, Mapping) else None
    if schema == RECORD_SCHEMA:
        return data
    if isinstance(schema, str) and schema.startswith("mjinspect-bench-run/"):
        raise ValueError(
            f"schema {schema} is not one this mjinspect reads ({RECORD_SCHEMA}); upgrade mjinspect"
        )
    raise ValueError(f"not a run record (schema {schema!r}, not {RECORD_SCHEMA})")


def write_record(path: Path, record: RunRecord) -> Path:
    """Write one record atomically (temporary file in the same directory, fsync, rename)."""
    from mjinspect.atomic import atomic_write_text

    try:
        return atomic_write_text(path, record.to_text())
    except UserError as exc:
        raise BenchError(str(exc)) from None


def read_record(path: Path) -> RunRecord:
    """The record in one file.

    Raises:
        RecordError: it cannot be read or is not a valid run record.
    """
    data = _read_json(path)
    try:
        return RunRecord.from_json(data)
    except ValueError as exc:
        raise RecordError(f"run record '{path}': {exc}") from None


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RecordError(f"cannot read run record '{path}': {exc}; delete it to rerun") from None


def json_files(
    results_dir: str | os.PathLike[str], *, schema: str | None = None
) -> list[tuple[Path, Any]]:
    """``(path, parsed JSON)`` of every JSON file under ``results_dir`` (whose ``schema`` is
    ``schema``, if given), sorted by path. Temporary files (names starting with '.') and the
    ``.partial`` directory of checkpoints are skipped.

    Raises:
        BenchError: the directory does not exist or a JSON file cannot be parsed.
    """
    root = Path(results_dir)
    if not root.is_dir():
        raise BenchError(f"no results directory '{root}': run `mjinspect bench` first")
    found = []
    for path in sorted(root.rglob("*.json")):
        if path.name.startswith(".") or PARTIAL_DIR in path.relative_to(root).parts[:-1]:
            continue
        data = _read_json(path)
        if schema is None or (isinstance(data, dict) and data.get("schema") == schema):
            found.append((path, data))
    return found


def load_record_files(results_dir: str | os.PathLike[str]) -> list[tuple[Path, RunRecord]]:
    """``(path, record)`` of every run record under ``results_dir``, sorted by path.

    JSON of other schemas (external runs, reports) is skipped; a record of a newer or older
    schema version is migrated, or refused if it cannot be.

    Raises:
        BenchError: the directory does not exist, or a record cannot be parsed or read.
    """
    out = []
    for path, data in json_files(results_dir):
        schema = data.get("schema") if isinstance(data, dict) else None
        if not (isinstance(schema, str) and schema.startswith("mjinspect-bench-run/")):
            continue
        try:
            out.append((path, RunRecord.from_json(data)))
        except ValueError as exc:
            raise RecordError(f"run record '{path}': {exc}") from None
    return out


def load_records(results_dir: str | os.PathLike[str]) -> list[RunRecord]:
    """Every run record under ``results_dir`` (other JSON is skipped), sorted by path.

    Raises:
        BenchError: the directory does not exist or a record cannot be parsed.
    """
    return [record for _, record in load_record_files(results_dir)]
