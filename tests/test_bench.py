"""`mjinspect bench`: plans, records, determinism, resume, parallel jobs, refusals, reports."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import one_error_line
from typer.testing import CliRunner

from mjinspect import bench, reference
from mjinspect.agents import registry
from mjinspect.agents.common import checkpoint_summary_path
from mjinspect.cli import app

runner = CliRunner()
V5 = [
    "Ant-v5",
    "HalfCheetah-v5",
    "Hopper-v5",
    "Humanoid-v5",
    "HumanoidStandup-v5",
    "InvertedDoublePendulum-v5",
    "InvertedPendulum-v5",
    "Pusher-v5",
    "Reacher-v5",
    "Swimmer-v5",
    "Walker2d-v5",
]
TINY = {
    "qlearning": ["stats_steps=300", "eval_episodes=1"],
    "sarsa": ["stats_steps=300", "eval_episodes=1"],
    "ddpg": ["learning_starts=50", "batch_size=16", "hidden=16,16", "eval_episodes=1"],
}


def without_timing(record: dict) -> dict:
    return {k: v for k, v in record.items() if k != "timing"}


def sweep(tmp: Path, **kw) -> list[dict]:
    plan = bench.plan_sweep(results_dir=tmp, **kw)
    return bench.run_sweep(plan, command="test")


# --------------------------------------------------------------------------- records


def test_record_holds_everything_the_spec_lists(tmp_path):
    (rec,) = sweep(
        tmp_path, algo="qlearning", env_id="HalfCheetah-v5", steps=1200,
        sets=["stats_steps=500", "eval_interval=600", "eval_episodes=1"],
    )  # fmt: skip
    path = tmp_path / "HalfCheetah-v5" / "qlearning" / f"{rec['key']}.json"
    assert json.loads(path.read_text()) == rec
    assert rec["config"]["alpha"] == 0.1 and rec["config"]["algo"] == "qlearning"
    assert rec["budget"] == {"episodes": None, "steps": 1200}
    assert set(rec["versions"]) >= {"mujoco", "gymnasium", "numpy", "mjinspect"}
    (blas,) = rec["machine"]["blas"]  # the kernel the run used, on one thread
    assert blas["internal_api"] and blas["architecture"] and blas["num_threads"] == 1
    assert rec["machine"]["cpu"] and rec["machine"]["cores"] >= 1
    ep = rec["episodes"]
    assert ep["lengths"] == [1000] and ep["env_steps"] == [1000] and rec["env_steps"] == 1200
    assert set(ep["reward_terms"]) == {"reward_forward", "reward_ctrl"}
    total = ep["reward_terms"]["reward_forward"][0] + ep["reward_terms"]["reward_ctrl"][0]
    assert total == pytest.approx(ep["returns"][0])
    assert [p["env_steps"] for p in rec["evaluations"]] == [1000, 1200]
    notes = rec["notes"]
    assert notes["state_index"] == "mixed_radix" and notes["action_table"] == "joint"
    assert notes["n_cols"] == 64 and notes["action_values"][0] == [-0.5, 0.5]
    assert "fits max_table_bytes" in notes["layout_reason"]
    assert notes["visits"]["collision_rate"] == 0.0
    timing = rec["timing"]
    assert timing["wall_time_s"] > 0 and timing["env_steps_per_s"] > 0
    assert timing["peak_rss_bytes"] > 10 << 20
    reached = timing["evaluation_wall_time_s"]
    assert len(reached) == 2 and 0 < reached[0] < reached[1] <= timing["wall_time_s"]
    assert rec["command"] == "test"


def test_same_seed_same_record_alone_or_batched(tmp_path):
    kw = dict(
        algo="sarsa", env_id="Hopper-v5", seeds=(0, 1), steps=600,
        sets=["stats_steps=300", "eval_episodes=1"], grid=["alpha=0.1,0.5"],
    )  # fmt: skip
    together = bench.run_sweep(bench.plan_sweep(results_dir=tmp_path / "a", **kw), command="test")
    alone = bench.run_sweep(
        bench.plan_sweep(results_dir=tmp_path / "b", **kw), command="test", lockstep=1
    )
    assert [r["timing"]["lockstep_runs"] for r in together] == [4] * 4
    assert [r["timing"]["lockstep_runs"] for r in alone] == [1] * 4
    assert [without_timing(r) for r in together] == [without_timing(r) for r in alone]
    assert len({r["key"] for r in together}) == 4
    assert together[0]["episodes"] != together[1]["episodes"]  # seeds differ


def test_existing_records_are_skipped(tmp_path):
    kw = dict(algo="qlearning", env_id="Swimmer-v5", seeds=(0,), steps=300,
              sets=["stats_steps=200", "eval_episodes=0"])  # fmt: skip
    first = sweep(tmp_path, **kw)
    path = next(tmp_path.rglob("*.json"))
    stamp = path.stat().st_mtime_ns
    plan = bench.plan_sweep(
        results_dir=tmp_path, seeds=(0, 1), **{k: v for k, v in kw.items() if k != "seeds"}
    )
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
    records = [json.loads(p.read_text()) for p in results.rglob("*.json")]
    assert sorted(r["seed"] for r in records) == [0, 1, 2, 3]
    for path, data in finished.items():
        assert path.read_bytes() == data  # untouched by the resumed sweep


class Skips:
    """A progress sink that keeps only the skipped runs."""

    def __init__(self) -> None:
        self.skipped: dict[int, str] = {}  # seed -> reason

    def run_started(self, run, *, total, unit):
        pass

    def episode(self, run, *, episode, ret, env_steps):
        pass

    def run_finished(self, run, record):
        pass

    def run_skipped(self, run, *, reason):
        self.skipped[run.seed] = reason


TWO_RUNS = dict(algo="qlearning", env_id="InvertedPendulum-v5", seeds=(0, 1), episodes=2,
                sets=["stats_steps=300", "eval_episodes=1"])  # fmt: skip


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
        assert rec["seed"] == 0 and not busy.path(tmp_path).exists()
        assert sink.skipped == {1: "another process is training it (pid 4242 on elsewhere)"}
        assert not bench.lock_path(tmp_path, plan.runs[0]).exists()  # gone with its record
    # the lock dies with its holder: a rerun trains what it left
    sink = Skips()
    again = bench.run_sweep(bench.plan_sweep(results_dir=tmp_path, **TWO_RUNS), progress=sink)
    assert [r["seed"] for r in again] == [0, 1] and sink.skipped == {}
    assert not list((tmp_path / bench.PARTIAL_DIR).iterdir())


def test_a_run_recorded_after_the_sweep_was_planned_is_not_trained_again(tmp_path):
    stale = bench.plan_sweep(results_dir=tmp_path, **TWO_RUNS)  # planned before the other ran
    sweep(tmp_path, **{**TWO_RUNS, "seeds": (1,)})
    theirs = stale.runs[1].path(tmp_path)
    before = theirs.read_bytes()
    sink = Skips()
    records = bench.run_sweep(stale, command="t", lockstep=1, progress=sink)
    assert [r["seed"] for r in records] == [0, 1]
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
    assert sorted(r["seed"] for r in bench.load_records(tmp_path)) == [0, 1, 2, 3]


def test_the_cli_says_which_runs_another_process_holds(tmp_path):
    import fcntl

    plan = bench.plan_sweep(results_dir=tmp_path, **TWO_RUNS)
    lock = bench.lock_path(tmp_path, plan.runs[0])
    lock.parent.mkdir(parents=True)
    args = ["bench", "--algo", "qlearning", "--env", "InvertedPendulum-v5", "--seeds", "0,1",
            "--episodes", "2", "--set", "stats_steps=300", "--set", "eval_episodes=1",
            "--lockstep", "1", "--results", str(tmp_path)]  # fmt: skip
    with lock.open("w") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        result = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert result.exit_code == 0, result.output
    assert "seed 0: skipped, another process is training it" in result.output
    assert "1 run, records in" in result.output and "1 run skipped" in result.output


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
    result = runner.invoke(app, [*args, "--results", str(results)])
    assert result.exit_code == 0, result.output
    (resumed,) = bench.load_records(results)
    assert resumed["timing"]["resumed_at_steps"], "it started over instead of resuming"
    assert not list(partial.glob("*")), "the checkpoint outlived its record"
    fresh = runner.invoke(app, [*args, "--results", str(tmp_path / "fresh")])
    assert fresh.exit_code == 0, fresh.output
    (whole,) = bench.load_records(tmp_path / "fresh")
    assert whole["timing"]["resumed_at_steps"] == []
    assert without_timing(resumed) == without_timing(whole)


def test_the_machine_names_numpys_blas_not_another_loaded_one(monkeypatch):
    # scipy's OpenBLAS, loaded by an import elsewhere in the process (trimesh does, when scipy is
    # installed), is not the kernel training ran on: the record names numpy's only
    import threadpoolctl

    numpy_dir = Path(np.__file__).resolve().parent
    ours = {
        "user_api": "blas",
        "internal_api": "openblas",
        "version": "1",
        "architecture": "A",
        "num_threads": 1,
        "filepath": str(numpy_dir.with_name("numpy.libs") / "libblas.so"),
    }
    other = {**ours, "architecture": "B", "filepath": "/elsewhere/scipy.libs/libblas.so"}
    monkeypatch.setattr(threadpoolctl, "threadpool_info", lambda: [other, ours])
    assert [b["architecture"] for b in bench.machine()["blas"]] == ["A"]
    # a system BLAS that numpy links from outside its package cannot be told apart: both listed
    system = {**ours, "filepath": "/usr/lib/libopenblas.so"}
    monkeypatch.setattr(threadpoolctl, "threadpool_info", lambda: [other, system])
    assert [b["architecture"] for b in bench.machine()["blas"]] == ["B", "A"]


def test_parallel_jobs_give_the_same_records(tmp_path):
    kw = dict(algo="qlearning", env_id="Hopper-v5", seeds=(0, 1), steps=400,
              sets=["stats_steps=200", "eval_episodes=1"])  # fmt: skip
    one = bench.run_sweep(bench.plan_sweep(results_dir=tmp_path / "1", **kw), command="t")
    two = bench.run_sweep(bench.plan_sweep(results_dir=tmp_path / "2", **kw), command="t", jobs=2)
    assert [without_timing(r) for r in one] == [without_timing(r) for r in two]
    assert [r["timing"]["lockstep_runs"] for r in two] == [1, 1]


@pytest.mark.parametrize("env_id", V5)
@pytest.mark.parametrize("algo", registry.names())
def test_every_algorithm_runs_on_every_v5_task(tmp_path, algo, env_id):
    (rec,) = sweep(tmp_path, algo=algo, env_id=env_id, steps=200, sets=TINY[algo])
    assert rec["env_steps"] == 200
    assert rec["evaluations"] and rec["evaluations"][-1]["env_steps"] == 200
    if algo != "ddpg":
        assert rec["notes"]["table_bytes"] <= rec["config"]["max_table_bytes"]


def test_the_paper_experiment_is_one_command(tmp_path):
    for algo in ("qlearning", "sarsa"):
        plan = bench.plan_sweep(
            algo=algo, preset="paper", grid=["alpha=0.01,0.05,0.1,0.5,1"], results_dir=tmp_path
        )
        assert [r.config.alpha for r in plan.runs] == [0.01, 0.05, 0.1, 0.5, 1.0]
        assert {r.env_id for r in plan.runs} == {"HalfCheetah-v5"}
        assert {r.budget for r in plan.runs} == {registry.Budget(episodes=500)}
        cfg = plan.runs[0].config
        assert (cfg.algo, cfg.gamma, cfg.k_obs, cfg.k_act) == (algo, 0.99, 2, 2)
        assert (cfg.obs_bounds, cfg.obs_clip, cfg.stats_steps) == ("minmax", 25.0, 10_000)
        assert cfg.epsilon_start == 0.99
        # one lockstep group: the five α share a process
        assert len(plan.groups) == 1 and plan.groups[0].preflight.bytes_per_run == 32 << 20


# --------------------------------------------------------------------------- parsing


def test_parsing_of_seeds_sizes_and_bracketed_grids():
    assert bench.parse_seeds("0,2-4,2") == (0, 2, 3, 4)
    spec = registry.get("qlearning")
    fixed, points = bench.parse_overrides(
        spec, ["max_table_bytes=64MiB", "q_init=-1"], ["alpha=0.1,0.5", "k_obs=2,3"]
    )
    assert fixed == {"max_table_bytes": 64 << 20, "q_init": -1.0}
    assert points == [
        {"alpha": 0.1, "k_obs": 2},
        {"alpha": 0.1, "k_obs": 3},
        {"alpha": 0.5, "k_obs": 2},
        {"alpha": 0.5, "k_obs": 3},
    ]
    _, ddpg_points = bench.parse_overrides(
        registry.get("ddpg"), ["critic_hidden=none"], ["hidden=[32,16],400x300"]
    )
    assert ddpg_points == [{"hidden": (32, 16)}, {"hidden": (400, 300)}]


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--algo", "nope"], "unknown algorithm 'nope': choose one of qlearning, sarsa, ddpg"),
        ([], "choose an algorithm with --algo"),
        (["--algo", "qlearning", "--set", "alfa=0.1"], "valid names are alpha, gamma,"),
        (["--algo", "qlearning", "--set", "algo=sarsa"], "unknown --set name 'algo'"),
        (["--algo", "qlearning", "--set", "alpha=abc"], "bad --set alpha=abc: expected float"),
        (["--algo", "qlearning", "--set", "k_obs=2.5"], "expected int"),
        (["--algo", "qlearning", "--set", "obs_bounds=max"], "expected one of minmax|std"),
        (["--algo", "qlearning", "--set", "alpha=2"], "alpha must be in (0, 1]"),
        (["--algo", "qlearning", "--grid", "alpha="], "--grid alpha has no values"),
        (["--algo", "qlearning", "--set", "alpha=0.1", "--grid", "alpha=0.2"], "given twice"),
        (["--algo", "qlearning", "--episodes", "3", "--steps", "9"], "not both"),
        (["--algo", "qlearning", "--preset", "nope"], "unknown preset 'nope'"),
        (["--algo", "qlearning", "--seeds", "a"], "bad --seeds"),
        (["--algo", "qlearning", "--env", "HalfCheeta-v5"], "Did you mean HalfCheetah-v5"),
        (["--algo", "ddpg", "--set", "hidden=abc"], "expected a list of int"),
        (["--algo", "qlearning", "--jobs", "0"], "--jobs must be at least 1"),
        (
            ["--algo", "qlearning", "--set", "stats_steps=200", "--set", "max_table_bytes=1M"],
            "the Q table needs 3.0 MiB (65,536 hashed rows",
        ),
        (
            [
                "--algo",
                "sarsa",
                "--env",
                "Humanoid-v5",
                "--set",
                "stats_steps=100",
                "--set",
                "state_index=mixed_radix",
            ],
            "max_table_bytes is 512.0 MiB",
        ),  # fmt: skip
    ],
)
def test_bad_bench_input_is_one_line_exit_2(tmp_path, args, expected):
    budget = [] if "--steps" in args or "--episodes" in args else ["--steps", "5"]
    line = one_error_line(runner.invoke(app, ["bench", *args, *budget, "--results", str(tmp_path)]))
    assert expected in line
    assert not list(tmp_path.rglob("*.json"))  # refused before any work


def test_unwritable_results_dir_is_refused(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    line = one_error_line(
        runner.invoke(app, ["bench", "--algo", "qlearning", "--results", str(blocker / "x")])
    )
    assert "cannot write results" in line and "--results" in line


def test_report_into_an_unwritable_place_is_refused(tmp_path):
    results = tmp_path / "res"
    sweep(results, algo="qlearning", env_id="Swimmer-v5", steps=100, sets=["stats_steps=100"])
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    args = ["bench", "report", "--results", str(results), "--out", str(blocker / "x")]
    line = one_error_line(runner.invoke(app, args))
    assert "cannot write" in line and "--out" in line


def test_report_without_records_is_refused(tmp_path):
    line = one_error_line(runner.invoke(app, ["bench", "report", "--results", str(tmp_path)]))
    assert "no run records" in line


# --------------------------------------------------------------------------- CLI and report


def test_cli_run_then_report(tmp_path):
    results = tmp_path / "res"
    base = ["bench", "--env", "InvertedPendulum-v5", "--steps", "400", "--seeds", "0,1",
            "--set", "stats_steps=200", "--set", "eval_episodes=1", "--results", str(results)]  # fmt: skip
    for algo in ("qlearning", "sarsa"):
        out = runner.invoke(app, [*base, "--algo", algo, "--kw", "reset_noise_scale=0.02"])
        assert out.exit_code == 0, out.output
        assert "2 runs" in out.output and algo in out.output
    out = runner.invoke(
        app, ["bench", "report", "--results", str(results), "--out", str(tmp_path / "rep")]
    )
    assert out.exit_code == 0, out.output
    md = (tmp_path / "rep" / "bench.md").read_text()
    assert "## InvertedPendulum-v5" in md
    assert "reset\\_noise\\_scale=0.02" in md  # user input is escaped
    rows = [
        line
        for line in md.splitlines()
        if line.startswith("| qlearning") or line.startswith("| sarsa")
    ]
    assert len(rows) == 2 and all(" ± " in row for row in rows)
    pngs = sorted((tmp_path / "rep" / "curves").glob("*.png"))
    assert len(pngs) == 2
    for png in pngs:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"(curves/{png.name})" in md


def test_markdown_escape():
    assert bench.markdown_escape("a|b_c*[d]") == "a\\|b\\_c\\*\\[d\\]"


def test_summary_statistics():
    recs = []
    for seed, returns in enumerate([[0.0] * 9 + [10.0], [0.0] * 9 + [20.0]]):
        recs.append(
            {
                "env_id": "E", "env_kwargs": {}, "algo": "qlearning", "config": {}, "seed": seed,
                "budget": {}, "preset": "p", "overrides": {},
                "episodes": {"returns": returns, "env_steps": list(range(1, 11))},
                "evaluations": [{"env_steps": 10, "returns": [1.0 + seed, 3.0 + seed]}],
                "env_steps": 10, "timing": {"wall_time_s": 1.0, "env_steps_per_s": 10.0},
            }
        )  # fmt: skip
    (g,) = bench.summarize(recs)
    assert g.final_train.mean == 15.0 and g.final_train.std == pytest.approx(7.0710678)
    assert g.final_eval.mean == 2.5
    assert bench.format_stat(g.final_train) == "15.0 ± 7.1"
    assert bench.format_stat(bench.Stat(3.0, None)) == "3.0"


def test_results_are_written_atomically(tmp_path, monkeypatch):
    """A crash while writing leaves no record behind (so a rerun redoes that run)."""
    target = tmp_path / "E" / "a.json"

    def boom(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(KeyboardInterrupt):
        bench.write_record(target, {"schema": bench.RECORD_SCHEMA})
    assert not target.exists()
    assert list(target.parent.iterdir()) == []


def test_the_summary_table_fits_80_columns_without_cutting_ids_or_numbers(tmp_path):
    from rich.console import Console

    from mjinspect.cli.bench import summary_table

    records = sweep(tmp_path, algo="qlearning", env_id="HumanoidStandup-v5", episodes=2,
                    seeds=(0, 1), sets=["stats_steps=300", "eval_episodes=1"])  # fmt: skip
    (group,) = bench.summarize(records)
    console = Console(width=80, record=True, file=open(os.devnull, "w"))  # noqa: SIM115
    console.print(summary_table([group], "mean ± std over seeds"))
    out = console.export_text()
    assert max(len(line) for line in out.splitlines()) <= 80
    (row,) = table_rows(out)
    assert (
        row["run"] == "HumanoidStandup-v5 qlearning default stats_steps=300 eval_episodes=1 2 seeds"
    )
    mean, std = group.final_eval.mean, group.final_eval.std
    assert row["final eval return"] == f"{mean:.1f} ± {std:.1f}"  # both whole, mean first


def table_rows(out, n=0):
    """The rows of the ``n``-th rich table (one with lines between rows) in ``out``: column ->
    its text, the cell's wrapped lines joined by spaces."""
    lines = out.splitlines()
    top = [i for i, line in enumerate(lines) if line.startswith("┏")][n]
    bottom = next(i for i in range(top, len(lines)) if lines[i].startswith("└"))
    blocks, block = [], []
    for line in lines[top + 1 : bottom]:
        if line.startswith(("┡", "├")):
            blocks.append(block)
            block = []
        else:
            bar = "┃" if "┃" in line else "│"
            block.append([cell.strip() for cell in line.strip("┃│").split(bar)])
    blocks.append(block)

    def cells(block):
        return [" ".join(filter(None, col)) for col in zip(*block, strict=True)]

    header = cells(blocks[0])
    return [dict(zip(header, cells(b), strict=True)) for b in blocks[1:]]


def test_status_reports_sweeps_checkpoints_and_targets(tmp_path):
    config = tmp_path / "sweeps.toml"
    results = tmp_path / "results"
    config.write_text(
        f'results = "{results}"\n'
        '[[sweep]]\nname = "tiny"\nalgo = "qlearning"\nenv = "InvertedPendulum-v5"\n'
        "seeds = [0, 1, 2]\nepisodes = 2\nset = { stats_steps = 300, eval_episodes = 1 }\n"
        '[[target]]\nname = "greedy scores 1"\nenv = "InvertedPendulum-v5"\nalgo = "qlearning"\n'
        'measure = "reaches"\nat_least = 1\nseeds = 3\n'
        "set = { stats_steps = 300, eval_episodes = 1 }\n"
    )
    sweep(tmp_path / "results", algo="qlearning", env_id="InvertedPendulum-v5", episodes=2,
          seeds=(0, 2), sets=["stats_steps=300", "eval_episodes=1"])  # fmt: skip
    (left,) = reference.sweep_progress(config, results)[0].todo
    assert left.seed == 1
    partial = results / bench.PARTIAL_DIR
    partial.mkdir(exist_ok=True)  # sweeps make it for their locks
    (partial / f"{left.key}.ckpt").write_bytes(b"x" * 2**20)  # the run left, stopped midway
    summary = {"env_steps": 1234, "episodes": 7, "elapsed_s": 185.0}
    checkpoint_summary_path(partial / f"{left.key}.ckpt").write_text(json.dumps(summary))
    (partial / "0123456789abcdef.ckpt").write_bytes(b"x")  # another run's, with no summary
    (partial / "fedcba9876543210.lock").write_text("pid 1 on gone\n")  # its process died
    status = ["bench", "status", "--config", str(config)]
    result = runner.invoke(app, status, env={"COLUMNS": "80"})  # a common terminal's width
    assert result.exit_code == 0, result.output
    out = result.output
    (row,) = table_rows(out)
    assert row["sweep"] == "tiny" and row["recorded"] == "2 of 3"
    assert row["core time"].endswith("core-min")
    assert row["left (estimated)"].endswith("(1 from the same task)")  # the run left
    (row,) = [r for r in table_rows(out, 1) if left.key in r["run"]]
    assert row["run"] == (
        f"InvertedPendulum-v5 qlearning default stats_steps=300 eval_episodes=1 seed 1 key {left.key}"
    )
    assert row["checkpoint"].startswith("1,234 steps 3 min trained")  # trained for 185 s
    assert row["state"] == "interrupted"
    (row,) = [r for r in table_rows(out, 1) if "0123456789abcdef" in r["run"]]
    assert row["sweep"] == "not in this file" and row["state"] == "interrupted"
    assert "fedcba9876543210" not in out  # a lock nobody holds is no run in progress
    import fcntl

    with bench.lock_path(results, left).open("w") as held:  # a sweep resumed it: training now
        held.write("pid 4242 on elsewhere\n")
        held.flush()
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert bench.training_now(results) == {left.key: "pid 4242 on elsewhere"}
        out = runner.invoke(app, status, env={"COLUMNS": "80"}).output
    (row,) = [r for r in table_rows(out, 1) if left.key in r["run"]]
    assert row["state"] == "training now (pid 4242 on elsewhere)"
    assert row["checkpoint"].startswith("1,234 steps")
    assert "greedy scores 1" in out and "pending" in out and "2 of 2 seeds reach 1" in out
    line = one_error_line(runner.invoke(app, ["bench", "status", "--config", str(tmp_path / "no")]))
    assert "no such sweep config" in line
