"""The one exception type for user mistakes.

A ``UserError`` carries a single line that names the problem and what to do. The CLI prints it to
stderr and exits with code 2; it never shows a traceback.
"""

from __future__ import annotations


class UserError(ValueError):
    """A mistake in what the user asked for (bad id, kwarg, file, path …)."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(str(message).split()))


class LayoutError(ValueError):
    """A derived observation layout that does not rebuild the env's own observation."""

    def __init__(self, message: str) -> None:
        super().__init__(" ".join(str(message).split()))
