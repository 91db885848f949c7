"""Every command that takes an env id imports the installed package that registers it, and says
so in one line on stderr; every cache lives under ``$MJINSPECT_CACHE_DIR``."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys

import pytest

from mjinspect.cache import cache_dir, cache_root

ROBOTICS = importlib.util.find_spec("gymnasium_robotics") is not None
MESSAGE = "mjinspect: imported gymnasium_robotics, which registers AdroitHandHammer-v1"


def _cli(*args: str, cache: str) -> subprocess.CompletedProcess[str]:
    # a fresh interpreter: nothing has imported gymnasium_robotics yet
    env = {**os.environ, "MJINSPECT_CACHE_DIR": cache, "MUJOCO_GL": "egl"}
    return subprocess.run(
        [sys.executable, "-m", "mjinspect", *args], capture_output=True, text=True, env=env,
        check=False, timeout=300,
    )  # fmt: skip


@pytest.mark.skipif(not ROBOTICS, reason="gymnasium-robotics is not installed")
@pytest.mark.parametrize(
    "args",
    [
        ("describe", "AdroitHandHammer-v1", "--model-only", "--format", "json"),
        ("obs", "AdroitHandHammer-v1", "0", "--steps", "5"),
        ("diff", "AdroitHandHammer-v1", "AdroitHandHammer-v1", "--format", "json"),
    ],
)
def test_a_command_imports_the_package_that_registers_the_id_and_says_so(args, tmp_path):
    result = _cli(*args, cache=str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert result.stderr.splitlines() == [MESSAGE]
    assert result.stdout.strip()


def test_a_registered_id_imports_nothing_and_says_nothing(tmp_path):
    result = _cli("describe", "Hopper-v5", "--model-only", "--format", "json", cache=str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""


def test_describe_keeps_its_report_in_the_cache_and_no_cache_keeps_nothing(tmp_path):
    kept, none = tmp_path / "kept", tmp_path / "none"
    first = _cli("describe", "InvertedPendulum-v5", "--steps", "50", "--format", "json",
                 cache=str(kept))  # fmt: skip
    assert first.returncode == 0, first.stderr
    (entry,) = (kept / "reports").glob("*.json")
    # the second describe reads that entry: a report planted there is what it prints
    data = json.loads(entry.read_text())
    data["target"]["entry_point"] = "planted"
    entry.write_text(json.dumps(data))
    again = _cli("describe", "InvertedPendulum-v5", "--steps", "50", "--format", "json",
                 cache=str(kept))  # fmt: skip
    assert json.loads(again.stdout)["target"]["entry_point"] == "planted"
    fresh = _cli("describe", "InvertedPendulum-v5", "--steps", "50", "--format", "json",
                 "--no-cache", cache=str(none))  # fmt: skip
    assert fresh.returncode == 0, fresh.stderr
    assert json.loads(fresh.stdout)["target"]["entry_point"] != "planted"
    assert not none.exists() or not any(none.rglob("*.json"))


def test_the_cache_directory_is_mjinspect_cache_dir_else_xdg(monkeypatch, tmp_path):
    monkeypatch.setenv("MJINSPECT_CACHE_DIR", str(tmp_path / "own"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_root() == tmp_path / "own"
    assert cache_dir("catalog") == tmp_path / "own" / "catalog"
    monkeypatch.delenv("MJINSPECT_CACHE_DIR")
    assert cache_dir("catalog") == tmp_path / "xdg" / "mjinspect" / "catalog"


def test_list_keeps_its_rows_under_mjinspect_cache_dir(tmp_path):
    result = _cli("list", "Hopper-v5", "--format", "json", "--no-auto-import", cache=str(tmp_path))
    assert result.returncode == 0, result.stderr
    assert list((tmp_path / "catalog").glob("*.json"))
