"""What the checks of `mjinspect.audit.check` share: the collector of their findings
(`Checked`), where a claim stands (`Where`), the model's names, and how documented values are read
against the report's (numbers, float32 bounds, table columns, index spans).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from mjinspect.audit import docstring as ds
from mjinspect.audit.result import Finding, FindingKind, NotJudged, TableSummary, Unparsed
from mjinspect.introspect.report import EnvReport

OBSERVATION = "Observation Space"
ACTION = "Action Space"
HISTORY = "Version History"
JOINT_TYPES = {"hinge", "slide", "free", "ball"}
FUNCTIONS = ("sin", "cos")
QUATERNION = {"qw", "qx", "qy", "qz"}
ROTATIONAL = ("torque", "ang")  # MuJoCo's spatial vectors: rotation first


@dataclass
class Checked:
    """What the check collects (findings before consecutive ones are merged): findings, rows
    not read, claims not judged, the tables read, and how many claims were checked."""

    findings: list[Finding] = field(default_factory=list)
    unparsed: list[Unparsed] = field(default_factory=list)
    not_judged: list[NotJudged] = field(default_factory=list)
    tables: list[TableSummary] = field(default_factory=list)
    checked: int = 0

    def find(self, kind: FindingKind, where: Any, docs: str, truth: str, **kw: Any) -> None:
        self.findings.append(Finding(kind, where.section, where.line, docs, truth, **kw))

    def unreadable(self, where: Any, text: str, why: str) -> None:
        self.unparsed.append(Unparsed(where.line, where.section, text, why))


@dataclass(frozen=True)
class Where:
    """Where in the docstring a claim is: its line and section."""

    line: int
    section: str


def model_names(report: EnvReport) -> dict[str, str]:
    """Every named element of the model: name → its kind (joint, body, site …)."""
    m = report.model
    out: dict[str, str] = {}
    groups: list[tuple[str, Iterable[Any]]] = [
        ("tendon", m.tendons),
        ("sensor", m.sensors),
        ("actuator", m.actuators),
        ("geom", (g for b in m.bodies for g in b.geoms)),
        ("site", (s for b in m.bodies for s in b.sites)),
        ("body", m.bodies),
        ("joint", m.joints),
    ]
    for kind, items in groups:  # later kinds win a shared name: a joint before a body
        for item in items:
            if item.named:
                out[item.label] = kind
    return out


def in_section(section: str, line: ds.Line | ds.Table) -> bool:
    return line.top == section or line.section == section


def num_text(x: float | None) -> str:
    if x is None:
        return "?"
    if math.isinf(x):
        return "Inf" if x > 0 else "-Inf"
    return f"{x:g}"


def same_value(a: Any, b: Any) -> bool:
    """Documented and coded values equal (numbers to 1e-9, sequences elementwise)."""
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b or (isinstance(a, bool) and isinstance(b, bool) and a == b)
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return a == b or math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same_value(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_value(a[k], b[k]) for k in a)
    return a == b


def close32(a: float | None, b: float) -> bool:
    """Equal as a float32 action bound is (Box bounds are float32: -0.4 is -0.4000000059…)."""
    if a is None:
        return False
    return a == b or math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-9)


def column(header: Sequence[str], *names: str) -> int | None:
    low = [h.strip().lower() for h in header]
    for name in names:
        if name in low:
            return low.index(name)
    return None


def name_columns(header: Sequence[str]) -> list[int]:
    return [i for i, h in enumerate(header) if "name" in h.lower()]


def spans(indices: Iterable[int]) -> list[tuple[int, int]]:
    out: list[tuple[int, int]] = []
    for i in sorted(set(indices)):
        if out and i == out[-1][1] + 1:
            out[-1] = (out[-1][0], i)
        else:
            out.append((i, i))
    return out


def span_text(lo: int, hi: int) -> str:
    return str(lo) if lo == hi else f"{lo}–{hi}"


def span_list(indices: Sequence[int]) -> str:
    return ", ".join(span_text(lo, hi) for lo, hi in spans(indices))


def box_sizes(a: Checked, prose: list[ds.Line], size: int, space: str) -> None:
    """The unconditional ``Box(…)`` sizes of ``prose`` against ``size`` (a conditional one, "In
    this case, …", is judged under its arguments: `mjinspect.audit.check.conditions`)."""
    for claim in ds.box_claims(prose):
        if claim.conditional:
            continue
        a.checked += 1
        if claim.size != size:
            kind = (
                FindingKind.OBSERVATION_SIZE
                if space == "observation"
                else (FindingKind.ACTION_SIZE)
            )
            a.find(
                kind,
                Where(claim.line, OBSERVATION if space == "observation" else ACTION),
                claim.words,
                f"the {space} has {size} entries",
                space=space,
            )
