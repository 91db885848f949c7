"""The site's committed reports: what the pages are rendered from.

Under ``<out>/reports/<family>/`` (``site/reports/fetch/`` …)::

    family.json        the family's plan (`mjinspect.site.atlas.FamilyAtlas`) and the versions
                       of the install that made it
    <slug>.json        a task's report: `mjinspect describe --format json`'s data (compact),
                       checked against the shipped describe schema when written and read
    <slug>.site.json   how it was made (target, kwargs, steps, seed, the cache key of its inputs),
                       why a section is missing, and its picture set's names and sizes
    <slug>.audit.json  its documentation audit (`mjinspect.audit.stored`)
    <slug>.code.json   its gym.make call, arguments and docstring quote (`mjinspect.site.envcode`)

A family is described by an install on which it builds (Gymnasium-Robotics' Fetch needs
mujoco ≤ 3.11, so it is made in a venv with its own pins); every other install renders its pages
from these files. Each is written atomically, a task's files as soon as it is described, so an
interrupted build keeps what it finished.
"""

from __future__ import annotations

import contextlib
import functools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mjinspect.errors import UserError
from mjinspect.introspect.report import EnvReport, from_jsonable, to_jsonable
from mjinspect.site.atlas import FamilyAtlas
from mjinspect.site.cache import write_file
from mjinspect.site.pictures import PictureSet

REPORTS = "reports"
FAMILY_FILE = "family.json"


@dataclass(frozen=True)
class TaskMeta:
    """How a stored report was made, and what else its page needs."""

    target: str
    kwargs: dict[str, Any]
    steps: int
    seed: int
    key: str  # the cache key of its inputs (`mjinspect.site.cache.report_key`)
    layout_error: str | None = None  # the observation layout failed its verification
    error: str | None = None  # describe refused the task (one line); the report is absent
    pictures: PictureSet | None = None
    pictures_error: str | None = None  # why the pictures could not be made (the env's step)


@dataclass(frozen=True)
class StoredFamily:
    """A family's committed plan and the versions of the install that made it."""

    atlas: FamilyAtlas
    versions: dict[str, str]


def family_dir(out: Path, family: str) -> Path:
    return out / REPORTS / family


def _dump(value: Any) -> bytes:
    return (json.dumps(to_jsonable(value), indent=1, sort_keys=False) + "\n").encode()


@functools.cache
def _validator() -> Any:
    import jsonschema

    from mjinspect.schema import shipped_schema

    return jsonschema.Draft202012Validator(shipped_schema("describe"))


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise UserError(
            f"cannot read {path}: {exc}; rebuild it with `mjinspect site build`"
        ) from None


def write_task(
    out: Path, family: str, slug: str, meta: TaskMeta, report: EnvReport | None
) -> list[str]:
    """Write a task's report (if any) and meta; the paths written, relative to ``out``."""
    root = family_dir(out, family)
    written = []
    if report is not None:
        data = to_jsonable(report)
        _validator().validate(data)
        text = json.dumps(data, separators=(",", ":"))  # compact: ~200 reports are committed
        write_file(root / f"{slug}.json", (text + "\n").encode())
        _validated(out).add(root / f"{slug}.json")
        written.append(f"{REPORTS}/{family}/{slug}.json")
    write_file(root / f"{slug}.site.json", _dump(meta))
    written.append(f"{REPORTS}/{family}/{slug}.site.json")
    return written


def write_meta(out: Path, family: str, slug: str, meta: TaskMeta) -> None:
    """Write a task's meta alone (its pictures changed, its report did not)."""
    write_file(family_dir(out, family) / f"{slug}.site.json", _dump(meta))


def store_has_report(out: Path, family: str, slug: str) -> bool:
    """Whether a report file is stored for the task."""
    return (family_dir(out, family) / f"{slug}.json").is_file()


def read_meta(out: Path, family: str, slug: str) -> TaskMeta | None:
    """A task's stored meta, or None when there is none."""
    path = family_dir(out, family) / f"{slug}.site.json"
    if not path.is_file():
        return None
    try:
        return from_jsonable(TaskMeta, _read_json(path))
    except TypeError as exc:
        raise UserError(f"{path} is not a task's meta ({exc}); delete it and rebuild") from None


def read_report(out: Path, family: str, slug: str) -> EnvReport | None:
    """A task's stored report, checked against the describe schema; None when there is none."""
    import jsonschema

    path = family_dir(out, family) / f"{slug}.json"
    if not path.is_file():
        return None
    data = _read_json(path)
    try:
        if not _validated(out).seen(path):
            _validator().validate(data)
            _validated(out).add(path)
        return from_jsonable(EnvReport, data)
    except (jsonschema.ValidationError, TypeError) as exc:
        message = exc.message if isinstance(exc, jsonschema.ValidationError) else str(exc)
        raise UserError(
            f"{path} is not a describe report ({message}); rebuild it with `mjinspect site build`"
        ) from None


class _Validated:
    """Hashes of report files already checked against this describe schema (``.cache/``), so
    a rebuild does not validate 200 unchanged reports again (half a second each)."""

    def __init__(self, out: Path) -> None:
        from mjinspect.digest import digest
        from mjinspect.schema import shipped_schema

        self.path = out / ".cache" / "validated.json"
        self.schema = digest(shipped_schema("describe"))
        try:
            data = json.loads(self.path.read_text())
            self.hashes = set(data["hashes"]) if data.get("schema") == self.schema else set()
        except (OSError, ValueError, KeyError, TypeError):
            self.hashes = set()

    @staticmethod
    def _hash(path: Path) -> str:
        import hashlib

        return hashlib.sha256(path.read_bytes()).hexdigest()

    def seen(self, path: Path) -> bool:
        return self._hash(path) in self.hashes

    def add(self, path: Path) -> None:
        self.hashes.add(self._hash(path))
        data = {"schema": self.schema, "hashes": sorted(self.hashes)}
        with contextlib.suppress(OSError):  # a read-only project is validated every time
            write_file(self.path, (json.dumps(data) + "\n").encode())


_VALIDATED: dict[Path, _Validated] = {}


def _validated(out: Path) -> _Validated:
    key = out.resolve()
    if key not in _VALIDATED:
        _VALIDATED[key] = _Validated(out)
    return _VALIDATED[key]


def write_family(out: Path, stored: StoredFamily) -> str:
    """Write a family's plan; its path relative to ``out``."""
    write_file(family_dir(out, stored.atlas.name) / FAMILY_FILE, _dump(stored))
    return f"{REPORTS}/{stored.atlas.name}/{FAMILY_FILE}"


def read_family(out: Path, family: str) -> StoredFamily | None:
    """A family's committed plan, or None when it has none."""
    path = family_dir(out, family) / FAMILY_FILE
    if not path.is_file():
        return None
    try:
        return from_jsonable(StoredFamily, _read_json(path))
    except (TypeError, ValueError) as exc:
        raise UserError(f"{path} is not a family plan ({exc}); delete it and rebuild") from None


def stored_files(out: Path) -> set[str]:
    """Every file under ``<out>/reports``, relative to ``out``."""
    root = out / REPORTS
    if not root.is_dir():
        return set()
    return {p.relative_to(out).as_posix() for p in root.rglob("*.json") if p.is_file()}
