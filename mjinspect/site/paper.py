"""The paper page's data: what the seed paper reports (``mjinspect/data/paper.toml``, verbatim)
next to the recorded HalfCheetah runs that repeat its experiments.

`mjinspect.site.claims` judges each of its findings against those runs; this module gives the
quotes and numbers (`paper`) and the page's tables of our runs per learning rate and per DDPG
architecture (`paper_rows`).
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from typing import Any

from mjinspect.site.benchmarks import Benchmarks, BenchRow
from mjinspect.site.tasks import task_version


@dataclass(frozen=True)
class PaperDDPG:
    """One DDPG architecture as the paper reports it (HalfCheetah, 10 episodes of 1000 steps)."""

    hidden: tuple[int, ...]
    preset: str  # mjinspect's preset for it
    first: str  # the paper's number, verbatim
    after_ten: str
    quote: str


@dataclass(frozen=True)
class Paper:
    """What the paper says: its title, the tabular sweep's α grid and findings, its DDPG runs."""

    title: str
    tabular_alphas: tuple[float, ...]
    tabular_quotes: tuple[str, ...]
    ddpg: tuple[PaperDDPG, ...]


def paper() -> Paper:
    """The paper's numbers and quotes, from ``mjinspect/data/paper.toml``."""
    raw = tomllib.loads((resources.files("mjinspect") / "data" / "paper.toml").read_text("utf-8"))
    return Paper(
        title=raw["title"],
        tabular_alphas=tuple(float(a) for a in raw["tabular_alphas"]),
        tabular_quotes=tuple(raw["tabular_quotes"]),
        ddpg=tuple(
            PaperDDPG(
                hidden=tuple(d["hidden"]),
                preset=d["preset"],
                first=d["first"],
                after_ten=d["after_ten"],
                quote=d["quote"],
            )
            for d in raw["ddpg"]
        ),
    )


@dataclass(frozen=True)
class AlphaRow:
    """One learning rate of the tabular sweep: our Q-learning and SARSA rows at it."""

    alpha: float
    qlearning: tuple[BenchRow, ...]
    sarsa: tuple[BenchRow, ...]


@dataclass(frozen=True)
class DDPGRow:
    """One of the paper's DDPG architectures and our rows with its hidden layers."""

    paper: PaperDDPG
    ours: tuple[BenchRow, ...]


def _cfg(row: BenchRow) -> dict[str, Any]:
    return row.group.records[0].config


def paper_rows(
    bench: Benchmarks, source: Paper
) -> tuple[tuple[AlphaRow, ...], tuple[DDPGRow, ...]]:
    """Our recorded HalfCheetah runs that match the paper's experiments."""
    cheetah = [
        row
        for env_id, t in sorted(bench.tasks.items())
        if (task_version(env_id) or ("",))[0] == "HalfCheetah"
        for row in t.rows
        if not row.group.env_kwargs
    ]
    alphas = sorted(
        {float(_cfg(r)["alpha"]) for r in cheetah if "alpha" in _cfg(r)}
        | set(source.tabular_alphas)
    )
    tabular = tuple(
        AlphaRow(
            alpha=a,
            qlearning=tuple(
                r for r in cheetah if r.group.algo == "qlearning" and _cfg(r).get("alpha") == a
            ),
            sarsa=tuple(
                r for r in cheetah if r.group.algo == "sarsa" and _cfg(r).get("alpha") == a
            ),
        )
        for a in alphas
    )
    ddpg = tuple(
        DDPGRow(
            paper=p,
            ours=tuple(
                r
                for r in cheetah
                if r.group.algo == "ddpg" and tuple(_cfg(r).get("hidden") or ()) == p.hidden
            ),
        )
        for p in source.ddpg
    )
    return tabular, ddpg
