"""Env code that raises: the one line naming what could not be computed.

Replays, probes and source reading call the env's own code; an exception there is caught and named
in ``not_computed``, and the rest of the report is kept.
"""

from __future__ import annotations

__all__ = ["failure"]


def failure(what: str, exc: BaseException) -> str:
    """``<what>: the env raised <Type>: <message>``, the message in one line of at most 200."""
    message = " ".join(str(exc).split())
    if len(message) > 200:
        message = message[:197] + "..."
    return f"{what}: the env raised {type(exc).__name__}" + (f": {message}" if message else "")
