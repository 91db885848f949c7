"""mjinspect's one cache directory, and the code its cached reports depend on.

Everything mjinspect caches on disk — described reports and layouts (`mjinspect.api`), `list`'s
rows (`mjinspect.catalog`), the ids a package registers (`mjinspect.introspect.targets`) — lives
under one directory: ``$MJINSPECT_CACHE_DIR`` when it is set, else ``$XDG_CACHE_HOME/mjinspect``,
by default ``~/.cache/mjinspect``. Deleting it costs only time.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

__all__ = ["cache_root", "cache_dir", "code_digest"]


def cache_root() -> Path:
    """The cache directory: ``$MJINSPECT_CACHE_DIR``, else ``$XDG_CACHE_HOME/mjinspect``, by
    default ``~/.cache/mjinspect``."""
    own = os.environ.get("MJINSPECT_CACHE_DIR")
    if own:
        return Path(own)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "mjinspect"


def cache_dir(name: str) -> Path:
    """The cache's subdirectory ``name`` (``reports``, ``layouts``, ``catalog`` …)."""
    return cache_root() / name


@functools.cache
def code_digest() -> str:
    """Hash of the source of the code that decides what a report contains: every module of
    `mjinspect.introspect` and every mjinspect module it imports (found in the source, imports
    inside functions too: `mjinspect.digest.source_closure`)."""
    from mjinspect.digest import source_digest

    return source_digest(["mjinspect.introspect"])
