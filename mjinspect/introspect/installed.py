"""What is installed: distributions' versions, what each requires, and mjinspect's cache
directories for results that depend on them (`mjinspect.catalog`'s rows, the ids a package
registers).

Looked up one distribution at a time (``importlib.metadata.version``): reading every installed
distribution's metadata, or asking each which modules it holds
(``importlib.metadata.packages_distributions``), takes seconds with a few hundred installed.
"""

from __future__ import annotations

import functools
import importlib.metadata
import re


def canonical_name(name: str) -> str:
    """A distribution name as pip compares them: ``Gymnasium_Robotics`` → ``gymnasium-robotics``."""
    return re.sub(r"[-_.]+", "-", name).lower()


@functools.cache
def installed_version(name: str) -> str | None:
    """The installed version of distribution ``name``, or None when it is not installed."""
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return None


# Requirements of a package's own test and documentation extras change no env it registers.
_DEVELOPMENT_EXTRA = re.compile(r"""extra\s*==\s*['"](tests?|testing|dev|docs?|lint|typing)['"]""")


@functools.cache
def _requirements(name: str, *, extras: bool) -> tuple[str, ...]:
    """The distributions ``name`` requires; with ``extras``, those of its extras too (except
    its test and documentation extras)."""
    try:
        reqs = importlib.metadata.requires(name) or []
    except importlib.metadata.PackageNotFoundError:
        return ()
    kept = (
        r
        for r in reqs
        if ("extra" not in r.partition(";")[2] or extras) and not _DEVELOPMENT_EXTRA.search(r)
    )
    found = (re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)", r) for r in kept)
    return tuple(canonical_name(m.group(1)) for m in found if m)


def requirement_closure(name: str) -> dict[str, str]:
    """``name`` and every installed distribution it requires, transitively, with their versions:
    its extras' requirements too (shimmy's dm-control, gymnasium's mujoco), theirs without their
    extras (as pip installs them)."""
    out: dict[str, str] = {}
    todo = [(canonical_name(name), True)]
    while todo:
        dist, extras = todo.pop()
        if dist in out or (version := installed_version(dist)) is None:
            continue
        out[dist] = version
        todo.extend((r, False) for r in _requirements(dist, extras=extras))
    return dict(sorted(out.items()))
