"""Recall of `mjinspect audit` against a hand-made set of known documentation errors.

``benchmarks/audit/known.toml`` lists disagreements between the docstrings of Gymnasium-Robotics'
envs (Adroit door/hammer/pen/relocate, PointMaze, AntMaze v5, the four Mujoco Fetch tasks, Shadow
Hand reach and block/egg/pen, Franka Kitchen) and five Gymnasium v5 tasks (Ant, Hopper, Humanoid,
Reacher, Pusher) and the envs themselves. The set was made in December 2026 (branch b6-known)
without looking at the audit's findings: each docstring was printed with line numbers, read
against the env's source and model, and every entry was measured on the live env with default
arguments (Adroit and Maze under MuJoCo 4.0.1, Fetch, Hand and Kitchen under MuJoCo 3.3.0).
Each entry has the audited id, the docstring lines, a kind (one of ``FindingKind``'s values where
one fits, else a descriptive word), the claim, the truth and the evidence. Its lines are the
audit's numbering, lines of the raw ``Cls.__doc__`` (line 1 is the empty line after the opening
quotes): ``inspect.cleandoc``'s numbering + 1 for every class here.

This script reads the committed audits (``SITE/reports/*/*.audit.json``) and says, per family
and overall, how many known entries a finding matches: the same id and at least one shared
docstring line (a finding's ``line``, ``lines`` or its parts' lines). It lists the known entries no
finding matches (misses) and the findings that match no known entry (candidates for a precision
check: a real error the set lacks, or a false finding). A match by line alone can pair a finding
with another claim on the same row or bullet, so the table also counts the matches whose finding
has the entry's kind ("same kind").

    python benchmarks/audit_recall.py [--site site] [--known benchmarks/audit/known.toml]
"""

from __future__ import annotations

import argparse
import json
import tomllib
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent


@dataclass(frozen=True)
class Known:
    """One known wrong claim: the id audited, its docstring lines and what it says."""

    id: str
    lines: frozenset[int]
    kind: str
    docs: str
    truth: str


@dataclass(frozen=True)
class Found:
    """One finding of a committed audit, with every docstring line it names."""

    family: str
    id: str
    kind: str
    lines: frozenset[int]
    docs: str
    truth: str


def load_known(path: Path) -> list[Known]:
    """Return the entries of the known-errors TOML file, in file order."""
    data = tomllib.loads(path.read_text())
    return [
        Known(k["id"], frozenset(k["lines"]), k["kind"], k["docs"], k["truth"])
        for k in data["known"]
    ]


def finding_lines(finding: dict) -> frozenset[int]:
    """Return the docstring lines a finding names: its line, its runs' lines, its parts' lines."""
    lines = {finding["line"], *finding.get("lines", ())}
    lines.update(part["line"] for part in finding.get("parts", ()))
    return frozenset(lines)


def load_audits(site: Path) -> tuple[dict[str, str], list[Found]]:
    """Return each audited id's family (its reports folder) and every finding of the audits."""
    families: dict[str, str] = {}
    found: list[Found] = []
    for path in sorted(site.glob("reports/*/*.audit.json")):
        audit = json.loads(path.read_text())["audit"]
        family = path.parent.name
        families[audit["target"]] = family
        for f in audit["findings"]:
            found.append(
                Found(family, audit["target"], f["kind"], finding_lines(f), f["docs"], f["truth"])
            )
    return families, found


def matches(known: Known, found: Found) -> bool:
    """Whether a finding is about the known entry: the same id and a shared docstring line."""
    return known.id == found.id and bool(known.lines & found.lines)


def short(text: str, width: int = 90) -> str:
    """Return text on one line, cut to width characters."""
    text = " ".join(text.split())
    return text if len(text) <= width else text[: width - 1] + "…"


def main(argv: list[str] | None = None) -> int:
    """Print recall per family, the missed entries and the unmatched findings; return 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--site", type=Path, default=HERE.parent / "site")
    parser.add_argument("--known", type=Path, default=HERE / "audit" / "known.toml")
    args = parser.parse_args(argv)
    known = load_known(args.known)
    families, found = load_audits(args.site)
    ids = {k.id for k in known}

    rows: dict[str, list[int]] = {}
    missed: list[tuple[str, Known]] = []
    for k in known:
        family = families.get(k.id, "(not audited)")
        hits = [f for f in found if matches(k, f)]
        hit = bool(hits)
        row = rows.setdefault(family, [0, 0, 0])
        row[0] += 1
        row[1] += hit
        row[2] += any(f.kind == k.kind for f in hits)
        if not hit:
            missed.append((family, k))
    unmatched = [f for f in found if f.id in ids and not any(matches(k, f) for k in known)]
    per_family = {fam: sum(1 for f in found if f.family == fam and f.id in ids) for fam in rows}

    print(f"known entries: {len(known)} over {len(ids)} ids; audits read from {args.site}")
    head = ("family", "known", "matched", "recall", "same kind", "findings", "unmatched")
    print(f"{head[0]:<16}" + "".join(f"{h:>11}" for h in head[1:]))
    for fam in sorted(rows):
        n, hit, same = rows[fam]
        un = sum(1 for f in unmatched if f.family == fam)
        cells = (n, hit, f"{hit / n:.0%}", same, per_family[fam], un)
        print(f"{fam:<16}" + "".join(f"{c:>11}" for c in cells))
    total = len(known)
    hit, same = sum(r[1] for r in rows.values()), sum(r[2] for r in rows.values())
    cells = (total, hit, f"{hit / total:.0%}", same, sum(per_family.values()), len(unmatched))
    print(f"{'overall':<16}" + "".join(f"{c:>11}" for c in cells))

    print(f"\nmissed ({len(missed)}):")
    for fam, k in missed:
        print(f"  [{fam}] {k.id} lines {sorted(k.lines)} {k.kind}: {short(k.docs)}")
    print(f"\nfindings matching no known entry ({len(unmatched)}), on the ids of the set:")
    for f in unmatched:
        print(f"  [{f.family}] {f.id} lines {sorted(f.lines)} {f.kind}: {short(f.docs, 70)}"
              f" → {short(f.truth, 60)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
