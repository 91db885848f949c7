"""``bench report``: one section per env, one row per setting, a curve per algorithm."""

from __future__ import annotations

import pytest
from benchtools import sweep

from mjinspect import bench
from mjinspect.bench import errors


def test_a_report_of_two_algorithms(tmp_path):
    results = tmp_path / "res"
    for algo in ("qlearning", "sarsa"):
        sweep(results, algo=algo, env_id="InvertedPendulum-v5", steps=400, seeds=(0, 1),
              env_kwargs={"reset_noise_scale": 0.02},
              overrides={"stats_steps": 200, "eval_episodes": 1})  # fmt: skip
    files = bench.write_report(results, tmp_path / "rep")
    md = files.markdown.read_text()
    assert "## InvertedPendulum-v5" in md and "4 run records" in md
    assert "reset\\_noise\\_scale=0.02" in md  # user input is escaped
    rows = [line for line in md.splitlines() if line.startswith(("| qlearning", "| sarsa"))]
    assert len(rows) == 2 and all(" ± " in row for row in rows)
    assert len(files.images) == 2
    for png in files.images:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"(curves/{png.name})" in md
        assert png.name.startswith("InvertedPendulum-v5-")  # env, a hash of its kwargs, algo


def test_no_records_and_unwritable_places_are_refused(tmp_path):
    with pytest.raises(errors.BenchError, match="no run records"):
        bench.write_report(tmp_path)
    results = tmp_path / "res"
    sweep(results, algo="qlearning", env_id="Swimmer-v5", steps=100,
          overrides={"stats_steps": 100})  # fmt: skip
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(errors.Unwritable) as caught:
        bench.write_report(results, blocker / "x")
    assert caught.value.path == blocker / "x"
