"""Training a plan: determinism alone or batched, resume after a kill, locks, checkpoints, jobs."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import time

import pytest
from benchtools import TINY, TWO_RUNS, V5, Skips, sweep, without_timing
from typer.testing import CliRunner

from mjinspect import bench
from mjinspect.agents import registry
from mjinspect.cli import app

runner = CliRunner()


def test_same_seed_same_record_alone_or_batched(tmp_path):
    kw = dict(
        algo="sarsa", env_id="Hopper-v5", seeds=(0, 1), steps=600,
        overrides={"stats_steps": 300, "eval_episodes": 1}, grid={"alpha": [0.1, 0.5]},
    )  # fmt: skip
    together = bench.run_sweep(bench.plan_sweep(results_dir=tmp_path / "a", **kw), command="test")
    alone = bench.run_sweep(
        bench.plan_sweep(results_dir=tmp_path / "b", **kw), command="test", lockstep=1
    )
    assert [r.timing.lockstep_runs for r in together] == [4] * 4
    assert [r.timing.lockstep_runs for r in alone] == [1] * 4
    assert [without_timing(r) for r in together] == [without_timing(r) for r in alone]
    assert len({r.key for r in together}) == 4
    assert together[0].episodes != together[1].episodes  # seeds differ


def test_existing_records_are_skipped(tmp_path):
    kw = dict(algo="qlearning", env_id="Swimmer-v5", steps=300,
              overrides={"stats_steps": 200, "eval_episodes": 0})  # fmt: skip
    first = sweep(tmp_path, seeds=(0,), **kw)
    path = next(tmp_path.rglob("*.json"))
    stamp = path.stat().st_mtime_ns
    plan = bench.plan_sweep(results_dir=tmp_path, seeds=(0, 1), **kw)
    assert [r.seed for r in plan.done] == [0] and [r.seed for r in plan.todo] == [1]
    records = bench.run_sweep(plan, command="test")
    assert path.stat().st_mtime_ns == stamp
    assert records[0] == first[0] and len(records) == 2


def test_resume_after_a_killed_sweep(tmp_path):
    results = tmp_path / "results"
    args = [
        "bench", "--algo", "qlearning", "--env", "HalfCheetah-v5", "--seeds", "0-3",
        "--steps", "8000", "--set", "stats_steps=500", "--set", "eval_episodes=0",
        "--lockstep", "1", "--results", str(results),
    ]  # fmt: skip
    proc = subprocess.Popen(
        [sys.executable, "-m", "mjinspect", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    try:
        while not list(results.rglob("*.json")) and time.monotonic() < deadline:
            assert proc.poll() is None, "the sweep ended before it could be killed"
            time.sleep(0.01)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    finished = {p: p.read_bytes() for p in results.rglob("*.json")}
    assert 1 <= len(finished) < 4
    for data in finished.values():  # whole records only
        assert json.loads(data)["schema"] == bench.RECORD_SCHEMA
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert f"{len(finished)} of 4 runs already recorded" in result.output
    records = bench.load_records(results)
    assert sorted(r.seed for r in records) == [0, 1, 2, 3]
    for path, data in finished.items():
        assert path.read_bytes() == data  # untouched by the resumed sweep


def test_a_run_another_process_is_training_is_skipped_not_trained_twice(tmp_path):
    import fcntl

    plan = bench.plan_sweep(results_dir=tmp_path, **TWO_RUNS)
    busy = plan.runs[1]
    lock = bench.lock_path(tmp_path, busy)
    lock.parent.mkdir(parents=True)
    with lock.open("w") as held:  # what a second sweep over this directory holds while it trains
        held.write("pid 4242 on elsewhere\n")
        held.flush()
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        sink = Skips()
        (rec,) = bench.run_sweep(plan, command="t", lockstep=1, progress=sink)
        assert rec.seed == 0 and not busy.path(tmp_path).exists()
        assert sink.skipped == {1: "another process is training it (pid 4242 on elsewhere)"}
        assert not bench.lock_path(tmp_path, plan.runs[0]).exists()  # gone with its record
    # the lock dies with its holder: a rerun trains what it left
    sink = Skips()
    again = bench.run_sweep(bench.plan_sweep(results_dir=tmp_path, **TWO_RUNS), progress=sink)
    assert [r.seed for r in again] == [0, 1] and sink.skipped == {}
    assert not list((tmp_path / bench.PARTIAL_DIR).iterdir())


def test_a_run_recorded_after_the_sweep_was_planned_is_not_trained_again(tmp_path):
    stale = bench.plan_sweep(results_dir=tmp_path, **TWO_RUNS)  # planned before the other ran
    sweep(tmp_path, **{**TWO_RUNS, "seeds": (1,)})
    theirs = stale.runs[1].path(tmp_path)
    before = theirs.read_bytes()
    sink = Skips()
    records = bench.run_sweep(stale, command="t", lockstep=1, progress=sink)
    assert [r.seed for r in records] == [0, 1]
    assert sink.skipped == {1: "recorded by another process since this sweep started"}
    assert theirs.read_bytes() == before  # not written twice
    assert list((tmp_path / bench.PARTIAL_DIR).glob("*.lock")) == []  # claiming left no litter


def test_two_sweeps_over_one_directory_train_each_run_once(tmp_path):
    # two real processes started together on the same sweep: however they interleave, every run
    # is trained by exactly one of them (trained = planned - already recorded - skipped)
    args = [sys.executable, "-m", "mjinspect", "bench", "--algo", "qlearning", "--env",
            "InvertedPendulum-v5", "--seeds", "0-3", "--episodes", "3", "--set", "stats_steps=300",
            "--set", "eval_episodes=1", "--lockstep", "1", "--results", str(tmp_path)]  # fmt: skip
    procs = [
        subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        for _ in range(2)
    ]
    outputs = [proc.communicate(timeout=300)[0] for proc in procs]
    assert [proc.returncode for proc in procs] == [0, 0], outputs
    trained = 0
    for out in outputs:
        done = re.search(r"(\d+) of 4 runs already recorded", out)
        skipped = re.search(r"(\d+) runs? skipped", out)
        trained += 4 - int(done.group(1) if done else 0) - int(skipped.group(1) if skipped else 0)
    assert trained == 4, outputs
    assert sorted(r.seed for r in bench.load_records(tmp_path)) == [0, 1, 2, 3]


def test_a_killed_ddpg_run_resumes_from_its_checkpoint(tmp_path):
    results = tmp_path / "results"
    args = [
        "bench", "--algo", "ddpg", "--env", "Hopper-v5", "--seeds", "0", "--steps", "4000",
        "--set", "hidden=16,16", "--set", "learning_starts=100", "--set", "batch_size=16",
        "--set", "eval_interval=500", "--set", "eval_episodes=1", "--checkpoint-every", "500",
    ]  # fmt: skip
    proc = subprocess.Popen(
        [sys.executable, "-m", "mjinspect", *args, "--results", str(results)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    partial = results / bench.PARTIAL_DIR
    deadline = time.monotonic() + 120
    try:
        while not list(partial.glob("*.ckpt")) and time.monotonic() < deadline:
            assert proc.poll() is None, "the run ended before it could be killed"
            time.sleep(0.01)
        time.sleep(0.3)  # maybe past another checkpoint, or in the middle of writing one
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert not list(bench.load_records(results)), "the run finished before it was killed"
    (interrupted,) = bench.interrupted_runs(results)
    assert interrupted.size_bytes > 0 and interrupted.env_steps >= 500
    result = runner.invoke(app, [*args, "--results", str(results)])
    assert result.exit_code == 0, result.output
    (resumed,) = bench.load_records(results)
    assert resumed.timing.resumed_at_steps, "it started over instead of resuming"
    assert not list(partial.glob("*")), "the checkpoint outlived its record"
    fresh = runner.invoke(app, [*args, "--results", str(tmp_path / "fresh")])
    assert fresh.exit_code == 0, fresh.output
    (whole,) = bench.load_records(tmp_path / "fresh")
    assert whole.timing.resumed_at_steps == ()
    assert without_timing(resumed) == without_timing(whole)


def test_parallel_jobs_give_the_same_records(tmp_path):
    kw = dict(algo="qlearning", env_id="Hopper-v5", seeds=(0, 1), steps=400,
              overrides={"stats_steps": 200, "eval_episodes": 1})  # fmt: skip
    one = bench.run_sweep(bench.plan_sweep(results_dir=tmp_path / "1", **kw), command="t")
    two = bench.run_sweep(bench.plan_sweep(results_dir=tmp_path / "2", **kw), command="t", jobs=2)
    assert [without_timing(r) for r in one] == [without_timing(r) for r in two]
    assert [r.timing.lockstep_runs for r in two] == [1, 1]


def test_execution_settings_are_checked_by_name():
    with pytest.raises(bench.errors.TooSmall, match="jobs must be at least 1, got 0"):
        bench.check_execution(jobs=0, lockstep=None)
    with pytest.raises(bench.errors.TooSmall, match="lockstep must be at least 1"):
        bench.check_execution(jobs=1, lockstep=0)
    with pytest.raises(bench.errors.UnknownBackend, match="choose local or ray"):
        bench.check_execution(jobs=1, lockstep=None, backend="spark")
    with pytest.raises(bench.errors.AddressWithoutRay):
        bench.check_execution(jobs=1, lockstep=None, address="127.0.0.1:1")


def test_a_lock_nobody_holds_is_no_run_training_now(tmp_path):
    import fcntl

    (tmp_path / bench.PARTIAL_DIR).mkdir()
    (tmp_path / bench.PARTIAL_DIR / "fedcba9876543210.lock").write_text("pid 1 on gone\n")
    assert bench.training_now(tmp_path) == {}
    held_path = tmp_path / bench.PARTIAL_DIR / "0123456789abcdef.lock"
    with held_path.open("w") as held:
        held.write("pid 4242 on elsewhere\n")
        held.flush()
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert bench.training_now(tmp_path) == {"0123456789abcdef": "pid 4242 on elsewhere"}


@pytest.mark.parametrize("env_id", V5)
@pytest.mark.parametrize("algo", registry.names())
def test_every_algorithm_runs_on_every_v5_task(tmp_path, algo, env_id):
    (rec,) = sweep(tmp_path, algo=algo, env_id=env_id, steps=200, overrides=TINY[algo])
    assert rec.env_steps == 200
    assert rec.evaluations and rec.evaluations[-1].env_steps == 200
    if algo != "ddpg":
        assert rec.notes["table_bytes"] <= rec.config["max_table_bytes"]
