"""What the site has pages for: tasks (a target and its page name), version
pairs (a task's older version against its newest, v4 vs v5).

Plain data; `mjinspect.site.plan` fills it in.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, NamedTuple

from mjinspect.digest import sha256_hex

_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]+")


def safe_name(text: str) -> str:
    """``text`` with every run of characters outside ``[A-Za-z0-9_.-]`` replaced by ``_``."""
    return _UNSAFE.sub("_", text)


@dataclass(frozen=True)
class Task:
    """One page of the site: a target and where its page lives."""

    target: str  # env id or model file path, as given
    slug: str  # file-name stem of its page and asset folder
    title: str  # navigation title (safe characters only)
    kind: Literal["env", "file"]
    family: str = "other"  # families.toml name (``gymnasium``, ``fetch`` …); ``files``, ``other``
    task_kwargs: tuple[tuple[str, Any], ...] = ()  # one task of an id with tasks (Meta-World)

    @property
    def kwargs(self) -> dict[str, Any]:
        """The constructor kwargs the task is built with."""
        return dict(self.task_kwargs)

    @property
    def label(self) -> str:
        """What a link to its page reads: the target, or for one task of an id with tasks its
        task's name (Meta-World's ``env_name``: ``reach-v3``) and the id."""
        name = self.kwargs.get("env_name")
        return self.target if name is None else f"{name} ({self.target})"


@dataclass(frozen=True)
class VersionMember:
    """One version of a task on its version page."""

    env_id: str
    slug: str | None  # its task page, if the site has one
    error: str | None  # why it cannot be built here


@dataclass(frozen=True)
class VersionPair:
    """A version page: a task (``Ant``) and its v4/v5 members (not an env family of
    ``families.toml``: `mjinspect.introspect.families.Family`)."""

    name: str
    slug: str
    members: tuple[VersionMember, ...]


class TaskVersion(NamedTuple):
    """An env id split into its task name and version: ``Ant-v5`` is ``("Ant", 5)`` (an env family
    is `mjinspect.introspect.families.Family`)."""

    name: str
    version: int


def default_targets(*, v4: bool = False) -> list[str]:
    """Every buildable v5 MuJoCo env id, in registry order (and the v4 ids with ``v4``)."""
    from mjinspect.introspect.targets import buildable_env_ids

    versions = ("-v5", "-v4") if v4 else ("-v5",)
    ids = buildable_env_ids()
    return [i for v in versions for i in ids if i.endswith(v)]


def task_for(target: str) -> Task:
    """The page name of a target: the env id itself, or ``file-<stem>-<hash>`` for a file; its
    family is the one ``families.toml`` matches its entry point to (``other`` if none)."""
    from mjinspect.introspect.targets import looks_like_path

    if looks_like_path(target):
        stem = safe_name(Path(target).stem) or "model"
        slug = f"file-{stem}-{sha256_hex(target)[:8]}"
        return Task(target, slug, f"{stem} (file)", "file", "files")
    slug = safe_name(target)
    return Task(target, slug, slug, "env", _family_name(target))


def _family_name(env_id: str) -> str:
    import gymnasium as gym

    from mjinspect.introspect import families

    try:
        family = families.family_of(gym.spec(env_id))
    except Exception:  # noqa: BLE001 - an id that does not resolve: described (and refused) later
        return "other"
    return family.name if family is not None else "other"


def task_version(env_id: str) -> TaskVersion | None:
    """``TaskVersion("Ant", 5)`` for ``Ant-v5``; None when the id has no ``-vN`` suffix."""
    name, sep, version = env_id.rpartition("-v")
    if not sep or not version.isdigit() or not name:
        return None
    return TaskVersion(name, int(version))
