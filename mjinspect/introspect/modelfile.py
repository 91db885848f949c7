"""Model files: an MJCF or URDF file compiled into an ``MjModel``, with MuJoCo's compiler warnings.

`load_model_file` compiles a file first in a forked child bounded in time (`trial_compile`,
`COMPILE_TIMEOUT`: MuJoCo's compiler cannot be interrupted, and a crash in it would take the
interpreter with it), then here; `mujoco_warnings` collects the compiler's warnings. Every failure
raises ``UserError`` with one line.
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import time
import typing
from pathlib import Path

import mujoco

from mjinspect.errors import UserError

__all__ = [
    "MODEL_SUFFIXES",
    "COMPILE_TIMEOUT",
    "mujoco_warnings",
    "trial_compile",
    "load_model_file",
]

MODEL_SUFFIXES = (".xml", ".mjcf", ".urdf")

COMPILE_TIMEOUT = 30.0  # s; a few nested <replicate> can make MuJoCo compile for minutes


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


@contextlib.contextmanager
def mujoco_warnings() -> typing.Iterator[list[str]]:
    """Collect MuJoCo's C-level warnings (printed to stderr otherwise) into a list."""
    caught: list[str] = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: caught.append(" ".join(str(msg).split())))
    try:
        yield caught
    finally:
        mujoco.set_mju_user_warning(previous)


def _kill(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.kill(pid, signal.SIGKILL)
    with contextlib.suppress(ChildProcessError):
        os.waitpid(pid, 0)


def trial_compile(path: str, *, timeout: float = COMPILE_TIMEOUT) -> str | None:
    """Compile ``path`` once in a forked child, bounded in time and isolated from crashes.

    MuJoCo's compiler runs in C and cannot be interrupted: a document with nested ``<replicate>``
    can compile for minutes, and a crash in C would take the interpreter with it. The child pays
    for both; the parent then compiles knowing it finishes.

    Returns:
        None when the child compiled the file (or ``fork`` is unavailable), else one error line.
    """
    if not hasattr(os, "fork"):
        return None
    read_fd, write_fd = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: compile, report, and leave without running any cleanup
        code = 0
        try:
            os.close(read_fd)
            try:
                with mujoco_warnings():
                    mujoco.MjModel.from_xml_path(path)
            except Exception as exc:  # noqa: BLE001 - reported to the parent as text
                code = 1
                os.write(write_fd, _one_line(exc).encode("utf-8", "replace")[:60_000])
        finally:
            os._exit(code)
    os.close(write_fd)
    chunks: list[bytes] = []
    deadline = time.monotonic() + timeout
    try:
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                _kill(pid)
                return (
                    f"compiling took longer than {timeout:g} s (stopped); the model is very "
                    "large or its <replicate> counts multiply up"
                )
            ready, _, _ = select.select([read_fd], [], [], remaining)
            if ready:
                data = os.read(read_fd, 65536)
                if not data:
                    break
                chunks.append(data)
    finally:
        os.close(read_fd)
    _, status = os.waitpid(pid, 0)
    if os.WIFSIGNALED(status):
        return f"MuJoCo crashed while compiling it (signal {os.WTERMSIG(status)})"
    if os.WEXITSTATUS(status) != 0:
        return b"".join(chunks).decode("utf-8", "replace") or "MuJoCo could not compile it"
    return None


def load_model_file(
    path: str | os.PathLike[str], *, timeout: float = COMPILE_TIMEOUT
) -> tuple[mujoco.MjModel, tuple[str, ...]]:
    """Compile an MJCF or URDF file, resolving includes and assets relative to it.

    Args:
        path: the file.
        timeout: seconds the compile may take (see ``trial_compile``).

    Returns:
        The model and MuJoCo's compiler warnings.

    Raises:
        UserError: a missing file, a directory, or a file MuJoCo does not compile (its message).
    """
    p = Path(path)
    if not p.exists():
        raise UserError(f"no such file: '{p}'; give an MJCF/URDF path or a registered env id")
    if p.is_dir():
        raise UserError(f"'{p}' is a directory; give an MJCF/URDF file")
    problem = trial_compile(str(p), timeout=timeout)
    if problem is not None:
        raise UserError(f"cannot compile '{p}': {_one_line(problem)}")
    try:
        with mujoco_warnings() as caught:
            model = mujoco.MjModel.from_xml_path(str(p))
        return model, tuple(dict.fromkeys(caught))
    except Exception as exc:  # noqa: BLE001 - MuJoCo raises ValueError; keep its message
        raise UserError(f"cannot compile '{p}': {_one_line(exc)}") from None
