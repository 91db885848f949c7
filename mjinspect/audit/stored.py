"""The site's committed audits: ``<out>/reports/<family>/<slug>.audit.json`` beside each report.

An audit is computed from the committed report, the installed env class's docstring and a few
live probes of the env (its arguments, resets, actuator laws and spaces under other arguments;
no env is described), and stored with what it was computed from: the SHA-256 of the report file
and the versions of mjinspect and of the package the docstring came from. A build where the
env's class is not importable (Meta-World absent), or where its family was not measured to build
on the installed MuJoCo (Fetch, Shadow Hand and Kitchen beside mujoco 4: their probes would fail
and leave claims not judged that the family's own venv judges), reuses the stored audit, so pages
render the same from committed files everywhere.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from mjinspect.audit import audit_of
from mjinspect.audit.result import AuditReport
from mjinspect.errors import UserError
from mjinspect.introspect.report import EnvReport, from_jsonable, to_jsonable

REPORTS = "reports"
SUFFIX = ".audit.json"


@dataclass(frozen=True)
class StoredAudit:
    """An audit and what it was computed from."""

    report_sha256: str  # of the committed <slug>.json it was computed from
    versions: dict[str, str]  # mjinspect's and the docstring's package's
    audit: AuditReport


@dataclass(frozen=True)
class AuditRefresh:
    """What `refresh_audits` did: paths written, audits kept as they were, and the tasks it
    could not audit here with why (their stored audit, if any, is reused)."""

    written: tuple[str, ...]
    unchanged: int
    reused: dict[str, str]  # task path → why it was not computed here


def audit_path(out: Path, family: str, slug: str) -> Path:
    return out / REPORTS / family / f"{slug}{SUFFIX}"


def read_audit(out: Path, family: str, slug: str) -> StoredAudit | None:
    """The stored audit of a task, or None when there is none (or it is not readable)."""
    path = audit_path(out, family, slug)
    try:
        return from_jsonable(StoredAudit, json.loads(path.read_text(encoding="utf-8")))
    except (OSError, ValueError, TypeError):
        return None


@functools.cache
def module_distributions() -> dict[str, list[str]]:
    """Top-level module → the distributions holding it. Walks every installed distribution's
    file list (about 1 s here): read once per process (the site's env-code step asked it once
    per page, 170 s of a 214 s page build)."""
    return importlib.metadata.packages_distributions()


def _versions(audit: AuditReport) -> dict[str, str]:
    from mjinspect import __version__

    out = {"mjinspect": __version__}
    if audit.documented_by:
        top = audit.documented_by.split(".")[0]
        for dist in module_distributions().get(top, [])[:1]:
            out[dist] = importlib.metadata.version(dist)
    return out


def _dump(stored: StoredAudit) -> bytes:
    # compact, as the reports beside it: index lists would take a line per index
    text = json.dumps(to_jsonable(stored), ensure_ascii=False, separators=(",", ":"))
    return (text + "\n").encode()


def _reports(out: Path) -> Iterable[tuple[str, str, Path]]:
    for path in sorted((out / REPORTS).glob("*/*.json")):
        name = path.name
        if name.endswith((".site.json", ".code.json", SUFFIX)) or name == "family.json":
            continue
        yield path.parent.name, name[: -len(".json")], path


def not_built_here(family: str) -> str | None:
    """Why the env of a task of ``family`` (a family's name, its reports' directory) is not
    probed here: the installed MuJoCo is outside the versions the family was measured to build
    on (`mjinspect.introspect.families`); None: it is, or the family is not catalogued."""
    from mjinspect.introspect.families import families, mujoco_version, version_key

    fam = next((f for f in families() if f.name == family), None)
    good = fam.builds_on() if fam is not None else []
    installed = mujoco_version()
    if fam is None or not good:
        return None
    if version_key(good[0]) <= version_key(installed) <= version_key(good[-1]):
        return None
    return (
        f"{fam.title} builds on mujoco {fam.range_text()} and mujoco {installed} is installed: "
        "its audit is made in a venv with its pins (`bash scripts/build-site`)"
    )


def refresh_audits(
    out: str | Path = "site", *, tasks: Iterable[tuple[str, str]] | None = None
) -> AuditRefresh:
    """(Re)compute the stored audit of every committed report under ``out`` (or of ``tasks``,
    ``(family, slug)`` pairs), writing a file only when its content changes.

    Args:
        out: the site project directory.
        tasks: only these tasks; default every report stored.

    Raises:
        UserError: ``out`` has no ``reports`` directory.
    """
    from mjinspect.atomic import atomic_write_text

    root = Path(out)
    if not (root / REPORTS).is_dir():
        raise UserError(
            f"{root / REPORTS} does not exist: there are no committed reports to audit; "
            "`mjinspect site build --reports-only` writes them"
        )
    wanted = None if tasks is None else set(tasks)
    written: list[str] = []
    unchanged = 0
    reused: dict[str, str] = {}
    for family, slug, path in _reports(root):
        if wanted is not None and (family, slug) not in wanted:
            continue
        why = not_built_here(family)
        if why is not None:
            reused[f"{family}/{slug}"] = why
            continue
        data = path.read_bytes()
        try:
            report = from_jsonable(EnvReport, json.loads(data))
            audit = audit_of(report)
        except UserError as exc:
            reused[f"{family}/{slug}"] = str(exc)
            continue
        stored = StoredAudit(hashlib.sha256(data).hexdigest(), _versions(audit), audit)
        target = audit_path(root, family, slug)
        text = _dump(stored)
        try:
            if target.read_bytes() == text:
                unchanged += 1
                continue
        except OSError:
            pass
        atomic_write_text(target, text.decode())
        written.append(target.relative_to(root).as_posix())
    return AuditRefresh(tuple(written), unchanged, reused)
