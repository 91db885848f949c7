"""Sweeps on a real Ray cluster: a local head with two worker slots, one worker killed mid-run.

The records must land in the same layout as a local sweep, each written once, bit-identical to a
local run apart from timings, and a rerun must skip them all.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("ray", reason="Ray is the optional extra mjinspect[ray]")

SWEEP = [
    "--algo",
    "qlearning",
    "--env",
    "InvertedPendulum-v5",
    "--seeds",
    "0,1,2,3",
    "--steps",
    "40000",
    "--lockstep",
    "1",
]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _ray_cli() -> list[str]:
    exe = Path(sys.executable).with_name("ray")
    return [str(exe)] if exe.exists() else [shutil.which("ray") or "ray"]


@pytest.fixture
def cluster(tmp_path_factory):
    port = _free_port()
    temp = Path("/tmp") / f"mjr{os.getpid()}"  # Ray's socket paths must stay short
    # Ray >= 2.61 requires token authentication on every cluster: the head, its workers and the
    # driver share one token through the environment (older Rays ignore these variables).
    env = {
        **os.environ,
        "RAY_USAGE_STATS_ENABLED": "0",
        "RAY_AUTH_MODE": "token",
        "RAY_AUTH_TOKEN": secrets.token_hex(32),
    }
    env.pop("RAY_ADDRESS", None)
    subprocess.run(
        [
            *_ray_cli(),
            "start",
            "--head",
            f"--port={port}",
            "--node-ip-address=127.0.0.1",
            "--num-cpus=2",
            "--include-dashboard=false",
            "--disable-usage-stats",
            f"--temp-dir={temp}",
        ],
        check=True,
        capture_output=True,
        env=env,
        timeout=120,
    )
    try:
        yield f"127.0.0.1:{port}", env
    finally:
        subprocess.run([*_ray_cli(), "stop", "--force"], capture_output=True, env=env, timeout=120)
        shutil.rmtree(temp, ignore_errors=True)


def _workers() -> list[int]:
    out = subprocess.run(["ps", "-eo", "pid,args"], capture_output=True, text=True).stdout
    return [int(line.split()[0]) for line in out.splitlines()[1:] if "ray::_train_remote" in line]


def _strip(record: dict) -> dict:
    return {k: v for k, v in record.items() if k not in ("timing", "command")}


def test_sweep_on_a_ray_cluster_survives_a_killed_worker(cluster, tmp_path):
    address, env = cluster
    results = tmp_path / "ray-results"
    cmd = [
        sys.executable,
        "-m",
        "mjinspect",
        "bench",
        *SWEEP,
        "--results",
        str(results),
        "--backend",
        "ray",
        "--address",
        address,
    ]
    driver = subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    killed = None
    deadline = time.monotonic() + 120
    while killed is None and time.monotonic() < deadline and driver.poll() is None:
        workers = _workers()
        if workers:
            time.sleep(0.5)  # let it get into the run
            os.kill(workers[0], signal.SIGKILL)
            killed = workers[0]
        time.sleep(0.1)
    out, err = driver.communicate(timeout=600)
    assert driver.returncode == 0, err[-3000:]
    assert killed is not None, "no Ray worker was seen running a run"

    records = sorted(results.rglob("*.json"))
    assert len(records) == 4, [p.name for p in records]
    assert not [p for p in results.rglob("*") if p.name.endswith(".tmp")]

    # the same sweep run locally gives the same records apart from timings
    local = tmp_path / "local-results"
    subprocess.run(
        [sys.executable, "-m", "mjinspect", "bench", *SWEEP, "--results", str(local)],
        check=True,
        capture_output=True,
        env=env,
        timeout=600,
    )
    for path in records:
        twin = local / path.relative_to(results)
        assert _strip(json.loads(path.read_text())) == _strip(json.loads(twin.read_text()))

    # resuming on the cluster trains nothing and rewrites nothing
    stamps = {p: p.stat().st_mtime_ns for p in records}
    again = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-2000:]
    assert "4 of 4 runs already recorded" in again.stdout
    assert {p: p.stat().st_mtime_ns for p in records} == stamps


def test_ray_backend_errors_are_one_line(tmp_path):
    from typer.testing import CliRunner

    from mjinspect.cli import app

    result = CliRunner().invoke(
        app, ["bench", *SWEEP, "--results", str(tmp_path), "--address", "127.0.0.1:1"]
    )
    assert result.exit_code == 2 and "--address goes with --backend ray" in result.stderr
    result = CliRunner().invoke(
        app, ["bench", *SWEEP, "--results", str(tmp_path), "--backend", "spark"]
    )
    assert result.exit_code == 2 and "choose local or ray" in result.stderr
