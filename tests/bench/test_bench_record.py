"""Run records: what one holds, its typed round trip, the committed records, the shipped schema."""

from __future__ import annotations

import json
import os
from pathlib import Path

import jsonschema
import pytest
from benchtools import make_record, sweep

from mjinspect import bench
from mjinspect.bench.record import RecordError, RunRecord, read_record
from mjinspect.schema import run_schema, shipped_schema

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = sorted(
    p
    for p in (ROOT / "results").rglob("*.json")
    if json.loads(p.read_text()).get("schema") == bench.RECORD_SCHEMA
)


def test_record_holds_everything_the_spec_lists(tmp_path):
    (rec,) = sweep(
        tmp_path, algo="qlearning", env_id="HalfCheetah-v5", steps=1200,
        overrides={"stats_steps": 500, "eval_interval": 600, "eval_episodes": 1},
    )  # fmt: skip
    path = tmp_path / "HalfCheetah-v5" / "qlearning" / f"{rec.key}.json"
    assert read_record(path) == rec
    assert json.loads(path.read_text()) == rec.to_json()
    assert rec.config["alpha"] == 0.1 and rec.config["algo"] == "qlearning"
    assert rec.to_json()["budget"] == {"episodes": None, "steps": 1200}
    assert {"mujoco", "gymnasium", "numpy", "mjinspect"} <= dict(rec.versions.items()).keys()
    (blas,) = rec.machine.blas  # the kernel the run used, on one thread
    assert blas.internal_api and blas.architecture and blas.num_threads == 1
    assert rec.machine.cpu and rec.machine.cores >= 1
    ep = rec.episodes
    assert ep.lengths == (1000,) and ep.env_steps == (1000,) and rec.env_steps == 1200
    assert set(ep.reward_terms) == {"reward_forward", "reward_ctrl"}
    total = ep.reward_terms["reward_forward"][0] + ep.reward_terms["reward_ctrl"][0]
    assert total == pytest.approx(ep.returns[0])
    assert [p.env_steps for p in rec.evaluations] == [1000, 1200]
    notes = rec.notes
    assert notes["state_index"] == "mixed_radix" and notes["action_table"] == "joint"
    assert notes["n_cols"] == 64 and notes["action_values"][0] == [-0.5, 0.5]
    assert "fits max_table_bytes" in notes["layout_reason"]
    assert notes["visits"]["collision_rate"] == 0.0
    timing = rec.timing
    assert timing.wall_time_s > 0 and timing.env_steps_per_s > 0
    assert timing.peak_rss_bytes > 10 << 20
    reached = timing.evaluation_wall_time_s
    assert len(reached) == 2 and 0 < reached[0] < reached[1] <= timing.wall_time_s
    assert timing.resumed_at_steps == ()
    assert rec.command == "test"
    assert rec.setting == "default stats_steps=500 eval_interval=600 eval_episodes=1"
    assert rec.agent_version == rec.agent == 1  # the tabular agents have not changed


def test_a_ddpg_record_names_the_agent_version_that_trained_it(tmp_path):
    from mjinspect.agents import ddpg, registry

    (rec,) = sweep(
        tmp_path, algo="ddpg", env_id="InvertedPendulum-v5", steps=60,
        overrides={"hidden": (8,), "batch_size": 8, "learning_starts": 30, "eval_episodes": 0},
    )  # fmt: skip
    assert rec.agent_version == ddpg.AGENT_VERSION == registry.get("ddpg").version >= 2
    assert rec.to_json()["agent_version"] == ddpg.AGENT_VERSION
    # a record written before versions were kept is version 1; DDPG 2 changed speed, not
    # results, and DDPG 3 changed rounding, so results
    old = RunRecord.from_json({k: v for k, v in rec.to_json().items() if k != "agent_version"})
    assert old.agent_version is None and old.agent == 1
    assert not registry.get("ddpg").same_results(1)


def test_a_record_round_trips():
    rec = make_record(3, {10: [1.0, 2.0], 20: [3.0]}, times=[1.0, 2.0], returns=[1.5, -2.0])
    assert RunRecord.from_json(rec.to_json()) == rec
    assert RunRecord.from_json(json.loads(rec.to_text())) == rec
    # a field a record predates is left out, not written as null
    assert "machine" not in rec.to_json() and "resumed_at_steps" not in rec.to_json()["timing"]


def test_every_committed_record_loads_and_is_rewritten_byte_for_byte():
    assert len(COMMITTED) >= 152
    records = bench.load_record_files(ROOT / "results")
    assert [p for p, _ in records] == COMMITTED  # other JSON (external runs) is skipped
    for path, rec in records:
        assert RunRecord.from_json(rec.to_json()) == rec
        assert rec.to_text() == path.read_text(), path
        assert rec.key == path.stem
    # the fields that came later are absent from the oldest records, and load as None
    assert any(r.machine is None for _, r in records)
    assert any(r.timing.evaluation_wall_time_s is None for _, r in records)
    assert any(r.timing.resumed_at_steps is None for _, r in records)


def test_shipped_run_schema_is_current_and_every_committed_record_validates():
    assert shipped_schema("run") == run_schema(), (
        "regenerate: python -m mjinspect.schema run > mjinspect/schema/run.schema.json"
    )
    schema = shipped_schema("run")
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    for path in COMMITTED:
        validator.validate(json.loads(path.read_text()))
    assert {"machine"} & set(schema["properties"]) and "machine" not in schema["required"]
    bad = json.loads(COMMITTED[0].read_text())
    bad["seed"] = "zero"
    with pytest.raises(jsonschema.ValidationError):
        validator.validate(bad)


def test_other_schema_versions_and_broken_records_are_refused(tmp_path):
    data = make_record(0, {10: [1.0]}).to_json()
    with pytest.raises(ValueError, match="mjinspect-bench-run/2 is not one this mjinspect reads"):
        RunRecord.from_json({**data, "schema": "mjinspect-bench-run/2"})
    with pytest.raises(ValueError, match="not a run record"):
        RunRecord.from_json({**data, "schema": "something-else/1"})
    del data["episodes"]
    with pytest.raises(ValueError, match="missing field 'episodes'"):
        RunRecord.from_json(data)
    path = tmp_path / "E" / "q" / "k.json"
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(data))
    with pytest.raises(RecordError, match="run record .*k.json.*missing field"):
        bench.load_records(tmp_path)
    path.write_text("{")
    with pytest.raises(RecordError, match="cannot read run record"):
        bench.load_records(tmp_path)


def test_results_are_written_atomically(tmp_path, monkeypatch):
    """A crash while writing leaves no record behind (so a rerun redoes that run)."""
    target = tmp_path / "E" / "a.json"

    def boom(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(KeyboardInterrupt):
        bench.write_record(target, make_record(0, {10: [1.0]}))
    assert not target.exists()
    assert list(target.parent.iterdir()) == []
