"""A record's command reruns it from a checkout of the repository (`mjinspect.bench.rerun`): no
committed record or page names a path of the machine that made it, a sweep file outside the
repository gives each run its own single-run command, and that command plans the same run."""

from __future__ import annotations

import dataclasses
import json
import shlex
import subprocess
from pathlib import Path

import pytest
from benchtools import TINY
from conftest import one_error_line
from typer.testing import CliRunner

from mjinspect import bench
from mjinspect.bench.plan import algo_spec
from mjinspect.bench.rerun import NotRerunnable, SingleRun, recorded_command, setting_text
from mjinspect.bench.sweeps import load_sweeps
from mjinspect.cli import app
from mjinspect.cli.bench_args import parse_value

ROOT = Path(__file__).resolve().parents[2]
runner = CliRunner()


def _committed(*dirs: str) -> list[Path]:
    """The files git tracks under ``dirs`` (every file there when this is no git checkout)."""
    try:
        out = subprocess.run(
            ["git", "-C", str(ROOT), "ls-files", "-z", *dirs],
            capture_output=True, check=True, text=True,
        ).stdout  # fmt: skip
        return [ROOT / p for p in out.split("\0") if p]
    except (OSError, subprocess.CalledProcessError):
        return [p for d in dirs for p in sorted((ROOT / d).rglob("*")) if p.is_file()]


def test_no_committed_record_or_page_names_a_path_of_the_machine_that_made_it():
    files = _committed("results", "site/docs")
    assert any(p.suffix == ".json" for p in files) and any(p.suffix == ".md" for p in files)
    found = []
    for path in files:
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue  # a picture
        for number, line in enumerate(text.splitlines(), 1):
            found += [f"{path.relative_to(ROOT)}:{number}: {p}" for p in bench.machine_paths(line)]
    assert not found, "machine paths in committed files:\n" + "\n".join(found)


@pytest.mark.parametrize(
    ("text", "paths"),
    [
        ("mjinspect bench --config /work/logs/s11/tail.toml", ["/work/logs/s11/tail.toml"]),
        ("`/home/me/x.toml` | `/tmp/a`", ["/home/me/x.toml", "/tmp/a"]),
        ('"out": "/root/r.json"', ["/root/r.json"]),
        (r"--config C:\Users\me\tail.toml", [r"C:\Users\me\tail.toml"]),
        ('"C:\\\\Users\\\\me"', ["C:\\\\Users\\\\me"]),
        ("D:/runs/x", ["D:/runs/x"]),
        ("https://example.org/home/work/ and site/tmp/x and ./home/y", []),
        ("see https://github.com/a/b and ~/.cache/mjinspect", []),
    ],
)
def test_machine_paths_are_found_and_urls_and_relative_paths_are_not(text, paths):
    assert bench.machine_paths(text) == paths


@pytest.mark.parametrize("algo", ["qlearning", "sarsa", "ddpg"])
def test_every_preset_setting_is_written_as_text_that_reads_back_as_itself(algo):
    hints = bench.settable_hints(algo)
    spec = algo_spec(algo)
    for preset, cfg in spec.presets.items():
        for name, hint in hints.items():
            value = getattr(cfg, name)
            assert parse_value(setting_text(value), hint) == value, (preset, name, value)


def _repo(tmp_path: Path) -> Path:
    root = tmp_path / "repo"
    (root / ".git").mkdir(parents=True)
    (root / "benchmarks").mkdir()
    return root


def test_paths_inside_the_repository_are_written_from_its_root(tmp_path):
    root = _repo(tmp_path)
    argv = ["mjinspect", "bench", "--config", "reference.toml", "--results=../results",
            "--only", "ddpg-all", "--dry-run"]  # fmt: skip
    got = recorded_command(argv, config=Path("reference.toml"), results=Path("../results"),
                           cwd=root / "benchmarks", root=root)  # fmt: skip
    assert got == (
        "mjinspect bench --config benchmarks/reference.toml --results results --only ddpg-all"
    )
    # a results directory outside the repository is left out: from a checkout, into results/
    outside = ["mjinspect", "bench", "--algo", "ddpg", "--results", str(tmp_path / "scratch")]
    got = recorded_command(outside, config=None, results=tmp_path / "scratch", cwd=root)
    assert got == "mjinspect bench --algo ddpg"


def test_a_command_naming_another_machine_path_is_refused(tmp_path):
    root = _repo(tmp_path)
    argv = ["mjinspect", "bench", "--algo", "ddpg", "--kw", "xml_file=/home/me/walker.xml"]
    with pytest.raises(NotRerunnable, match="'/home/me/walker.xml', a path on this machine"):
        recorded_command(argv, config=None, results=Path("results"), cwd=root)


def test_bench_refuses_a_run_whose_record_would_name_a_machine_path(tmp_path, monkeypatch):
    monkeypatch.chdir(_repo(tmp_path))
    args = ["bench", "--algo", "ddpg", "--env", "Walker2d-v5", "--kw",
            "xml_file=/home/me/walker.xml", "--dry-run"]  # fmt: skip
    line = one_error_line(runner.invoke(app, args))
    assert line.startswith(
        "error: the run records would name '/home/me/walker.xml', a path on this machine"
    )


SWEEP = """
[[sweep]]
name = "tail"
algo = "ddpg"
env = "InvertedPendulum-v5"
seeds = [0, 1]
steps = 120
kw = { reset_noise_scale = 0.02 }
set = { learning_starts = 50, batch_size = 16, hidden = [16, 16], eval_episodes = 1 }
"""


def test_a_sweep_file_outside_the_repository_records_each_runs_own_command(tmp_path, monkeypatch):
    root = _repo(tmp_path)
    monkeypatch.chdir(root)
    sweep_file = tmp_path / "logs" / "tail.toml"  # not in the repository
    sweep_file.parent.mkdir()
    sweep_file.write_text(SWEEP, encoding="utf-8")
    argv = ["mjinspect", "bench", "--config", str(sweep_file)]
    command = recorded_command(argv, config=sweep_file, results=Path("results"))
    assert command == SingleRun(results="results")

    (entry,) = load_sweeps(sweep_file).entries
    plan = bench.plan_sweep(**entry.plan_args(), results_dir=root / "results")
    (record, _) = bench.run_sweep(plan, command=command)  # 120 random steps each
    assert record.command == (
        "mjinspect bench --algo ddpg --env InvertedPendulum-v5 --kw reset_noise_scale=0.02 "
        "--preset default --seeds 0 --steps 120 --set learning_starts=50 --set batch_size=16 "
        "--set 'hidden=[16,16]' --set eval_episodes=1"
    )
    assert not bench.machine_paths(plan.runs[0].path(root / "results").read_text())

    # the recorded command, run from the repository, plans the very same run: nothing trains
    again = runner.invoke(app, [*shlex.split(record.command)[1:], "--dry-run"])
    assert again.exit_code == 0, again.output
    assert record.key in again.output and "recorded: skipped" in again.output
    fresh = runner.invoke(app, [*shlex.split(record.command)[1:], "--results", "cmp", "--dry-run"])
    assert fresh.exit_code == 0, fresh.output
    assert record.key in fresh.output and "to train" in fresh.output
    assert not (root / "cmp" / "InvertedPendulum-v5").exists()


def test_rerun_plans_a_records_run_from_its_fields_and_refuses_another(tmp_path, monkeypatch):
    monkeypatch.chdir(_repo(tmp_path))
    plan = bench.plan_sweep(algo="ddpg", env_id="InvertedPendulum-v5", steps=120,
                            overrides=TINY["ddpg"], results_dir="results")  # fmt: skip
    (record,) = bench.run_sweep(plan, command="typed")
    path = plan.runs[0].path("results")

    result = runner.invoke(app, ["bench", "--rerun", str(path), "--results", "cmp", "--dry-run"])
    assert result.exit_code == 0, result.output
    assert record.key in result.output and "to train" in result.output

    # a record whose fields plan another run (its preset changed since) is not rerun
    moved = tmp_path / "moved.json"
    data = json.loads(path.read_text())
    moved.write_text(json.dumps({**data, "key": "0123456789abcdef"}))
    line = one_error_line(runner.invoke(app, ["bench", "--rerun", str(moved), "--dry-run"]))
    assert line == (
        f"error: record '{moved}': its settings now plan run {record.key}, not its own "
        "0123456789abcdef (the installed agent's preset or config fields differ from the "
        "recording one's); rerun it with an mjinspect of the record's version"
    )
    line = one_error_line(runner.invoke(app, ["bench", "--rerun", str(path), "--algo", "ddpg"]))
    assert line.startswith("error: --rerun takes the run from the record: drop --config")


def test_the_mended_walker_records_plan_their_own_runs_again():
    for key in ("e4c6d48b7358f868", "3646857188faf3cc"):
        record = bench.read_record(ROOT / "results" / "Walker2d-v5" / "ddpg" / f"{key}.json")
        assert record.command == bench.run_command(record)
        plan = bench.plan_sweep(**bench.rerun_args(record), results_dir=ROOT / "results",
                                check=False)  # fmt: skip
        assert [r.key for r in plan.runs] == [key]
        assert dataclasses.asdict(plan.runs[0].budget) == {"episodes": None, "steps": 100_000}
