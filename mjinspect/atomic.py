"""Atomic file writes: a reader sees the old file or the new one, never half of one.

The text goes to a temporary file in the target's directory, is flushed and fsynced, then
``os.replace``d over the target; a process killed midway leaves at most a stray ``.tmp`` file
(named after the target), never a truncated target.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from mjinspect.errors import UserError


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically, creating parent directories.

    Raises:
        UserError: the directory cannot be created or written.
    """
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:
        raise UserError(
            f"cannot write '{target}': {exc.strerror or exc}; choose a writable path"
        ) from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise UserError(
            f"cannot write '{target}': {exc.strerror or exc}; choose a writable path"
        ) from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return target


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """``atomic_write_bytes`` for UTF-8 text."""
    return atomic_write_bytes(path, text.encode("utf-8"))
