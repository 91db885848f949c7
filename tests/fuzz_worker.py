"""Fuzz worker: runs ``mjinspect describe`` in-process on many inputs, one JSON line per input.

Run by ``tests/test_fuzz.py`` in a subprocess, so that a crash of the interpreter (a segfault in C)
shows up as the worker's death, with the last ``start`` line naming the input that caused it.

stdin: one JSON object per line, ``{"args": [...]}``; stdout: ``{"start": i}`` before each input and
``{"i", "exit", "stderr", "seconds"}`` after it.
"""

from __future__ import annotations

import json
import sys
import time
import warnings

from typer.testing import CliRunner

from mjinspect.cli import app


def main() -> None:
    warnings.filterwarnings("ignore")
    runner = CliRunner()
    for i, line in enumerate(sys.stdin):
        args = json.loads(line)["args"]
        print(json.dumps({"start": i}), flush=True)
        t0 = time.perf_counter()
        result = runner.invoke(app, args)
        exc = result.exception
        crashed = exc is not None and not isinstance(exc, SystemExit)
        print(
            json.dumps(
                {
                    "i": i,
                    "exit": result.exit_code,
                    "stderr": result.stderr,
                    "exception": repr(exc) if crashed else None,
                    "seconds": time.perf_counter() - t0,
                }
            ),
            flush=True,
        )


if __name__ == "__main__":
    main()
