"""The paper page's data: what the seed paper reports (``mjinspect/data/paper.toml``, verbatim)
next to the recorded HalfCheetah runs that repeat its experiments, and its citation as its LaTeX
source gives it (``mjinspect/site_assets/paper.tex``, a verbatim copy of the seed's ``paper.tex``,
which the site ships under ``assets/mjinspect/`` and links).

`mjinspect.site.claims` judges each of its findings against those runs; this module gives the
quotes and numbers (`paper`) and the page's tables of our runs per learning rate and per DDPG
architecture (`paper_rows`).
"""

from __future__ import annotations

import re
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


# Where the site ships the paper's source (`mjinspect.site.pages.static_assets`), under docs/.
PAPER_SOURCE = "assets/mjinspect/paper.tex"


@dataclass(frozen=True)
class Author:
    """One author as ``\\author`` gives them: the name and the marks of their affiliations."""

    name: str
    marks: tuple[str, ...]


@dataclass(frozen=True)
class Affiliation:
    """One ``\\affiliations`` entry: its mark (``1``) and lines (institution, address, emails)."""

    mark: str
    lines: tuple[str, ...]


@dataclass(frozen=True)
class Citation:
    """The paper's title, authors and affiliations, read from its LaTeX source; ``source`` is the
    path of that source under docs/."""

    title: str
    authors: tuple[Author, ...]
    affiliations: tuple[Affiliation, ...]
    source: str


def _argument(tex: str, command: str) -> str:
    """The brace-balanced argument of the first ``\\command{…}`` of ``tex``.

    Raises:
        ValueError: ``tex`` has no such command, or its braces do not close.
    """
    start = tex.find(f"\\{command}{{")
    if start < 0:
        raise ValueError(f"paper.tex has no \\{command}{{...}}")
    i = start + len(command) + 2
    depth = 1
    for j in range(i, len(tex)):
        depth += {"{": 1, "}": -1}.get(tex[j], 0)
        if depth == 0:
            return tex[i:j]
    raise ValueError(f"the braces of paper.tex's \\{command} do not close")


_MARK = re.compile(r"\\textsuperscript\{\s*(?:\\rm\s+)?([^{}]*?)\s*\}")


def _lines(text: str) -> list[str]:
    """The non-empty lines of a LaTeX argument, split at ``\\\\`` and newlines, spaces joined."""
    parts = re.split(r"\\\\|\n", text)
    return [" ".join(p.split()) for p in parts if p.strip()]


def _top_level_split(text: str) -> list[str]:
    """``text`` split at the commas outside braces (``A\\textsuperscript{1,2}, B``: two parts)."""
    parts, depth, start = [], 0, 0
    for i, ch in enumerate(text):
        depth += {"{": 1, "}": -1}.get(ch, 0)
        if ch == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    return [*parts, text[start:]]


def citation(tex: str) -> Citation:
    """The citation of the paper whose LaTeX source is ``tex`` (its ``\\title``, ``\\author``
    and ``\\affiliations``, as AAAI's style writes them).

    Raises:
        ValueError: one of them is missing.
    """
    title = " ".join(_lines(_argument(tex, "title")))
    authors = []
    for part in _top_level_split(" ".join(_lines(_argument(tex, "author")))):
        marks = tuple(m.strip() for m in _MARK.findall(part))
        name = " ".join(_MARK.sub(" ", part).split())
        if name:
            authors.append(Author(name, marks))
    affiliations: list[Affiliation] = []
    for line in _lines(_argument(tex, "affiliations")):
        mark = _MARK.match(line)
        if mark is not None or not affiliations:
            text = line[mark.end() :].strip() if mark is not None else line
            affiliations.append(Affiliation(mark.group(1) if mark else "", (text,)))
        else:
            last = affiliations[-1]
            affiliations[-1] = Affiliation(last.mark, (*last.lines, line))
    return Citation(title, tuple(authors), tuple(affiliations), PAPER_SOURCE)


def paper_citation() -> Citation:
    """The citation of the seed paper, from the shipped copy of its source."""
    tex = (resources.files("mjinspect") / "site_assets" / "paper.tex").read_text("utf-8")
    return citation(tex)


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
