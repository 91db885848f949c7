"""``mjinspect bench`` on the command line: options parsed by type, every mistake one line in the
words of the options (exit code 2), the summary table, ``bench report``."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from benchtools import TWO_RUNS, sweep, table_rows
from conftest import one_error_line
from typer.testing import CliRunner

from mjinspect import bench
from mjinspect.bench import errors
from mjinspect.cli import app
from mjinspect.cli.bench_args import parse_overrides, parse_seeds, parse_value, phrase
from mjinspect.errors import UserError

runner = CliRunner()


def test_parsing_of_seeds_sizes_and_bracketed_grids():
    assert parse_seeds("0,2-4,2") == (0, 2, 3, 4)
    fixed, axes = parse_overrides(
        "qlearning",
        bench.settable_hints("qlearning"),
        ["max_table_bytes=64MiB", "q_init=-1"],
        ["alpha=0.1,0.5", "k_obs=2,3"],
    )
    assert fixed == {"max_table_bytes": 64 << 20, "q_init": -1.0}
    assert axes == {"alpha": [0.1, 0.5], "k_obs": [2, 3]}
    _, ddpg = parse_overrides(
        "ddpg", bench.settable_hints("ddpg"), ["critic_hidden=none"], ["hidden=[32,16],400x300"]
    )
    assert ddpg == {"hidden": [(32, 16), (400, 300)]}
    assert parse_value("512m", int) == parse_value("512MB", int) == 512 << 20
    assert parse_value("1e6", int) == 1_000_000 and parse_value("yes", bool) is True
    with pytest.raises(ValueError):
        parse_value("2.5", int)
    with pytest.raises(UserError, match="bad --seeds 'a'"):
        parse_seeds("a")


def test_parsed_options_plan_the_same_runs_as_typed_values(tmp_path):
    fixed, axes = parse_overrides("qlearning", bench.settable_hints("qlearning"),
                                  ["alpha=1"], ["k_obs=2,3"])  # fmt: skip
    parsed = bench.plan_sweep(algo="qlearning", overrides=fixed, grid=axes, results_dir=tmp_path,
                              check=False)  # fmt: skip
    typed = bench.plan_sweep(algo="qlearning", overrides={"alpha": 1.0}, grid={"k_obs": [2, 3]},
                             results_dir=tmp_path, check=False)  # fmt: skip
    assert [r.key for r in parsed.runs] == [r.key for r in typed.runs]


@pytest.mark.parametrize(
    ("exc", "line"),
    [
        (errors.NoAlgorithm(["a", "b"]), "choose an algorithm with --algo a|b"),
        (errors.TooSmall("episodes", 0), "--episodes must be at least 1, got 0"),
        (errors.TooSmall("jobs", 0), "--jobs must be at least 1, got 0"),
        (errors.TwoBudgets(), "give one budget: --episodes N or --steps N, not both"),
        (errors.NoSeeds(), "give at least one seed (--seeds 0,1,2)"),
        (errors.UnknownBackend("spark", ["local", "ray"]), "--backend spark: choose local or ray"),
        (errors.AddressWithoutRay(), "--address goes with --backend ray"),
        (errors.RayMissing(), "--backend ray needs Ray"),
        (errors.RayUnreachable("h:1", "refused"), "or drop --address to run a local one"),
        (errors.BenchError("anything else"), "anything else"),
    ],
)
def test_library_errors_are_said_with_the_flags(exc, line):
    assert line in phrase(exc)


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--algo", "nope"], "unknown algorithm 'nope': choose one of qlearning, sarsa, ddpg"),
        ([], "choose an algorithm with --algo"),
        (["--set", "alpha=0.1"], "choose an algorithm with --algo"),
        (["--algo", "qlearning", "--set", "alfa=0.1"], "valid names are alpha, gamma,"),
        (["--algo", "qlearning", "--set", "algo=sarsa"], "unknown --set name 'algo'"),
        (["--algo", "qlearning", "--set", "alpha"], "bad --set 'alpha': write name=value"),
        (["--algo", "qlearning", "--set", "alpha=abc"], "bad --set alpha=abc: expected float"),
        (["--algo", "qlearning", "--set", "k_obs=2.5"], "expected int"),
        (["--algo", "qlearning", "--set", "obs_bounds=max"], "expected one of minmax|std"),
        (["--algo", "qlearning", "--set", "alpha=2"], "alpha must be in (0, 1]"),
        (["--algo", "qlearning", "--grid", "alpha="], "--grid alpha has no values"),
        (["--algo", "qlearning", "--set", "alpha=0.1", "--grid", "alpha=0.2"], "given twice"),
        (["--algo", "qlearning", "--set", "alpha=0.1", "--set", "alpha=0.2"], "given twice"),
        (["--algo", "qlearning", "--episodes", "3", "--steps", "9"], "not both"),
        (["--algo", "qlearning", "--episodes", "0"], "--episodes must be at least 1, got 0"),
        (["--algo", "qlearning", "--preset", "nope"], "unknown preset 'nope'"),
        (["--algo", "qlearning", "--seeds", "a"], "bad --seeds"),
        (["--algo", "qlearning", "--env", "HalfCheeta-v5"], "Did you mean HalfCheetah-v5"),
        (["--algo", "ddpg", "--set", "hidden=abc"], "expected a list of int"),
        (["--algo", "qlearning", "--jobs", "0"], "--jobs must be at least 1"),
        (["--algo", "qlearning", "--lockstep", "0"], "--lockstep must be at least 1"),
        (["--algo", "qlearning", "--only", "x"], "--only goes with --config"),
        (["--algo", "qlearning", "--backend", "spark"], "--backend spark: choose local or ray"),
        (["--algo", "qlearning", "--address", "127.0.0.1:1"], "--address goes with --backend ray"),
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
    assert "cannot write results" in line and "choose a writable --results directory" in line


def test_report_into_an_unwritable_place_is_refused(tmp_path):
    results = tmp_path / "res"
    sweep(results, algo="qlearning", env_id="Swimmer-v5", steps=100,
          overrides={"stats_steps": 100})  # fmt: skip
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    args = ["bench", "report", "--results", str(results), "--out", str(blocker / "x")]
    line = one_error_line(runner.invoke(app, args))
    assert "cannot write" in line and "choose a writable --out directory" in line
    assert "--results" not in line


def test_report_without_records_is_refused(tmp_path):
    line = one_error_line(runner.invoke(app, ["bench", "report", "--results", str(tmp_path)]))
    assert "no run records" in line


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
    assert out.stdout.splitlines() == [str(tmp_path / "rep" / "bench.md"), *map(str, pngs)]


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


def test_the_summary_table_fits_80_columns_without_cutting_ids_or_numbers(tmp_path):
    from rich.console import Console

    from mjinspect.cli.bench import summary_table

    records = sweep(tmp_path, algo="qlearning", env_id="HumanoidStandup-v5", episodes=2,
                    seeds=(0, 1), overrides={"stats_steps": 300, "eval_episodes": 1})  # fmt: skip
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


def test_bench_imports_the_package_that_registers_an_id(tmp_path):
    # bench takes no --import: a package's id is found in a fresh process by the package that
    # claims it (here the test session cannot show it, having put the registry back); DDPG on a
    # goal Dict trains with HER and the record says so
    pytest.importorskip("gymnasium_robotics")
    cmd = [sys.executable, "-m", "mjinspect", "bench", "--algo", "ddpg", "--env",
           "PointMaze_UMaze-v3", "--steps", "20", "--set", "eval_episodes=0",
           "--results", str(tmp_path)]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "mjinspect: imported gymnasium_robotics, which registers PointMaze_UMaze-v3" in (
        out.stdout + out.stderr
    )
    (record,) = [p for p in tmp_path.rglob("*.json") if p.parent.name == "ddpg"]
    data = json.loads(record.read_text())
    assert data["env_id"] == "PointMaze_UMaze-v3" and data["env_steps"] == 20
    assert data["notes"]["algorithm"] == "DDPG+HER"
