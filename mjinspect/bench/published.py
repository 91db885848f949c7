"""Published numbers to show beside ours, with their sources (``mjinspect/data/published.toml``).

Ours are measured the same way from our records (e.g. the TD3 paper's "max average return",
`mjinspect.bench.evals.max_average_eval`).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import NamedTuple


def family(env_id: str) -> str:
    """``HalfCheetah-v5`` → ``HalfCheetah``."""
    return env_id.rsplit("-v", 1)[0]


class Column(NamedTuple):
    """One column of a source's results table: which of our algorithms it compares with."""

    algo: str
    label: str
    note: str


@dataclass(frozen=True)
class Source:
    """A paper (or other publication) and how it measured its numbers."""

    key: str
    citation: str
    url: str
    measure: str
    metric: str  # how ours is measured for the comparison: max_average_eval
    env_version: str
    steps: int
    trials: int
    columns: tuple[Column, ...]


@dataclass(frozen=True)
class Published:
    """One published number: a source's value for one task family and column."""

    source: Source
    family: str
    algo: str
    label: str
    value: float
    env_id: str  # the task the source ran (``HalfCheetah-v1``), not the one recorded here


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
            columns=tuple(Column(c["algo"], c["label"], c["note"]) for c in s["column"]),
        )
        for s in data["source"]
    }
    out = []
    for r in data["result"]:
        src = sources[r["source"]]
        for col in src.columns:
            if col.label in r["values"]:
                out.append(Published(src, r["family"], col.algo, col.label,
                                     float(r["values"][col.label]), r["env_id"]))  # fmt: skip
    return out
