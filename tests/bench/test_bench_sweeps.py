"""Sweep files: the reference sweep parses into typed calls, a tiny one runs and resumes."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from mjinspect import bench
from mjinspect.bench.errors import BenchError, NoSuchSweep
from mjinspect.bench.sweeps import load_sweeps
from mjinspect.cli import app
from mjinspect.introspect.versions import versions

ROOT = Path(__file__).resolve().parents[2]


def test_reference_sweep_parses_and_plans():
    sweeps = load_sweeps(ROOT / "benchmarks" / "reference.toml")
    entries = sweeps.entries
    assert sweeps.results == "results" and sweeps.results_dir(None) == Path("results")
    assert sweeps.results_dir(Path("elsewhere")) == Path("elsewhere")
    names = {e.name for e in entries}
    gymnasium_sweeps = {
        "paper-tabular",
        "paper-ddpg",
        "paper-nets-default",
        "tabular-all",
        "ddpg-all",
        "ddpg-long",
    }
    # issue 32's sweeps of the other families (each run in the venv its family builds in)
    families = {"her-fetch", "her-sb3-side", "her-hand", "ddpg-metaworld", "ddpg-kitchen",
                "tabular-families-33", "her-maze", "her-sb3-maze", "ddpg-dmc", "ddpg-adroit",
                "tabular-families"}  # fmt: skip
    assert names == gymnasium_sweeps | families
    paper = [e for e in entries if e.name == "paper-tabular"]
    assert [e.algo for e in paper] == ["qlearning", "sarsa"]
    assert paper[0].grid == {"alpha": (0.01, 0.05, 0.1, 0.5, 1.0)} and paper[0].episodes == 500
    nets = next(e for e in entries if e.name == "paper-nets-default")
    assert nets.grid == {"hidden": ((32, 16), (32, 64, 32, 16))}
    assert len([e for e in entries if e.name == "tabular-all"]) == 22
    # every entry is a valid sweep (checked without training), with the runs it says, and every
    # planned run of the reference file is recorded
    points = {"paper-tabular": 5, "paper-ddpg": 1, "paper-nets-default": 2}
    for e in entries[:4]:
        plan = bench.plan_sweep(**e.plan_args(), results_dir=ROOT / "results")
        assert len(plan.runs) == 3 * points[e.name]
    planned = [bench.plan_sweep(**e.plan_args(), results_dir=ROOT / "results", check=False)
               for e in entries if e.name in gymnasium_sweeps]  # fmt: skip
    assert sum(len(p.runs) for p in planned) == 150
    assert all(not p.todo for p in planned)


def test_tiny_config_runs_and_resumes(tmp_path):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(
        f'results = "{tmp_path / "res"}"\n'
        '[[sweep]]\nname = "a"\nalgo = ["qlearning", "sarsa"]\nenv = "InvertedPendulum-v5"\n'
        "seeds = [0, 1]\nsteps = 300\ngrid = { alpha = [0.1, 0.5] }\n"
        '[[sweep]]\nname = "b"\nalgo = "ddpg"\nenv = "InvertedPendulum-v5"\nsteps = 200\n'
        "set = { learning_starts = 100, batch_size = 16, hidden = [8, 8] }\n"
    )
    runner = CliRunner()
    first = runner.invoke(app, ["bench", "--config", str(cfg), "--only", "a"])
    assert first.exit_code == 0, first.output
    assert len(bench.load_records(tmp_path / "res")) == 8
    both = runner.invoke(app, ["bench", "--config", str(cfg)])
    assert both.exit_code == 0, both.output
    assert "8 of 8 runs already recorded" not in both.stdout  # per sweep: 4 of 4
    assert both.stdout.count("4 of 4 runs already recorded") == 2
    records = bench.load_records(tmp_path / "res")
    assert len(records) == 9
    (ddpg,) = [r for r in records if r.algo == "ddpg"]
    assert ddpg.config["hidden"] == [8, 8] and ddpg.overrides["hidden"] == [8, 8]


def test_resuming_after_an_upgrade_says_the_records_would_mix_versions(tmp_path):
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(
        f'results = "{tmp_path / "res"}"\n'
        '[[sweep]]\nname = "a"\nalgo = "qlearning"\nenv = "InvertedPendulum-v5"\n'
        "seeds = [0, 1]\nsteps = 200\n"
    )
    runner = CliRunner()
    assert runner.invoke(app, ["bench", "--config", str(cfg)]).exit_code == 0
    args = dict(algo="qlearning", env_id="InvertedPendulum-v5", seeds=(0, 1), steps=200)
    plan = bench.plan_sweep(**args, results_dir=tmp_path / "res", check=False)
    assert bench.version_drift(plan) == {}  # same install, nothing to say
    # one record as an older MuJoCo would have written it; the other seed is left to run
    old = plan.done[0].path(tmp_path / "res")
    record = json.loads(old.read_text())
    record["versions"]["mujoco"] = "0.0.1"
    old.write_text(json.dumps(record))
    plan.done[1].path(tmp_path / "res").unlink()
    plan = bench.plan_sweep(**args, results_dir=tmp_path / "res", check=False)
    assert bench.version_drift(plan) == {"mujoco": bench.Drift(("0.0.1",), versions()["mujoco"])}
    again = runner.invoke(app, ["bench", "--config", str(cfg)])
    assert again.exit_code == 0, again.output
    assert "made with mujoco 0.0.1" in again.stdout
    assert "constraints.txt" in again.stdout


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[[sweep]]\nalgo = 'qlearning'\nbogus = 1\n", "unknown key(s) bogus"),
        ("[[sweep]]\nname = 'x'\n", "needs an algo"),
        ("results = 'r'\n", "has no [[sweep]] tables"),
        ("[[sweep\n", "cannot read sweep config"),
        ("[[sweep]]\nalgo = 'qlearning'\nset = 1\n", "set of [[sweep]] 'sweep-1'"),
    ],
)
def test_bad_configs(tmp_path, text, message):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    with pytest.raises(BenchError, match=re.escape(message)):
        load_sweeps(cfg)
    result = CliRunner().invoke(app, ["bench", "--config", str(cfg)])
    assert result.exit_code == 2 and result.stderr.startswith("error: ")


def test_a_setting_of_the_wrong_type_names_the_setting(tmp_path):
    cfg = tmp_path / "typo.toml"
    cfg.write_text("[[sweep]]\nalgo = 'qlearning'\nsteps = 5\nset = { alpha = 'high' }\n")
    result = CliRunner().invoke(app, ["bench", "--config", str(cfg), "--results", str(tmp_path)])
    assert result.exit_code == 2
    assert "bad value 'high' for alpha: expected float" in result.stderr


def test_only_names_a_sweep(tmp_path):
    with pytest.raises(NoSuchSweep, match="no sweep named 'nope'") as caught:
        load_sweeps(ROOT / "benchmarks" / "reference.toml", only=["nope"])
    assert caught.value.name == "nope" and "paper-tabular" in caught.value.names
    result = CliRunner().invoke(
        app, ["bench", "--config", str(ROOT / "benchmarks" / "reference.toml"), "--only", "nope"]
    )
    assert result.exit_code == 2 and "--only nope: no such sweep in" in result.stderr
    assert (
        "no such sweep config"
        in CliRunner().invoke(app, ["bench", "--config", str(tmp_path / "missing.toml")]).stderr
    )
