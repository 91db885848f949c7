"""Atomic writes: a writer killed midway never leaves a half-written target behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from mjinspect.atomic import atomic_write_text
from mjinspect.errors import UserError

WRITER = """
import sys
from mjinspect.atomic import atomic_write_bytes
path = sys.argv[1]
i = 0
while True:  # rewrite the target forever with 8 MB versions, each one byte value throughout
    atomic_write_bytes(path, bytes([65 + i % 26]) * (8 << 20))
    i += 1
    print(i, flush=True)
"""


def test_killed_writer_leaves_old_or_new_file_never_a_torn_one(tmp_path):
    target = tmp_path / "record.json"
    for delay in (0.05, 0.2, 0.35, 0.5, 0.8):
        proc = subprocess.Popen(
            [sys.executable, "-c", WRITER, str(target)], stdout=subprocess.PIPE, text=True
        )
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        if target.exists():
            data = target.read_bytes()
            assert len(data) == 8 << 20, f"torn file of {len(data)} bytes"
            assert data == data[:1] * len(data), "mixed versions in one file"
    names = {p.name for p in tmp_path.iterdir()}
    assert names <= {"record.json"} | {
        n for n in names if n.startswith(".record.json.") and n.endswith(".tmp")
    }


def test_unwritable_directory_is_a_user_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(UserError, match="cannot write"):
        atomic_write_text(blocker / "sub" / "out.md", "text")


def test_replaces_whole_file(tmp_path):
    target = tmp_path / "a.txt"
    atomic_write_text(target, "a much longer first version")
    atomic_write_text(target, "short")
    assert target.read_text() == "short"
    assert os.listdir(tmp_path) == ["a.txt"]
