"""A table of goal values per task ("| Task | Description | Joint Type | Goal |", Franka
Kitchen's: ``"microwave" | Open the microwave door | hinge | 0.37``) against the env.

A table is a goal table when one of its columns is headed "Goal" and its first column names a
sub-key of the Dict observation's ``desired_goal`` (quoted or not). For each task row:

- the goal value (a number or a list) against the values ``desired_goal/<task>`` held over the
  report's rollout (``report.stats``: the minimum and maximum of each index; a goal that moved
  between resets is not judged);
- the joint type against the joints ``achieved_goal/<task>`` copies (the observation layout's
  attribution of those indices names the joint of each).

A task the env was not built with (its ``desired_goal`` has no such key) is not judged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from mjinspect.audit import docstring as ds
from mjinspect.audit.check.common import JOINT_TYPES, Checked, Where, column, num_text
from mjinspect.audit.result import FindingKind, NotJudged, TableSummary
from mjinspect.introspect.report import EnvReport

DESIRED, ACHIEVED = "desired_goal/", "achieved_goal/"


def is_goal_table(table: ds.Table, report: EnvReport) -> bool:
    """Whether ``table`` is a goal table of ``report``'s env (see the module docstring)."""
    obs = report.observation
    if obs is None or column(table.header, "goal") is None or not table.rows:
        return False
    tasks = {k.name[len(DESIRED) :] for k in obs.keys if k.name and k.name.startswith(DESIRED)}
    return any(_task(row.cells[0]) in tasks for row in table.rows)


def _task(cell: str) -> str:
    return cell.strip().strip("`").strip().strip("\"'")


def _desired(report: EnvReport, task: str) -> tuple[list[float], bool] | None:
    """The values ``desired_goal/<task>`` held over the rollout, and whether they stayed the
    same; None when the report has no rollout statistics of that key."""
    st = report.stats
    if st is None or not st.key:
        return None
    at = sorted((st.key_index[n], n) for n, k in enumerate(st.key) if k == DESIRED + task)
    if not at:
        return None
    lo = [st.min[n] for _, n in at]
    hi = [st.max[n] for _, n in at]
    fixed = all(
        math.isclose(x, y, rel_tol=1e-12, abs_tol=1e-12) for x, y in zip(lo, hi, strict=True)
    )
    return lo, fixed


def _values(cell: str) -> list[float] | None:
    ok, value = ds.parse_default(cell.strip().strip("`"))
    if not ok:
        return None
    items = value if isinstance(value, (list, tuple)) else [value]
    if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in items):
        return None
    return [float(x) for x in items]


def check_goals(a: Checked, report: EnvReport, tables: Sequence[ds.Table]) -> None:
    """Each goal table's rows (see the module docstring)."""
    obs = report.observation
    if obs is None:
        return
    keys = {k.name for k in obs.keys if k.name}
    joint_types = {j.label: j.type for j in report.model.joints if j.named}
    for table in tables:
        goal_col = column(table.header, "goal")
        type_col = column(table.header, "joint type", "joint")
        parsed = 0
        for row in table.rows:
            task = _task(row.cells[0])
            where = Where(row.line, table.section)
            if DESIRED + task not in keys:
                a.not_judged.append(
                    NotJudged(row.line, row.text, f"the env was made without the task {task!r}")
                )
                continue
            parsed += 1
            if goal_col is not None:
                _goal_value(a, report, where, row, task, row.cells[goal_col])
            if type_col is not None:
                _joint_type(a, report, joint_types, where, row, task, row.cells[type_col])
        a.tables.append(
            TableSummary(table.line, table.section, "goals", table.header, len(table.rows), parsed)
        )


def _goal_value(
    a: Checked, report: EnvReport, where: Where, row: ds.TableRow, task: str, cell: str
) -> None:
    said = _values(cell)
    if said is None:
        a.unreadable(where, cell, "the goal cell is not a number or a list of numbers")
        return
    measured = _desired(report, task)
    if measured is None:
        a.not_judged.append(
            NotJudged(row.line, cell.strip(), f"no rollout values of desired_goal[{task!r}]")
        )
        return
    values, fixed = measured
    if not fixed:
        a.not_judged.append(
            NotJudged(row.line, cell.strip(), f"desired_goal[{task!r}] changes between resets")
        )
        return
    a.checked += 1
    same = len(said) == len(values) and all(
        math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-9) for x, y in zip(said, values, strict=True)
    )
    if not same:
        shown = ", ".join(num_text(v) for v in values)
        a.find(
            FindingKind.GOAL_VALUE,
            where,
            f"{row.cells[0].strip()}: {cell.strip()}",
            f"desired_goal[{task!r}] is [{shown}] over the rollout's {report.stats.steps} steps",
            indices=tuple(range(len(values))),
            key=DESIRED + task,
            space="observation",
        )


def _joint_type(
    a: Checked,
    report: EnvReport,
    joint_types: dict[str, str],
    where: Where,
    row: ds.TableRow,
    task: str,
    cell: str,
) -> None:
    said = cell.strip().lower()
    if said not in JOINT_TYPES:
        return
    rows = [r for r in report.observation.rows if r.key == ACHIEVED + task]
    joints = list(
        dict.fromkeys(r.entity for r in rows if r.entity_type == "joint" and r.field == "qpos")
    )
    if not rows or len(joints) != len({r.entity for r in rows}) or not joints:
        a.not_judged.append(
            NotJudged(row.line, cell.strip(), f"achieved_goal[{task!r}] is not read from joints")
        )
        return
    a.checked += 1
    types = [joint_types.get(j) for j in joints]
    if all(t == said for t in types):
        return
    per = [
        f"achieved_goal[{task!r}][{', '.join(str(r.index) for r in rows if r.entity == j)}] "
        f"is qpos of {j}, a {t} joint"
        for j, t in zip(joints, types, strict=True)
    ]
    a.find(
        FindingKind.JOINT_TYPE,
        where,
        f"{row.cells[0].strip()}: {cell.strip()}",
        "; ".join(per),
        indices=tuple(r.index for r in rows),
        key=ACHIEVED + task,
        space="observation",
    )
