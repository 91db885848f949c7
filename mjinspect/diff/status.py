"""`Status`: the one vocabulary of every comparison of two reports (`mjinspect.diff`)."""

from __future__ import annotations

from enum import StrEnum


class Status(StrEnum):
    """How an item of ``a`` relates to its match in ``b``."""

    SAME = "same"  # read (or weighted, or set) the same way
    CHANGED = "changed"  # the same source read another way, another weight or value
    MOVED = "moved"  # read the same way, at another index (observation entries only)
    RENAMED = "renamed"  # reward terms: other info keys weighted by the same kwarg
    REMOVED = "removed"  # only in ``a``
    ADDED = "added"  # only in ``b``
