"""Other libraries' run records (``mjinspect-external-run/1``): evaluation successes, kept where
measured and absent (never 0) in older records; and how ``bench_ddpg.py sb3-run`` reads them."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest
from benchtools import external_json

from mjinspect.bench.errors import BenchError
from mjinspect.bench.external import ExternalRun, load_external

ROOT = Path(__file__).resolve().parents[2]


def _with_successes(successes: list[list[object]]) -> dict:
    data = external_json(0, {100: [-5.0, -1.0], 200: [0.0, -2.0]}, [3.5, 7.0])
    for point, succ in zip(data["evaluations"], successes, strict=True):
        point["successes"] = succ
    return data


def test_an_external_record_with_successes_round_trips(tmp_path):
    (tmp_path / "external").mkdir()
    path = tmp_path / "external" / "her.json"
    path.write_text(json.dumps(_with_successes([[0, 1], [1.0, 1.0]])))
    (run,) = load_external(tmp_path)
    first, last = run.evaluations
    assert first.successes == (0.0, 1.0) and first.success_rate == 0.5
    assert last.successes == (1.0, 1.0) and last.success_rate == 1.0
    assert (first.returns, first.wall_time_s, last.env_steps) == ((-5.0, -1.0), 3.5, 200)
    # written back as sb3-run writes it, read again: the same run
    again = json.loads(path.read_text())
    assert ExternalRun.from_json(again) == run


def test_an_old_external_record_without_successes_stays_valid_and_means_not_measured():
    run = ExternalRun.from_json(external_json(0, {100: [-5.0, -1.0]}, [3.5]))
    (point,) = run.evaluations
    assert point.successes is None and point.success_rate is None
    assert point.mean_return == -3.0


def test_the_committed_external_records_load_with_successes_where_measured():
    # the flat HalfCheetah runs measured none (absent, not 0); the DDPG+HER runs every one
    runs = load_external(ROOT / "results")
    flat = [r for r in runs if r.env_id == "HalfCheetah-v5"]
    her = [r for r in runs if r.preset == "her-sb3"]
    assert flat and all(p.successes is None for r in flat for p in r.evaluations)
    assert her and all(len(p.successes) == len(p.returns) for r in her for p in r.evaluations)


@pytest.mark.parametrize("bad", [[1.0], [1.0, "yes"], "11", {"a": 1}, 1])
def test_successes_that_are_not_one_number_per_episode_are_refused(tmp_path, bad):
    with pytest.raises(ValueError, match="successes must be one number per episode"):
        ExternalRun.from_json(_with_successes([bad, [0, 0]]))
    (tmp_path / "external").mkdir()
    (tmp_path / "external" / "bad.json").write_text(json.dumps(_with_successes([bad, [0, 0]])))
    with pytest.raises(BenchError, match="bad.json"):
        load_external(tmp_path)


def _bench_ddpg():
    spec = importlib.util.spec_from_file_location("bench_ddpg", ROOT / "benchmarks/bench_ddpg.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_sb3_run_reads_success_at_each_episodes_last_step():
    b = _bench_ddpg()
    assert b.episode_success({"is_success": 1.0, "success": False}, None) == 1.0
    assert b.episode_success({"success": True}, None) == 1.0
    assert b.episode_success({"is_success": 0.0}, None) == 0.0
    assert b.episode_success({"reward_ctrl": -1.0}, None) is None
    assert b.episode_success({"is_success": 1.0, "success": False}, "success") == 0.0
    assert b.episode_success({"is_success": 1.0}, "success") is None

    class Env:  # episodes of 3 steps: succeeds at step 2 of every episode, and at the last of odd
        def __init__(self):
            self.episode, self.t = -1, 0

        def reset(self, seed=None):
            self.episode, self.t = self.episode + 1, 0
            return 0, {}

        def step(self, action):
            self.t += 1
            success = self.t == 2 or (self.t == 3 and self.episode % 2 == 1)
            return 0, -1.0, False, self.t == 3, {"is_success": float(success)}

    class Model:
        def predict(self, obs, deterministic):
            assert deterministic
            return 0, None

    returns, lengths, successes = b.sb3_evaluate(Model(), Env(), 4, 7, None)
    assert (returns, lengths) == ([-3.0] * 4, [3] * 4)
    assert successes == [0.0, 1.0, 0.0, 1.0]

    class NoFlag(Env):
        def step(self, action):
            obs, r, term, trunc, _ = super().step(action)
            return obs, r, term, trunc, {}

    assert b.sb3_evaluate(Model(), NoFlag(), 2, None, None)[2] is None


def test_an_external_record_keeps_the_preset_fields_it_changed():
    data = _with_successes([[0, 1], [1, 1]]) | {"preset": "her-sb3"}
    assert ExternalRun.from_json(data).setting == "her-sb3"  # older records: none changed
    run = ExternalRun.from_json(data | {"overrides": {"learning_starts": 300}})
    assert run.overrides == {"learning_starts": 300}
    assert run.setting == "her-sb3 learning_starts=300"


def test_sb3_run_set_changes_only_numbers_sb3_reads_typed_as_the_preset():
    from mjinspect.agents import ddpg

    b = _bench_ddpg()
    cfg = ddpg.PRESETS["default"]
    out = b.preset_overrides(["learning_starts=300", "tau=0.05"], cfg)
    assert out == {"learning_starts": 300, "tau": 0.05}
    assert type(out["learning_starts"]) is int and type(out["tau"]) is float
    with pytest.raises(SystemExit, match="not a number of the preset that SB3's DDPG reads"):
        b.preset_overrides(["dropout=0.1"], cfg)  # SB3's MlpPolicy has no dropout
    with pytest.raises(SystemExit, match="not a number of the preset"):
        b.preset_overrides(["hidden=64"], cfg)
    with pytest.raises(SystemExit, match="'1e2.5' is not an int"):
        b.preset_overrides(["batch_size=1e2.5"], cfg)
